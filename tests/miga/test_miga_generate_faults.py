"""miga-generate faults: unusable options, two runs on one root, a killed driver, a full disk."""

from __future__ import annotations

import contextlib
import errno
import os
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest
from miga_testlib import IMAGE_SIZE

from miga_dataset.executors import task_log_path
from miga_dataset.generate import parts_dir_for
from miga_dataset.metadata import MigaMetadata
from miga_dataset.runlock import generation_lock, lock_path_for
from miga_dataset.schema import MigaFormatError
from miga_dataset.scripts.generate import main as generate_main
from miga_dataset.sources import Cell, episode_seed
from miga_dataset.validate import validate_dataset
from miga_dataset.writer import MigaDatasetWriter

# 2 cells x 2 episodes in parts of 1: 4 shards
GEN = ["--repo_id", "test/faults", "--source", "synthetic", "--tasks", "[SyntheticLift]"]
GEN += ["--platforms", "[ur10]", "--grippers", "[franka_hand,ur10_suction_cup]"]
GEN += ["--episodes_per_cell", "2", "--episodes_per_part", "1", "--image_size", str(IMAGE_SIZE)]
GEN += ["--depth", "false", "--seed", "4"]


def _left(root: Path) -> list[str]:
    """Whatever a run left beside ``root``: the dataset, its work folder, its lock file."""
    return sorted(p.name for p in root.parent.iterdir() if p.name.startswith(root.name))


def _error_lines(err: str) -> list[str]:
    return [line for line in err.splitlines() if line.strip()]


def _episodes_once(root: Path) -> None:
    """Every planned episode of GEN is in ``root``, once."""
    meta = MigaMetadata("test/faults", root=root)
    stored = sorted((e.instance, e.seed) for e in meta.episodes)
    expected = sorted(
        (g, episode_seed(4, Cell("SyntheticLift", "ur10", g), k))
        for g in ("franka_hand", "ur10_suction_cup")
        for k in range(2)
    )
    assert stored == expected
    assert validate_dataset(root) == []


# --- 1. every option checked before anything is written ------------------------------------------
BAD = [
    (["--noise", "nan"], "--noise must be a finite number >= 0"),
    (["--noise", "inf"], "--noise must be a finite number >= 0"),
    (["--noise", "-0.5"], "--noise must be a finite number >= 0"),
    (["--max_steps", "-5"], "--max_steps must be a whole number of control steps >= 1"),
    (["--max_steps", "0"], "--max_steps must be a whole number of control steps >= 1"),
    (["--seed", "-1"], "--seed must be a whole number >= 0, got -1"),
    (
        ["--source", "expert", "--tasks", "[flat]", "--failure_modes", "[early_release,bogus]"],
        "unknown --failure_modes 'bogus'; valid: early_release, missed_grasp, wrong_strategy",
    ),
    (["--image_size", "0"], "--image_size must be a whole number of pixels in [16, 2048], got 0"),
    (["--image_size", "4096"], "--image_size must be a whole number of pixels in [16, 2048], got 4096"),
    (["--max_retries", "-1"], "--max_retries must be 0 (no retry) or more, got -1"),
    (["--episodes_per_cell", "-3"], "--episodes_per_cell must be positive, got -3"),
    (["--num_workers", "-1"], "--num_workers must be 0 or positive"),
    (["--failure_rate", "nan"], "--failure_rate must be in [0, 1)"),
]


@pytest.mark.parametrize(("extra", "message"), BAD, ids=[" ".join(x) for x, _ in BAD])
def test_unusable_option_is_one_line_and_writes_nothing(tmp_path, capsys, extra, message):
    root = tmp_path / "ds"
    assert generate_main([*GEN, "--root", str(root), "--num_workers", "0", *extra]) == 2
    lines = _error_lines(capsys.readouterr().err)
    assert len(lines) == 1 and lines[0].startswith("miga-generate: error: ") and message in lines[0], lines
    assert _left(root) == []  # no plan.json that would refuse the corrected command


def test_corrected_command_runs_after_a_refused_one(tmp_path, capsys):
    """``--seed=-1`` used to fail inside the first shard task, leaving ``plan.json`` behind: the
    corrected command was then refused ("holds the parts of another generation plan")."""
    root = tmp_path / "ds"
    args = [*GEN, "--root", str(root), "--num_workers", "0"]
    assert generate_main([*args, "--seed", "-1"]) == 2
    assert _left(root) == []
    assert generate_main(args) == 0, capsys.readouterr().err
    _episodes_once(root)
    assert _left(root) == ["ds"]  # work folder and lock file gone


# --- 2. one run per root --------------------------------------------------------------------------
_HOLD = """
import sys, time
from miga_dataset.runlock import generation_lock
with generation_lock(sys.argv[1]):
    print("locked", flush=True)
    time.sleep(120)
"""


def test_second_run_on_a_root_is_refused_and_a_killed_holder_does_not_block(tmp_path, capsys):
    root = tmp_path / "ds"
    holder = subprocess.Popen([sys.executable, "-c", _HOLD, str(root)], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "locked"
        before = lock_path_for(root).read_text()
        assert generate_main([*GEN, "--root", str(root), "--num_workers", "0"]) == 2
        lines = _error_lines(capsys.readouterr().err)
        assert len(lines) == 1, lines
        assert lines[0].startswith(f"miga-generate: error: another miga-generate (process {holder.pid} on ")
        assert f"is generating into {root}" in lines[0] and str(lock_path_for(root)) in lines[0]
        # the refused run touched nothing of the first one's
        assert _left(root) == ["ds.miga-parts.lock"] and lock_path_for(root).read_text() == before
    finally:
        holder.kill()  # kill -9: its lock file stays behind, the kernel released the lock
        holder.wait()
    assert lock_path_for(root).exists()
    assert generate_main([*GEN, "--root", str(root), "--num_workers", "0"]) == 0, capsys.readouterr().err
    _episodes_once(root)
    assert _left(root) == ["ds"]


_HOLD_AND_FORK = """
import os, sys, time
from miga_dataset.runlock import generation_lock
with generation_lock(sys.argv[1]):
    child = os.fork()  # as datatrove's manager process is started
    if child == 0:
        time.sleep(120)
        os._exit(0)
    print(child, flush=True)
    time.sleep(120)
"""


def test_a_forked_child_does_not_keep_the_lock_of_a_killed_run(tmp_path):
    root = tmp_path / "ds"
    holder = subprocess.Popen(
        [sys.executable, "-c", _HOLD_AND_FORK, str(root)], stdout=subprocess.PIPE, text=True
    )
    child = int(holder.stdout.readline())
    try:
        with pytest.raises(MigaFormatError, match=f"process {holder.pid} on "), generation_lock(root):
            pass
        holder.kill()
        holder.wait()
        assert _running(child)  # the forked child lives on ...
        with generation_lock(root):  # ... without the lock
            pass
    finally:
        holder.kill()
        holder.wait()
        with contextlib.suppress(ProcessLookupError):
            os.kill(child, signal.SIGKILL)


def test_lock_is_exclusive_inside_one_process_too(tmp_path):
    root = tmp_path / "ds"
    with generation_lock(root) as path:
        busy = rf"another miga-generate \(process {os.getpid()} on "
        with pytest.raises(MigaFormatError, match=busy), generation_lock(root):
            pass
        assert path.exists()
    assert not path.exists()  # removed on release
    with generation_lock(root):  # and free again
        pass


# --- 3. a killed driver takes its workers with it ---------------------------------------------------
def _children(pid: int) -> set[int]:
    """Processes whose parent is ``pid`` (read from /proc)."""
    out = set()
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            try:
                fields = (d / "stat").read_text().rsplit(")", 1)[1].split()
            except (OSError, IndexError):
                continue
            if int(fields[1]) == pid and fields[0] not in ("Z", "X"):
                out.add(int(d.name))
    return out


def _running(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return False
    return state not in ("Z", "X")


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
@pytest.mark.timeout(300)
def test_kill_9_of_the_driver_ends_its_workers_then_the_rerun_has_each_episode_once(tmp_path, capsys):
    root = tmp_path / "ds"
    parts = parts_dir_for(root)
    env = {**os.environ, "HF_HUB_OFFLINE": "1", "MIGA_GENERATE_TEST_DELAY_S": "0.2"}
    cmd = [sys.executable, "-m", "miga_dataset.scripts.generate", *GEN, "--root", str(root)]
    driver = subprocess.Popen(
        [*cmd, "--num_workers", "2"],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,  # the test's own clean-up can reach every process of the run
    )
    try:
        deadline = time.time() + 200
        while not (parts.is_dir() and list((parts / "shards").glob("*.tmp"))):  # a worker is writing
            assert driver.poll() is None, "the generation ended before it could be killed"
            assert time.time() < deadline, "no shard started in time"
            time.sleep(0.1)
        children = _children(driver.pid)
        assert len(children) >= 2, children  # the pool workers (and datatrove's manager)

        # a second run meanwhile is refused, naming the first, and leaves its shards alone
        writing = sorted(p.name for p in (parts / "shards").glob("*"))
        assert generate_main([*GEN, "--root", str(root), "--num_workers", "0"]) == 2
        lines = _error_lines(capsys.readouterr().err)
        assert len(lines) == 1 and f"another miga-generate (process {driver.pid} on " in lines[0], lines
        assert driver.poll() is None
        assert set(writing) <= {p.name for p in (parts / "shards").glob("*")}

        os.kill(driver.pid, signal.SIGKILL)  # the driver alone, as `kill -9 <pid>` does
        driver.wait()
        deadline = time.time() + 10
        while (alive := [p for p in children if _running(p)]) and time.time() < deadline:
            time.sleep(0.1)
        assert alive == [], f"processes of the killed driver still run: {alive}"
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(driver.pid, signal.SIGKILL)
        driver.wait()
    # the re-run is not blocked by the dead run's lock file, and redoes what it did not finish
    assert generate_main([*GEN, "--root", str(root), "--num_workers", "0"]) == 0, capsys.readouterr().err
    _episodes_once(root)
    assert _left(root) == ["ds"]


# --- 4. a full disk is one line -----------------------------------------------------------------------
@pytest.mark.parametrize("kind", ["no space", "format error"])
def test_error_inside_a_shard_is_one_line_without_datatrove_traceback(tmp_path, capsys, monkeypatch, kind):
    root = tmp_path / "ds"
    parts = parts_dir_for(root)
    real = MigaDatasetWriter.add_frame
    calls = {"n": 0}

    def failing(self, *a, **kw):
        calls["n"] += 1
        if calls["n"] == 5:  # mid-episode of the first shard
            if kind == "no space":
                raise OSError(errno.ENOSPC, "No space left on device")  # as pyarrow raises it: no file
            raise MigaFormatError("the sub-step label 'grsp' is not in the vocabulary")
        return real(self, *a, **kw)

    monkeypatch.setattr(MigaDatasetWriter, "add_frame", failing)
    args = [*GEN, "--root", str(root), "--num_workers", "0", "--keep_parts", "true"]
    assert generate_main(args) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err and "| ERROR" not in err, err
    errors = [line for line in err.splitlines() if "error" in line.lower()]
    expected = (
        f"miga-generate: error: no space left writing {parts} (No space left on device); free some space and re-run"
        if kind == "no space"
        else "miga-generate: error: the sub-step label 'grsp' is not in the vocabulary"
    )
    assert errors == [expected] and err.splitlines()[-1] == expected, err
    log = task_log_path(parts, "generate", 0).read_text()
    # the traceback is kept in the task's log file, except on a full disk (where it cannot be written)
    assert ("Traceback" in log) == (kind == "format error"), log
    monkeypatch.undo()  # space freed: the same command resumes
    assert generate_main(args[:-2]) == 0, capsys.readouterr().err
    _episodes_once(root)


# --- Slurm: the jobs of an earlier submission are still there -------------------------------------------
def _fake_slurm(bin_dir: Path, queue: Path) -> None:
    """``sbatch`` that hands out job ids 2000, 2001, ...; ``squeue`` that lists the ids in ``queue``
    (or says "Invalid job id" when that file is missing, as Slurm does for forgotten jobs)."""
    bin_dir.mkdir()
    counter = bin_dir / "n"
    scripts = {
        "sbatch": f'n=$(cat "{counter}" 2>/dev/null || echo 0); echo $((n + 1)) > "{counter}"\n'
        'echo "Submitted batch job $((2000 + n))"\n',
        "squeue": f'[ -f "{queue}" ] || {{ echo "slurm_load_jobs error: Invalid job id specified" >&2; exit 1; }}\n'
        f'cat "{queue}"\n',
        "scontrol": '[ "$1 $2" = "show hostnames" ] && echo "$3"\n',
    }
    for name, body in scripts.items():
        f = bin_dir / name
        f.write_text("#!/bin/bash\n" + body)
        f.chmod(f.stat().st_mode | stat.S_IEXEC)


def test_slurm_jobs_still_queued_refuse_a_second_submission(tmp_path, monkeypatch, capsys):
    bin_dir, queue = tmp_path / "bin", tmp_path / "queue"
    _fake_slurm(bin_dir, queue)
    monkeypatch.setenv("PATH", f"{bin_dir}{os.pathsep}{os.environ['PATH']}")
    root = tmp_path / "ds"
    args = [*GEN, "--root", str(root), "--executor", "slurm", "--partition", "cpu", "--time", "30"]
    assert generate_main(args) == 0, capsys.readouterr().err
    capsys.readouterr()
    queue.write_text("2000\n")  # the shard array is still queued
    assert generate_main(args) == 2
    lines = _error_lines(capsys.readouterr().err)
    assert len(lines) == 1 and "the Slurm jobs 2000 of an earlier miga-generate into" in lines[0], lines
    assert "scancel 2000" in lines[0]
    assert (bin_dir / "n").read_text().strip() == "4"  # nothing more was submitted (2 jobs + 2 stats jobs)
    queue.unlink()  # Slurm has forgotten them: the jobs are long done (or gone)
    assert generate_main(args) == 0, capsys.readouterr().err
    assert int((bin_dir / "n").read_text()) > 4
