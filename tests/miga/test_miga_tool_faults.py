"""Faults of miga-merge / miga-tag / miga-import on bad or unlucky input: one clear line, exit 2,
nothing written (a dataset given twice, a full disk, a retag, an unknowable layout, a file as a
dataset folder)."""

from __future__ import annotations

import errno
import json
import os
import shutil

import numpy as np
import pytest
from miga_testlib import leftovers, make_plain_dataset, tree_digest

from miga_dataset import tagger
from miga_dataset.episodes import read_episode_table, read_frame_columns
from miga_dataset.metadata import read_miga_info
from miga_dataset.schema import EPISODE_COLUMNS, GRIPPER_KEYS, STATE_NAMES, features_layouts
from miga_dataset.scripts.import_published import main as import_main
from miga_dataset.scripts.merge import main as merge_main
from miga_dataset.scripts.tag import main as tag_main
from miga_dataset.validate import validate_dataset
from miga_taxonomy import default_taxonomy

NO_SPACE = os.strerror(errno.ENOSPC)


def _one_error_line(capsys, prog: str) -> str:
    """The one error line on stderr (LeRobot's progress bars may come before it)."""
    err = capsys.readouterr().err
    lines = [line for line in err.replace("\r", "\n").splitlines() if line.startswith(f"{prog}: ")]
    assert "Traceback" not in err and len(lines) == 1, err
    assert lines[0].startswith(f"{prog}: error: ") and err.rstrip().endswith(lines[0]), err
    return lines[0]


def _full_disk_copyfile(real):
    """``shutil.copyfile`` on a full disk: the error names the *source* file, as shutil's sendfile
    path does (``err.filename = fsrc.name``)."""

    def copyfile(src, dst, *args, **kwargs):
        raise OSError(errno.ENOSPC, NO_SPACE, str(src), None, str(dst))

    return copyfile


# --- 1. a source given twice --------------------------------------------------------------------
def test_merge_refuses_a_source_given_twice(synth_dataset, tmp_path, capsys, monkeypatch):
    src, _ = synth_dataset
    link = tmp_path / "link"
    link.symlink_to(src, target_is_directory=True)
    copy = tmp_path / "renamed_copy"
    shutil.copytree(src, copy)
    out = tmp_path / "merged"
    monkeypatch.chdir(src.parent)
    for sources, named, what in (
        (f"[{src},{src}]", (f"source 1 ({src})", f"source 2 ({src})"), "are the same folder"),
        (f"[{src.name},./{src.name}]", ("source 1 (ds)", "source 2 (ds)"), f"are the same folder ({src})"),
        (f"[{src},{link}]", (f"source 1 ({src})", f"source 2 ({link})"), "are the same folder"),
        (f"[{src},{copy}]", (f"source 2 ({copy})", f"source 1 ({src})"), "holds the same 6 episodes as"),
    ):
        assert merge_main(["--repo_id=me/m", f"--root={out}", f"--sources={sources}"]) == 2, sources
        err = _one_error_line(capsys, "miga-merge")
        assert "--sources names one dataset twice" in err and what in err, err
        assert all(n in err for n in named) and "give each dataset once" in err, err
        assert not out.exists() and leftovers(tmp_path, "merged") == []


# --- 2. miga-merge on a full disk ---------------------------------------------------------------
def test_merge_on_a_full_disk_names_the_output(synth_dataset, tmp_path, capsys, monkeypatch):
    src, _ = synth_dataset
    out = tmp_path / "merged"
    monkeypatch.setattr(shutil, "copyfile", _full_disk_copyfile(shutil.copyfile))
    assert merge_main(["--repo_id=me/m", f"--root={out}", f"--sources=[{src}]"]) == 2
    err = _one_error_line(capsys, "miga-merge")
    assert f"--root {out}: no space left on the device to write the merged dataset" in err, err
    assert str(src) not in err, err  # the source file the OSError names is not the problem
    assert "was removed" in err and not out.exists() and leftovers(tmp_path, "merged") == []


# --- 3. a retag replaces the identity only ------------------------------------------------------
KEPT = ("success", "failure_mode", "strategy", "seed", "origin", "task_name", "category")


def test_retag_of_a_generated_dataset_keeps_its_episode_fields(synth_copy, capsys):
    root = synth_copy
    before = read_episode_table(root)
    assert any(r[EPISODE_COLUMNS["success"]] is False for r in before)  # a failure demonstration
    assert {r[EPISODE_COLUMNS["origin"]] for r in before} == {"generated"}
    args = ["--root", str(root), "--platform", "ur5", "--gripper", "robotiq_2f85", "--retag", "true"]
    assert tag_main(args) == 0, capsys.readouterr().err
    after = read_episode_table(root)
    desc = default_taxonomy().instance("robotiq_2f85").description
    for old, new in zip(before, after, strict=True):
        for field in KEPT:
            assert new[EPISODE_COLUMNS[field]] == old[EPISODE_COLUMNS[field]], (field, old, new)
        assert (new["miga/platform"], new["miga/instance"], new["miga/type"]) == (
            "ur5",
            "robotiq_2f85",
            "parallel_jaw",
        )
        assert new["miga/gripper_description"] == desc
    info = read_miga_info(root)
    frames = read_frame_columns(root, [GRIPPER_KEYS["instance"], GRIPPER_KEYS["platform"]])
    assert set(np.unique(frames[GRIPPER_KEYS["instance"]])) == {info.index("instance", "robotiq_2f85")}
    assert set(np.unique(frames[GRIPPER_KEYS["platform"]])) == {info.index("platform", "ur5")}
    assert validate_dataset(root) == []

    # a flag that would overwrite a kept field is refused, naming what, and nothing changes
    digest = tree_digest(root)
    assert tag_main([*args, "--success", "true", "--strategy", "poke"]) == 2
    err = _one_error_line(capsys, "miga-tag")
    assert "--success=true miga/success and miga/failure_mode of 1 of 6 episodes (now false)" in err, err
    assert (
        "--strategy=poke miga/strategy of 6 of 6 episodes" in err and "--overwrite_episode_fields=true" in err
    )
    assert tree_digest(root) == digest
    # ... unless asked for
    assert tag_main([*args, "--success", "true", "--overwrite_episode_fields", "true"]) == 0
    rows = read_episode_table(root)
    assert {r["miga/success"] for r in rows} == {True} and {r["miga/failure_mode"] for r in rows} == {""}
    assert [r["miga/strategy"] for r in rows] == [r["miga/strategy"] for r in before]


# --- 4. miga-tag on a full disk -----------------------------------------------------------------
@pytest.mark.parametrize("where", ["copying meta/", "writing a data file"])
def test_tag_on_a_full_disk_is_one_line_and_leaves_the_dataset(where, tmp_path, capsys, monkeypatch):
    root = make_plain_dataset(tmp_path / "ds", "me/ds", n_episodes=2, length=4)
    before = tree_digest(root)
    if where == "copying meta/":  # copytree gathers the failures into a shutil.Error list
        monkeypatch.setattr(shutil, "copyfile", _full_disk_copyfile(shutil.copyfile))
    else:

        def full(table, path, **kwargs):
            raise OSError(errno.ENOSPC, NO_SPACE, str(path))

        monkeypatch.setattr(tagger, "atomic_write_table", full)
    assert tag_main(["--root", str(root), "--platform", "ur10", "--gripper", "franka_hand"]) == 2
    err = _one_error_line(capsys, "miga-tag")
    assert f"--root {root}: no space left on the device while staging" in err, err
    assert "the dataset is unchanged" in err and "[(" not in err, err
    assert tree_digest(root) == before and not (root / tagger.STAGING).exists()


# --- 5. an unnamed 8-D state / 7-D action -------------------------------------------------------
def test_tag_refuses_an_unknowable_layout_and_takes_a_declared_one(tmp_path, capsys):
    root = make_plain_dataset(tmp_path / "ds", "me/ds", n_episodes=1, length=3, named=False)
    before = tree_digest(root)
    base = ["--root", str(root), "--platform", "ur10", "--gripper", "franka_hand"]
    assert tag_main(base) == 2
    err = _one_error_line(capsys, "miga-tag")
    assert "observation.state (8-D) and action (7-D) have no names" in err and "cannot be known" in err, err
    assert "--state_layout=miga_eef8 --action_layout=miga_eef_delta7" in err, err
    assert "--state_layout=native --action_layout=native" in err, err
    assert tree_digest(root) == before
    # joint positions are known by their names only
    assert tag_main([*base, "--state_layout", "joint_pos", "--action_layout", "native"]) == 2
    assert "a joint-position layout is known by its names" in _one_error_line(capsys, "miga-tag")
    assert tree_digest(root) == before

    assert tag_main([*base, "--state_layout", "miga_eef8", "--action_layout", "native"]) == 0
    info = read_miga_info(root)
    assert (info.state_layout, info.action_layout) == ("miga_eef8", "native")
    feats = json.loads((root / "meta" / "info.json").read_text())["features"]
    assert feats["observation.state"]["names"] == STATE_NAMES
    assert feats["action"]["names"] == [f"action_{i}" for i in range(7)]
    # every later reader of the features (the policy's trained_layout among them) sees the same
    assert features_layouts(feats) == ("miga_eef8", "native")
    assert validate_dataset(root) == []


# --- 6. miga-import of a file -------------------------------------------------------------------
def test_import_of_a_file_says_it_is_a_file(tmp_path, capsys):
    gmap = tmp_path / "map.json"
    gmap.write_text(
        json.dumps({"0": {"platform": "ur10", "type": "parallel_jaw", "instance": "franka_hand"}})
    )
    info = tmp_path / "pub" / "meta" / "info.json"
    info.parent.mkdir(parents=True)
    info.write_text("{}")
    out = tmp_path / "imported"
    for src, hint in ((gmap, ""), (info, f"(this one is the metadata of --src_root={tmp_path / 'pub'})")):
        args = ["--repo_id=me/i", f"--root={out}", f"--src_root={src}", f"--gripper_map={gmap}"]
        assert import_main(args) == 2
        err = _one_error_line(capsys, "miga-import")
        assert f"--src_root {src} is a file, not a dataset folder" in err and "does not exist" not in err, err
        assert "meta/info.json and data/" in err and hint in err, err
        assert not out.exists() and leftovers(tmp_path, "imported") == []
