"""Files the project writes follow the umask (``0o666 & ~umask``), atomic writes included.

Every writer that goes through a temporary file (mkstemp, LeRobot's NamedTemporaryFile video
concatenation, safetensors' own atomic save) used to leave 0600 files: a dataset or checkpoint in
a group folder was unreadable to the rest of the group.
"""

from __future__ import annotations

import os
import stat
import sys
from pathlib import Path

import pyarrow.parquet as pq
import pytest
from miga_testlib import make_plain_dataset, synthetic_plan

from miga_dataset.atomic import (
    atomic_output,
    atomic_write_text,
    current_umask,
    follow_umask,
    follow_umask_tree,
)
from miga_dataset.episodes import episode_files

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "policy"))  # gvla_helpers: a tiny policy


@pytest.fixture
def umask():
    """Set the process umask for one test (``umask(0o022)``), then restore the previous one."""
    previous = os.umask(0o022)
    os.umask(previous)

    def set_mask(mask: int) -> int:
        os.umask(mask)
        return mask

    yield set_mask
    os.umask(previous)


def _modes(root: Path, pattern: str = "**/*") -> dict[str, int]:
    """Permission bits of every regular file (not link) under ``root``, by relative path."""
    return {
        str(p.relative_to(root)): stat.S_IMODE(p.lstat().st_mode)
        for p in root.glob(pattern)
        if p.is_file() and not p.is_symlink()
    }


def _wrong(modes: dict[str, int], expected: int) -> dict[str, str]:
    return {k: oct(v) for k, v in modes.items() if v != expected}


def test_atomic_writes_follow_the_umask_and_keep_the_old_file_on_error(tmp_path, umask):
    umask(0o027)
    assert current_umask() == 0o027
    path = atomic_write_text(tmp_path / "a.json", "{}")
    assert stat.S_IMODE(path.stat().st_mode) == 0o640
    with pytest.raises(RuntimeError), atomic_output(path) as tmp:
        tmp.write_text("half")
        raise RuntimeError("killed")
    assert path.read_text() == "{}" and sorted(p.name for p in tmp_path.iterdir()) == ["a.json"]
    # a file someone else wrote through a temporary file (0600) gets the umask's mode
    other = tmp_path / "b.bin"
    other.write_bytes(b"x")
    other.chmod(0o600)
    link = tmp_path / "link"
    link.symlink_to(other)
    assert follow_umask([other, link, tmp_path / "missing"]) == 1
    assert stat.S_IMODE(other.stat().st_mode) == 0o640
    # a tree: its own files change, those of a folder linked into it (another dataset's) do not
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    (elsewhere / "v.mp4").write_bytes(b"v")
    (elsewhere / "v.mp4").chmod(0o600)
    tree = tmp_path / "tree" / "videos"
    tree.mkdir(parents=True)
    (tree / "own.mp4").write_bytes(b"o")
    (tree / "own.mp4").chmod(0o600)
    (tree / "linked").symlink_to(elsewhere, target_is_directory=True)
    assert follow_umask_tree(tmp_path / "tree") == 1
    assert stat.S_IMODE((tree / "own.mp4").stat().st_mode) == 0o640
    assert stat.S_IMODE((elsewhere / "v.mp4").stat().st_mode) == 0o600


def test_generated_dataset_files_follow_umask_022(tmp_path, umask):
    from miga_dataset.generate import generate

    umask(0o022)
    root = tmp_path / "ds"
    plan = synthetic_plan(
        "test/modes", grippers=["franka_hand"], episodes_per_cell=2, source_options={"image_size": 48}
    )
    generate(plan, root, num_workers=0, progress=False, validate=False)
    modes = _modes(root)
    # the videos are concatenated through LeRobot's NamedTemporaryFile, miga.json through mkstemp
    assert any(k.endswith(".mp4") for k in modes) and "meta/miga.json" in modes
    assert _wrong(modes, 0o644) == {}
    dirs = {
        str(p.relative_to(root)): oct(stat.S_IMODE(p.stat().st_mode)) for p in root.rglob("*") if p.is_dir()
    }
    assert {k: v for k, v in dirs.items() if v != "0o755"} == {}


def test_repaired_files_follow_umask_002(synth_dataset, synth_copy, umask):
    from miga_dataset.repair import repair_dataset

    reference, _ = synth_dataset
    # what a LeRobot tool leaves: meta/miga.json dropped, a MiGA episode column gone
    (synth_copy / "meta" / "miga.json").unlink()
    for path in episode_files(synth_copy):
        table = pq.read_table(path)
        pq.write_table(table.drop_columns(["miga/success"]), path)
    umask(0o002)
    report = repair_dataset(synth_copy, reference=reference)
    assert report.changed
    written = {"meta/miga.json", *(str(p.relative_to(synth_copy)) for p in episode_files(synth_copy))}
    modes = _modes(synth_copy)
    # 0o664, not a fixed 0o644: the mode follows the umask
    assert _wrong({k: modes[k] for k in written}, 0o664) == {}
    assert [k for k, v in modes.items() if v & 0o044 != 0o044] == []  # nothing unreadable to the group


def test_tagged_dataset_files_follow_umask_022(tmp_path, umask):
    from miga_dataset.scripts.tag import main as tag_main

    umask(0o022)
    plain = make_plain_dataset(tmp_path / "plain", "me/plain")
    assert tag_main(["--root", str(plain), "--platform", "ur10", "--gripper", "ur10_suction_cup"]) == 0
    # what miga-tag rewrites (its videos stay as LeRobot's writer left them)
    modes = {k: v for k, v in _modes(plain).items() if k.startswith(("data/", "meta/"))}
    assert any(k.startswith("data/") for k in modes) and any(k.startswith("meta/episodes/") for k in modes)
    assert _wrong(modes, 0o644) == {}


@pytest.mark.parametrize("mask", [0o022, 0o002], ids=["umask022", "umask002"])
def test_checkpoint_weights_follow_the_umask(tmp_path, umask, mask):
    from gvla_helpers import make_policy

    umask(mask)
    out = tmp_path / "ckpt"
    make_policy().save_pretrained(out)
    modes = _modes(out)
    assert "model.safetensors" in modes  # safetensors writes it through a 0600 temporary file
    assert _wrong(modes, 0o666 & ~mask) == {}
