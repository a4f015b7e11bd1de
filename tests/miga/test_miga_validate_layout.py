"""miga-validate reports what LeRobotDataset trusts without checking: the data files' columns, the
meta files it reads, and the bookkeeping columns (index, frame_index, timestamp, task_index) it
indexes by. Each fault is built on a copy of a real (synthetic) dataset."""

from __future__ import annotations

import shutil
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from miga_dataset.scripts.validate import main as validate_main
from miga_dataset.validate import validate_dataset

DATA = "data/chunk-000/file-000.parquet"


def _edit_data(root: Path, fn: Callable[[pa.Table], pa.Table]) -> None:
    path = root / DATA
    pq.write_table(fn(pq.read_table(path)), path)


def _set(table: pa.Table, name: str, values) -> pa.Table:
    i = table.column_names.index(name)
    return table.set_column(i, table.schema.field(i), pa.array(values, type=table.schema.field(i).type))


def _shift_episode_0(root: Path, by: float = 0.5) -> None:
    def fn(t: pa.Table) -> pa.Table:
        ts = t.column("timestamp").to_numpy().copy()
        ts[t.column("episode_index").to_numpy() == 0] += by
        return _set(t, "timestamp", ts.tolist())

    _edit_data(root, fn)


def _swap(name: str, a: int, b: int) -> Callable[[Path], None]:
    def fn(t: pa.Table) -> pa.Table:
        v = t.column(name).to_pylist()
        v[a], v[b] = v[b], v[a]
        return _set(t, name, v)

    return lambda root: _edit_data(root, fn)


def _copy_value(name: str, src: int, dst: int) -> Callable[[Path], None]:
    def fn(t: pa.Table) -> pa.Table:
        v = t.column(name).to_pylist()
        v[dst] = v[src]
        return _set(t, name, v)

    return lambda root: _edit_data(root, fn)


def _reorder_rows(first: Callable[[int, int], list[int]]) -> Callable[[Path], None]:
    """Move rows (``first(length of episode 0, of episode 1)`` first, in that order), then renumber
    ``index`` to the new positions: only where the rows are (which LeRobot trusts) is wrong."""

    def fn(t: pa.Table) -> pa.Table:
        ep = t.column("episode_index").to_numpy()
        head = first(int(np.count_nonzero(ep == 0)), int(np.count_nonzero(ep == 1)))
        rows = head + [i for i in range(t.num_rows) if i not in head]
        t = t.take(pa.array(rows))
        return _set(t, "index", list(range(t.num_rows)))

    return lambda root: _edit_data(root, fn)


def _task_3(t: pa.Table) -> pa.Table:
    return _set(t, "task_index", [3, *t.column("task_index").to_pylist()[1:]])


TOL = "(LeRobot's tolerance: 0.0001 s)"
NOT_RUN = "LeRobot reads an episode as one run of rows"
OTHER_EP = "(LeRobot would read another episode's frames)"

#: fault -> (how to build it, the problem lines miga-validate prints given the lengths of episodes 0 and 1)
FAULTS: dict[str, tuple[Callable[[Path], None], Callable[[int, int], list[str]]]] = {
    "extra data column": (
        lambda r: _edit_data(r, lambda t: t.append_column("junk", pa.array(np.zeros(t.num_rows)))),
        lambda n0, n1: [
            f"{DATA}: column(s) ['junk'] not among the features of meta/info.json (LeRobotDataset cannot "
            "load the data: its column names don't match the features); drop them, or declare them as features"
        ],
    ),
    "missing data column": (
        lambda r: _edit_data(r, lambda t: t.drop_columns(["substep_index"])),
        lambda n0, n1: [
            f"{DATA}: missing column(s) ['substep_index'] declared in meta/info.json (LeRobotDataset reads "
            "them as None)"
        ],
    ),
    "task_index without a task": (
        lambda r: _edit_data(r, _task_3),
        lambda n0, n1: [
            f"{DATA} episode 0 frame 0: task_index 3 has no row in meta/tasks.parquet (task_index 0..0); "
            f"LeRobotDataset raises IndexError on this frame (1 of the episode's {n0} frames have no task)"
        ],
    ),
    "tasks.parquet deleted": (
        lambda r: (r / "meta" / "tasks.parquet").unlink(),
        lambda n0, n1: [
            "meta/tasks.parquet: missing (LeRobotDataset reads the tasks with the rest of meta/: without "
            "them it tries to download the dataset's metadata from the hub, and fails)"
        ],
    ),
    "episode 0 shifted by 0.5 s": (
        _shift_episode_0,
        lambda n0, n1: [
            f"{DATA} episode 0 frame 0: timestamp is 0.5000 s, expected frame_index / fps = 0 / 10 = "
            f"0.0000 s {TOL}; {n0} of the episode's {n0} timestamps are off, all by +0.5000 s: "
            "LeRobotDataset would return the video frames of another time, or of the next episode"
        ],
    ),
    "two timestamps swapped": (
        _swap("timestamp", 2, 3),
        lambda n0, n1: [
            f"{DATA} episode 0 frame 2: timestamp is 0.3000 s, expected frame_index / fps = 2 / 10 = "
            f"0.2000 s {TOL}; 2 of the episode's {n0} timestamps are off, and the timestamps are out of "
            "order: LeRobotDataset would return these frames' video out of order"
        ],
    ),
    "duplicate frame_index": (
        _copy_value("frame_index", 2, 3),
        lambda n0, n1: [
            f"{DATA} episode 0 frame 3: frame_index is 2 (a duplicate), expected 3: an episode's "
            f"frame_index must run 0..{n0 - 1} in order (wrong in 1 of its {n0} frames)"
        ],
    ),
    "index not contiguous": (
        _copy_value("index", 2, 3),
        lambda n0, n1: [
            f"{DATA} episode 0 frame 3: index is 2, expected 3 (its row in the data: LeRobot looks frames "
            "up by position, so 'index' must run 0..61 in file order); 1 frame(s) in all are off"
        ],
    ),
    # episode 1's rows first: index, frame_index and timestamps all fine, the episodes table is not
    "episodes stored out of order": (
        _reorder_rows(lambda n0, n1: list(range(n0, n0 + n1))),
        lambda n0, n1: [
            f"{DATA} episode 0: its frames are rows [{n1}, {n0 + n1}) of the data but meta/episodes gives "
            f"dataset_from_index/dataset_to_index [0, {n0}) {OTHER_EP}",
            f"{DATA} episode 1: its frames are rows [0, {n1}) of the data but meta/episodes gives "
            f"dataset_from_index/dataset_to_index [{n0}, {n0 + n1}) {OTHER_EP}",
        ],
    ),
    # episode 0's last frame stored after episode 1's first one
    "episode not contiguous": (
        _reorder_rows(lambda n0, n1: [*range(n0 - 1), n0, n0 - 1]),
        lambda n0, n1: [
            f"{DATA} episode 0: its frames are not contiguous in the data (rows 0..{n0} mix in other "
            f"episodes' frames); {NOT_RUN}",
            f"{DATA} episode 1: its frames are not contiguous in the data (rows {n0 - 1}..{n0 + n1 - 1} mix "
            f"in other episodes' frames); {NOT_RUN}",
        ],
    ),
}


def _lengths(root: Path) -> tuple[int, int]:
    ep = pq.read_table(root / DATA, columns=["episode_index"])[0].to_numpy()
    return int(np.count_nonzero(ep == 0)), int(np.count_nonzero(ep == 1))


@pytest.mark.parametrize("fault", list(FAULTS))
def test_quick_validate_reports_fault(fault, synth_copy, capsys):
    """--quick (no video decoding) reads the parquet files: each fault is one named problem line."""
    build, lines = FAULTS[fault]
    expected = lines(*_lengths(synth_copy))
    build(synth_copy)
    assert validate_main(["--root", str(synth_copy), "--quick", "true"]) == 1
    out = capsys.readouterr().out.splitlines()
    printed = [ln.removeprefix("  - ") for ln in out[1:]]
    assert printed == expected  # these lines and no others: one fault, one report


@pytest.mark.parametrize(
    ("remove", "line"),
    [
        ("meta/info.json", "meta/info.json: missing"),
        ("meta/tasks.parquet", "meta/tasks.parquet: missing (LeRobotDataset reads the tasks"),
        ("meta/episodes", "meta/episodes: no episodes parquet file"),
        ("meta/stats.json", "meta/stats.json: missing (LeRobotDataset loads without it, but lerobot-train"),
    ],
)
def test_every_meta_file_lerobot_reads_is_required(remove, line, synth_copy):
    path = synth_copy / remove
    shutil.rmtree(path) if path.is_dir() else path.unlink()
    problems = [str(p) for p in validate_dataset(synth_copy, check_data=False)]
    assert any(p.startswith(line) for p in problems), problems


def test_tasks_out_of_row_order(synth_copy):
    """LeRobot reads a frame's task as row ``task_index`` of tasks.parquet, not by the value."""
    path = synth_copy / "meta" / "tasks.parquet"
    table = pq.read_table(path)
    pq.write_table(_set(table, "task_index", [1]), path)
    problems = [str(p) for p in validate_dataset(synth_copy, check_data=False)]
    assert (
        "meta/tasks.parquet: task_index is [1], not 0..0 in row order (LeRobot reads a frame's task from "
        "row task_index, so frames would get another task)"
    ) in problems


def test_shift_loads_wrong_frames_in_lerobot_and_only_the_timestamp_check_sees_it(
    synth_dataset, synth_copy, tmp_path
):
    """The faults are real: LeRobotDataset returns the next episode's video frames for an episode
    whose timestamps are 0.5 s late (the full video decoding finds nothing wrong with that), and
    cannot load data with an undeclared column."""
    from lerobot.datasets import LeRobotDataset

    root, _ = synth_dataset
    n0, _ = _lengths(root)
    _shift_episode_0(synth_copy)
    cam = "observation.images.front"
    good = LeRobotDataset("x/good", root=root, video_backend="pyav")
    bad = LeRobotDataset("x/bad", root=synth_copy, video_backend="pyav")
    late = bad[n0 - 1]  # episode 0's last frame, asked 5 frames (0.5 s at 10 fps) late
    assert late["episode_index"].item() == 0
    assert good[n0 + 4]["episode_index"].item() == 1
    assert np.array_equal(late[cam].numpy(), good[n0 + 4][cam].numpy())  # episode 1's 5th frame
    assert not np.array_equal(late[cam].numpy(), good[n0 - 1][cam].numpy())
    problems = [str(p) for p in validate_dataset(synth_copy)]  # every video decoded
    assert len(problems) == 1 and problems[0].startswith(f"{DATA} episode 0 frame 0: timestamp is 0.5000 s")

    extra = tmp_path / "extra"
    shutil.copytree(root, extra)
    FAULTS["extra data column"][0](extra)
    with pytest.raises(Exception, match="generating the dataset"):  # datasets' DatasetGenerationError
        LeRobotDataset("x/extra", root=extra, video_backend="pyav")
