"""miga-generate's episode progress: episodes done / planned, rate and ETA, across shards."""

from __future__ import annotations

import io
import re
import time

import pytest
from miga_testlib import synthetic_plan

from miga_dataset.executors import PROGRESS_INTERVAL_ENV, ProgressMonitor, progress_interval
from miga_dataset.generate import generate, write_progress
from miga_dataset.schema import MigaFormatError

LINE = re.compile(r"^miga-generate: (\d+)/(\d+) episodes \(\d+ %\)(.*)$")


def _progress(err: str) -> list[tuple[int, int, str]]:
    """``(done, planned, rest of the line)`` of each progress line in ``err``."""
    out = []
    for line in err.splitlines():
        m = LINE.match(line)
        if m:
            out.append((int(m[1]), int(m[2]), m[3]))
    return out


def _check_lines(lines: list[tuple[int, int, str]], planned: int) -> None:
    assert lines, "no progress line"
    assert all(p == planned for _, p, _ in lines)
    assert lines[0][0] == 0 and "ETA after the first episode" in lines[0][2]
    done = [d for d, _, _ in lines]
    assert done == sorted(done)  # never goes back
    assert lines[-1][0] == planned and lines[-1][2].startswith(" in ") and "episodes/s" in lines[-1][2]
    middle = [rest for d, _, rest in lines[:-1] if 0 < d < planned]
    assert middle, f"no line between 0 and {planned}: {lines}"
    assert all(re.search(r"\d+\.\d\d episodes/s, .* ETA \d+:\d\d:\d\d$", rest) for rest in middle), middle


@pytest.mark.parametrize(
    "workers",
    [
        0,
        # worker processes report through the same files the in-process run covers; their start-up
        # (spawned interpreters importing LeRobot) makes this case ~2x slower
        pytest.param(2, marks=pytest.mark.slow),
    ],
    ids=["in-process", "2-workers"],
)
def test_progress_lines_count_the_episodes_of_every_shard(tmp_path, capsys, monkeypatch, workers):
    monkeypatch.setenv(PROGRESS_INTERVAL_ENV, "0.1")
    monkeypatch.setenv("MIGA_GENERATE_TEST_DELAY_S", "0.02")  # per frame: episodes of ~0.2 s
    # state-only episodes: no video to encode, the run is the progress reporting and datatrove
    options = {"image_size": 48, "render": False, "depth": False, "episode_length": [8, 12]}
    plan = synthetic_plan("test/progress", episodes_per_cell=2, episodes_per_part=2, source_options=options)
    summary = generate(plan, tmp_path / "ds", num_workers=workers, validate=False)
    assert summary["new_episodes"] == 4
    err = capsys.readouterr().err
    _check_lines(_progress(err), 4)
    assert "\x1b[K" not in err  # not a terminal: whole lines, no redrawn bar
    assert "miga-generate: merging 2 shards into" in err


def test_progress_is_silent_when_switched_off(tmp_path, capsys):
    plan = synthetic_plan("test/quiet", grippers=["franka_hand"], episodes_per_cell=1, episodes_per_part=1)
    generate(plan, tmp_path / "ds", num_workers=0, progress=False, validate=False)
    assert _progress(capsys.readouterr().err) == []


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_monitor_redraws_one_line_on_a_terminal_and_counts_kept_episodes(tmp_path):
    # shards 1 and 2 run now (3 episodes each); 4 episodes were kept from an interrupted run
    write_progress(tmp_path, 1, 0, 3)
    write_progress(tmp_path, 2, 0, 3)
    term = _Terminal()
    monitor = ProgressMonitor(tmp_path, [1, 2], planned=10, kept=4, stream=term)
    assert monitor.tty and monitor.done() == 4
    monitor.start()
    deadline = time.monotonic() + 10
    while not term.getvalue() and time.monotonic() < deadline:  # the first line is drawn at start
        time.sleep(0.01)
    write_progress(tmp_path, 1, 2, 3)
    write_progress(tmp_path, 2, 3, 3)
    write_progress(tmp_path, 1, 3, 3)
    monitor.stop()
    text = term.getvalue()
    assert text.count("\n") == 1 and text.endswith("\n")  # one line, redrawn in place
    frames = [f.removeprefix("\x1b[K").removesuffix("\n") for f in text.split("\r") if f]
    assert frames[0].startswith("miga-generate: 4/10 episodes (40 %)")
    assert re.match(r"miga-generate: 10/10 episodes \(100 %\) in 0:00:0\d, [\d.]+ episodes/s$", frames[-1])


def test_bad_progress_interval_is_one_clear_line(monkeypatch):
    monkeypatch.setenv(PROGRESS_INTERVAL_ENV, "soon")
    with pytest.raises(MigaFormatError, match=r"MIGA_PROGRESS_INTERVAL_S='soon' must be a positive number"):
        progress_interval()
    monkeypatch.setenv(PROGRESS_INTERVAL_ENV, "2.5")
    assert progress_interval() == 2.5
