"""What each tool leaves after a kill at any point, and how the next run recovers (issue 11)."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from miga_testlib import leftovers, make_plain_dataset, tree_digest

from miga_dataset import swap, tagger
from miga_dataset.generate import parts_dir_for
from miga_dataset.metadata import MigaMetadata
from miga_dataset.scripts.generate import main as generate_main
from miga_dataset.scripts.merge import main as merge_main
from miga_dataset.scripts.tag import main as tag_main
from miga_dataset.scripts.validate import main as validate_main
from miga_dataset.validate import validate_dataset
from miga_dataset.writer import staging_path

#: every step of the swap, in order, as :func:`swap.swap_steps` names them
SWAP_STEPS = ["backup ready", "parked meta", "swapped meta", "parked data", "swapped data", "staging removed"]
#: kill points: before the READY marker, right after it, and after each step of the swap
KILL_POINTS = ["before READY", "after READY", *SWAP_STEPS]
TAG = ["--platform", "ur10", "--gripper", "ur10_suction_cup"]


@pytest.fixture(scope="module")
def plain(tmp_path_factory) -> Path:
    return make_plain_dataset(tmp_path_factory.mktemp("plain") / "ds", "me/ds", n_episodes=2, length=4)


def _killed_at(point: str):
    """A stand-in for :func:`swap.swap_in` that runs the real swap up to ``point`` and stops there,
    leaving the folders exactly as a kill at that point would."""

    def killed_swap(root, staging, backup, names=swap.SWAPPED):
        if point == "before READY":
            (staging / swap.READY).unlink()  # the marker is the last thing written before the swap
            return
        if point == "after READY":
            return
        for step in swap.swap_steps(root, staging, backup, names):
            if step == point:
                return
        raise AssertionError(f"the swap has no step {point!r}")

    return killed_swap


def test_swap_steps_are_the_ones_tested(tmp_path):
    root, staging, backup = tmp_path / "r", tmp_path / "r" / "s", tmp_path / "r" / "b"
    for name in ("meta", "data"):
        (root / name).mkdir(parents=True)
        (staging / name).mkdir(parents=True)
    assert list(swap.swap_steps(root, staging, backup)) == SWAP_STEPS
    assert not staging.exists() and not backup.exists()


@pytest.mark.parametrize("point", KILL_POINTS)
@pytest.mark.parametrize("first", ["miga-tag", "miga-validate"])
def test_tag_killed_at_each_point_recovers(point, first, plain, tmp_path, monkeypatch, capsys, caplog):
    root = tmp_path / "ds"
    shutil.copytree(plain, root)
    before = tree_digest(root / "data")
    args = ["--repo_id", "me/ds", "--root", str(root)]
    monkeypatch.setattr(tagger, "swap_in", _killed_at(point))
    assert tag_main([*args, *TAG]) == 0  # "killed": it returns with the swap stopped at the point
    monkeypatch.undo()
    assert (root / tagger.STAGING).exists() or (root / tagger.BACKUP).exists()
    completed = point not in ("before READY",)

    if first == "miga-validate":
        code = validate_main(args)
        out, err = capsys.readouterr()
        assert "meta/info.json missing" not in out + err and "Traceback" not in err
        assert f"an interrupted miga-tag was {'completed' if completed else 'rolled back'}" in caplog.text
        assert code == (0 if completed else 1), out + err  # rolled back: a plain dataset, not MiGA
        if not completed:
            assert "not a MiGA dataset" in out
            assert tree_digest(root / "data") == before  # exactly as it was
    assert tag_main([*args, *TAG]) == 0, capsys.readouterr().err
    assert not (root / tagger.STAGING).exists() and not (root / tagger.BACKUP).exists()
    assert validate_dataset(root) == []
    meta = MigaMetadata("me/ds", root=root)
    assert {e.instance for e in meta.episodes} == {"ur10_suction_cup"}
    assert len(meta.info.provenance["tagged"]) == 1  # tagged once, not twice


def test_recovery_leaves_a_running_update_alone(plain, tmp_path, capsys):
    root = tmp_path / "ds"
    shutil.copytree(plain, root)
    staging = root / tagger.STAGING
    staging.mkdir()
    child = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        (staging / swap.OWNER).write_text(json.dumps({"pid": child.pid, "host": os.uname().nodename}))
        assert validate_main(["--root", str(root)]) == 2
        err = capsys.readouterr().err
        assert f"miga-tag (process {child.pid}) is updating this dataset" in err
        assert staging.exists()
    finally:
        child.kill()
        child.wait()
    assert validate_main(["--root", str(root)]) == 1  # the owner is gone: rolled back
    assert not staging.exists()


def test_killed_merge_staging_is_cleaned(synth_dataset, tmp_path, caplog):
    src, _ = synth_dataset
    out = tmp_path / "merged"
    # what a killed miga-merge leaves: a staging folder of a process that no longer exists
    dead = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True
    )
    stale = staging_path(out, "aggregate").with_name(f".merged.aggregate-{int(dead.stdout)}-0123abcd")
    shutil.copytree(src / "meta", stale / "meta")
    assert merge_main(["--repo_id", "me/m", "--root", str(out), "--sources", f"[{src}]"]) == 0
    assert f"removed {stale.name}" in caplog.text
    assert leftovers(tmp_path, "merged") == []
    assert validate_dataset(out) == []


GEN = ["--repo_id", "test/gen", "--source", "synthetic", "--tasks", "[SyntheticLift]"]
GEN += ["--grippers", "[franka_hand]", "--episodes_per_cell", "2", "--episodes_per_part", "2"]
GEN += ["--image_size", "48", "--num_workers", "0", "--depth", "false"]


def test_generate_into_an_empty_existing_root(tmp_path, capsys):
    root = tmp_path / "ds"
    root.mkdir()
    assert generate_main([*GEN, "--root", str(root)]) == 0, capsys.readouterr().err
    assert validate_dataset(root) == []
    # a folder with anything in it is still refused
    other = tmp_path / "other"
    other.mkdir()
    (other / "notes.txt").write_text("mine")
    assert generate_main([*GEN, "--root", str(other)]) == 2
    assert "was not generated by this plan" in capsys.readouterr().err
    assert (other / "notes.txt").read_text() == "mine"


def test_unknown_codec_is_rejected_before_work(tmp_path, capsys):
    root = tmp_path / "ds"
    assert generate_main([*GEN, "--root", str(root), "--vcodec", "mpeg2"]) == 2
    err = capsys.readouterr().err
    assert "--vcodec 'mpeg2' is not a known video codec" in err and "h264" in err and "libsvtav1" in err
    assert not root.exists() and not parts_dir_for(root).exists()  # no plan.json left behind
    assert generate_main([*GEN, "--root", str(root), "--vcodec", "h264"]) == 0
    assert validate_dataset(root) == []


def test_generation_plan_is_not_left_by_an_early_error(tmp_path, capsys, monkeypatch):
    from miga_dataset import generate as gen

    def bad_layout(source, cells):
        raise gen.MigaFormatError("tasks A and B differ in fps")

    monkeypatch.setattr(gen, "plan_layout", bad_layout)
    root = tmp_path / "ds"
    assert generate_main([*GEN, "--root", str(root)]) == 2
    assert "differ in fps" in capsys.readouterr().err
    assert not parts_dir_for(root).exists()
