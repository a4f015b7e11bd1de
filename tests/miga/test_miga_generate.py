"""miga-generate: worker processes, kill and resume, sharding + merge, clear errors."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from miga_testlib import IMAGE_SIZE, leftovers, synthetic_plan

from miga_dataset.generate import failure_flags, generate, make_parts, parts_dir_for, resolve_cells
from miga_dataset.metadata import MigaMetadata
from miga_dataset.schema import MigaFormatError
from miga_dataset.scripts.generate import main as generate_main
from miga_dataset.scripts.merge import main as merge_main
from miga_dataset.sources import Cell, episode_seed, make_source
from miga_dataset.validate import validate_dataset

GEN_ARGS = [
    "--repo_id",
    "test/killed",
    "--source",
    "synthetic",
    "--tasks",
    "[SyntheticLift,SyntheticStack]",
    "--platforms",
    "[ur10]",
    "--grippers",
    "[franka_hand,ur10_suction_cup]",
    "--episodes_per_cell",
    "2",
    "--episodes_per_part",
    "1",
    "--image_size",
    str(IMAGE_SIZE),
    "--seed",
    "5",
]


def _expected_seeds(tasks, platforms, grippers, n, seed) -> set[tuple[str, str, str, int]]:
    return {
        (t, p, g, episode_seed(seed, Cell(t, p, g), k))
        for t in tasks
        for p in platforms
        for g in grippers
        for k in range(n)
    }


def _stored(root: Path, repo_id: str):
    meta = MigaMetadata(repo_id, root=root)
    return [(e.task_name, e.platform, e.instance, e.seed) for e in meta.episodes]


def _completions(parts: Path) -> set[str]:
    folder = parts / "logs" / "generate" / "completions"
    return {p.name for p in folder.iterdir()} if folder.is_dir() else set()


def test_kill_midway_then_resume(tmp_path):
    """SIGKILL the whole run (driver and both workers) mid-shard; the same command resumes."""
    root = tmp_path / "killed"
    parts = parts_dir_for(root)
    env = {**os.environ, "HF_HUB_OFFLINE": "1", "MIGA_GENERATE_TEST_DELAY_S": "0.15"}
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "miga_dataset.scripts.generate",
            *GEN_ARGS,
            "--root",
            str(root),
            "--num_workers",
            "2",
        ],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    try:
        deadline = time.time() + 240
        while time.time() < deadline:  # kill once some shards are complete and others are being written
            writing = list((parts / "shards").glob("*.tmp")) if parts.exists() else []
            if len(_completions(parts)) >= 2 and writing:
                break
            assert proc.poll() is None, "generation ended before it could be interrupted"
            time.sleep(0.1)
        else:
            pytest.fail("no shard completed in time")
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    assert not root.exists()
    done = _completions(parts)
    assert 2 <= len(done) < 8
    kept = {
        str(p.relative_to(parts)): p.stat().st_mtime_ns
        for name in done
        for p in (parts / "shards" / f"shard-{name}").rglob("*")
        if p.is_file()
    }
    assert kept

    # re-run the same command: keeps the finished shards, redoes the rest, merges
    assert generate_main([*GEN_ARGS, "--root", str(root), "--num_workers", "0", "--keep_parts", "true"]) == 0
    for name in done:
        for p in (parts / "shards" / f"shard-{name}").rglob("*"):
            if p.is_file():
                assert p.stat().st_mtime_ns == kept[str(p.relative_to(parts))], (
                    f"shard {name} was regenerated"
                )
    assert validate_dataset(root) == []
    stored = _stored(root, "test/killed")
    expected = _expected_seeds(
        ["SyntheticLift", "SyntheticStack"], ["ur10"], ["franka_hand", "ur10_suction_cup"], 2, 5
    )
    assert len(stored) == len(expected) == 8 and set(stored) == expected  # every episode, once
    assert not list((parts / "shards").glob("*.tmp")) and leftovers(tmp_path, "killed") == []

    # a third run has nothing to do
    assert generate_main([*GEN_ARGS, "--root", str(root), "--num_workers", "0"]) == 0
    assert len(_stored(root, "test/killed")) == 8 and not parts.exists()


def test_shards_merge_into_the_unsharded_dataset(tmp_path):
    from lerobot.datasets import LeRobotDataset

    args = [
        *GEN_ARGS,
        "--repo_id",
        "test/sharded",
        "--num_workers",
        "0",
        "--num_shards",
        "3",
        "--root",
        str(tmp_path / "shard-{shard_index}"),
    ]
    for i in range(3):
        assert generate_main([*args, "--shard_index", str(i)]) == 0
    shards = [tmp_path / f"shard-{i}" for i in range(3)]
    assert sorted(len(_stored(s, "x")) for s in shards) == [2, 3, 3]
    assert (
        merge_main(
            [
                "--repo_id",
                "test/sharded",
                "--root",
                str(tmp_path / "merged"),
                "--sources",
                "[" + ",".join(map(str, shards)) + "]",
            ]
        )
        == 0
    )
    merged = _stored(tmp_path / "merged", "test/sharded")
    expected = _expected_seeds(
        ["SyntheticLift", "SyntheticStack"], ["ur10"], ["franka_hand", "ur10_suction_cup"], 2, 5
    )
    assert len(merged) == 8 and set(merged) == expected
    # same episodes as an unsharded run, frame for frame
    plan = synthetic_plan(
        "test/single",
        tasks=["SyntheticLift"],
        platforms=["ur10"],
        grippers=["franka_hand"],
        episodes_per_cell=2,
        episodes_per_part=1,
        seed=5,
        failure_rate=0.05,
        source_options={"image_size": IMAGE_SIZE, "render": True, "depth": True},
    )
    generate(plan, tmp_path / "single", num_workers=0, progress=False)
    single = LeRobotDataset("test/single", root=tmp_path / "single", video_backend="pyav")
    mds = LeRobotDataset("test/sharded", root=tmp_path / "merged", video_backend="pyav")
    meta = MigaMetadata("test/sharded", root=tmp_path / "merged")
    by_seed = {e.seed: e for e in meta.episodes}
    for e in MigaMetadata("test/single", root=tmp_path / "single").episodes:
        m = by_seed[e.seed]
        a = single.hf_dataset.filter(lambda r, i=e.episode_index: r["episode_index"] == i)[
            "observation.state"
        ]
        b = mds.hf_dataset.filter(lambda r, i=m.episode_index: r["episode_index"] == i)["observation.state"]
        np.testing.assert_array_equal(np.stack(a), np.stack(b))


def test_plan_errors_are_clear_and_early(tmp_path, capsys):
    root = tmp_path / "ds"
    for extra, message in (
        (["--grippers", "[vacuum_9000]"], "unknown gripper instance 'vacuum_9000'"),
        (["--platforms", "[robot_x]"], "unknown platform 'robot_x'"),
        (["--tasks", "[NoSuchTask]"], "unknown synthetic task 'NoSuchTask'"),
        (["--source", "magic"], "unknown --source 'magic'"),
        (["--shard_index", "3", "--num_shards", "2"], "--shard_index must be in [0, --num_shards)"),
        (["--shard_index", "0"], "give --num_shards with --shard_index"),
        (["--root", str(tmp_path / "s-{shard_index}")], "--root contains {shard_index} but no --shard_index"),
        (["--num_shards", "9"], "--num_shards=9 needs between 1 and the plan's 8 parts"),
        (["--failure_rate", "1.5"], "--failure_rate must be in [0, 1)"),
    ):
        assert generate_main([*GEN_ARGS, "--root", str(root), *extra]) == 2
        assert message in capsys.readouterr().err
        assert not root.exists() and not parts_dir_for(root).exists()


def test_changed_plan_does_not_mix(tmp_path, capsys):
    root = tmp_path / "ds"
    small = [
        *GEN_ARGS,
        "--tasks",
        "[SyntheticLift]",
        "--grippers",
        "[franka_hand]",
        "--num_workers",
        "0",
        "--root",
        str(root),
    ]
    parts = parts_dir_for(root)
    parts.mkdir(parents=True)
    (parts / "plan.json").write_text(json.dumps({"digest": "0000", "plan": {"seed": 1}}))
    assert generate_main(small) == 2
    assert "holds the parts of another generation plan (changed: " in capsys.readouterr().err
    (parts / "plan.json").unlink()
    assert generate_main(small) == 0
    assert generate_main([*small, "--seed", "6"]) == 2
    assert "was not generated by this plan" in capsys.readouterr().err


def test_failure_draw_is_about_five_percent():
    plan = synthetic_plan(
        tasks=["SyntheticLift", "SyntheticStack"],
        grippers=["franka_hand", "robotiq_2f85"],
        platforms=["ur5"],
        episodes_per_cell=25,
        episodes_per_part=10,
        failure_rate=0.05,
    )
    cells = resolve_cells(plan, make_source("synthetic"))
    flags = failure_flags(plan, cells)
    assert len(flags) == 100 and sum(flags.values()) == 5
    per_cell = [sum(v for (c, _), v in flags.items() if c == cell.key) for cell in cells]
    assert all(n >= 1 for n in per_cell)
    assert len(make_parts(plan, cells)) == 4 * 3  # 25 episodes in parts of 10


def test_unsupported_cells_are_skipped(tmp_path):
    pytest.importorskip("miga_envs")
    source = make_source("expert", image_size=IMAGE_SIZE)
    plan = synthetic_plan(source="expert", tasks=["flat"], grippers=["franka_hand"], platforms=["ur5"])
    cells = resolve_cells(plan, source)
    assert plan.tasks and all(c.task in plan.tasks for c in cells)
    with pytest.raises(MigaFormatError, match="unknown task 'Nope'"):
        resolve_cells(synthetic_plan(source="expert", tasks=["Nope"]), source)


def test_removed_scripted_source_is_a_clear_error(capsys):
    """The scripted stand-in is gone: asking for it names the valid sources (API and CLI)."""
    from miga_dataset.scripts.generate import main

    with pytest.raises(MigaFormatError, match=r"unknown --source 'scripted'; valid: expert, synthetic"):
        make_source("scripted")
    with pytest.raises(TypeError, match="expert"):
        make_source("expert", expert="scripted")  # the option is gone with it
    assert main(["--repo_id=t/x", "--root=/nonexistent/miga", "--source=scripted"]) == 2
    err = capsys.readouterr().err
    assert "unknown --source 'scripted'; valid: expert, synthetic" in err and "--source=expert" in err
