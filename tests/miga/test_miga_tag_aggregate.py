"""miga-tag on a user's own datasets, and merging through LeRobot's aggregation by name."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from miga_testlib import leftovers, make_plain_dataset, synthetic_plan, tree_digest

from miga_dataset import tagger
from miga_dataset.aggregate import aggregate_miga
from miga_dataset.metadata import MigaMetadata, read_miga_info
from miga_dataset.repair import repair_dataset
from miga_dataset.schema import GRIPPER_KEYS, GRIPPER_LEVELS, SUBSTEP_KEY, MigaFormatError
from miga_dataset.scripts.merge import main as merge_main
from miga_dataset.scripts.tag import main as tag_main
from miga_dataset.validate import validate_dataset
from miga_taxonomy import default_taxonomy, feature_vocabulary


@pytest.fixture
def two_tagged(tmp_path) -> tuple[Path, Path]:
    a = make_plain_dataset(tmp_path / "a", "me/a", n_episodes=2, length=5, seed=1, task="pick the cube")
    b = make_plain_dataset(tmp_path / "b", "me/b", n_episodes=3, length=4, seed=2, task="lift the plate")
    assert (
        tag_main(["--repo_id", "me/a", "--root", str(a), "--platform", "xarm7", "--gripper", "robotiq_2f85"])
        == 0
    )
    assert (
        tag_main(
            [
                "--repo_id",
                "me/b",
                "--root",
                str(b),
                "--platform",
                "ur10",
                "--gripper",
                "ur10_suction_cup",
                "--category",
                "flat",
                "--strategy",
                "top_suction",
            ]
        )
        == 0
    )
    return a, b


def test_tag_makes_miga(two_tagged):
    from lerobot.datasets import LeRobotDataset

    a, b = two_tagged
    for root in (a, b):
        assert validate_dataset(root) == [], root
        assert leftovers(root, "x") == [] and not (root / tagger.STAGING).exists()
    meta = MigaMetadata("me/b", root=b)
    tax = default_taxonomy()
    # the whole taxonomy's vocabularies, in the features: both tags have identical features
    assert meta.vocabulary == tax.vocabulary() and meta.substep_vocabulary == tax.substep_vocabulary()
    assert _features(a) == _features(b)
    assert all(
        e.origin == "tagged" and e.strategy == "top_suction" and e.category == "flat" for e in meta.episodes
    )
    # the LeRobot task stays the recording's instruction; the gripper text is its own column
    assert {e.task for e in meta.episodes} == {"lift the plate"}
    assert {e.gripper_description for e in meta.episodes} == {tax.instance("ur10_suction_cup").description}
    assert meta.info.cameras == ["front"] and meta.info.depth_cameras == []
    ds = LeRobotDataset("me/b", root=b, video_backend="pyav")
    item = ds[5]
    vocab = feature_vocabulary(ds.meta.features)
    assert vocab["instance"][int(item[GRIPPER_KEYS["instance"]])] == "ur10_suction_cup"
    assert vocab["platform"][int(item[GRIPPER_KEYS["platform"]])] == "ur10"
    assert int(item[GRIPPER_KEYS["instance"]]) == tax.instance_index("ur10_suction_cup") != 0
    assert meta.substep_vocabulary[int(item[SUBSTEP_KEY])] == "unsegmented"


def _features(root: Path) -> dict:
    return json.loads((root / "meta" / "info.json").read_text())["features"]


def _names_per_frame(root: Path) -> list[tuple[int, str, str, str]]:
    """(episode, platform, type, instance) of every frame, read with plain LeRobot only."""
    from lerobot.datasets import LeRobotDataset

    ds = LeRobotDataset("x/any", root=root, video_backend="pyav")
    vocab = feature_vocabulary(ds.meta.features)
    table = ds.hf_dataset.with_format(None)
    return [
        (
            int(row["episode_index"]),
            *(vocab[lv][int(np.asarray(row[GRIPPER_KEYS[lv]]).reshape(-1)[0])] for lv in GRIPPER_LEVELS),
        )
        for row in table
    ]


def test_lerobot_aggregate_of_tagged_datasets_keeps_each_gripper(two_tagged, tmp_path):
    """LeRobot's own aggregate_datasets, no MiGA code: every frame keeps its episode's gripper."""
    from lerobot.datasets.aggregate import aggregate_datasets

    a, b = two_tagged
    out = tmp_path / "lerobot_merged"
    aggregate_datasets(repo_ids=["me/a", "me/b"], aggr_repo_id="me/m", roots=[a, b], aggr_root=out)
    frames = _names_per_frame(out)
    assert len(frames) == 2 * 5 + 3 * 4
    assert frames[:10] == [(e, "xarm7", "parallel_jaw", "robotiq_2f85") for e in (0,) * 5 + (1,) * 5]
    assert {f[1:] for f in frames[10:]} == {("ur10", "suction", "ur10_suction_cup")}
    assert {f[0] for f in frames[10:]} == {2, 3, 4}
    # the episode columns survive and agree with the frames; only meta/miga.json is gone
    problems = [str(p) for p in validate_dataset(out)]
    assert (
        len(problems) == 1
        and problems[0].startswith("meta/miga.json: missing")
        and "miga-repair" in problems[0]
    )
    report = repair_dataset(out)
    assert report.changed and report.lost == []
    assert validate_dataset(out) == []
    meta = MigaMetadata("me/m", root=out)
    assert [e.instance for e in meta.episodes] == ["robotiq_2f85"] * 2 + ["ur10_suction_cup"] * 3
    assert [e.strategy for e in meta.episodes] == ["demonstration"] * 2 + ["top_suction"] * 3


def test_tagged_datasets_merge_by_name(two_tagged, tmp_path, capsys):
    a, b = two_tagged
    out = tmp_path / "merged"
    assert merge_main(["--repo_id", "me/merged", "--root", str(out), "--sources", f"[{a},{b}]"]) == 0
    meta = MigaMetadata("me/merged", root=out)
    assert meta.vocabulary == default_taxonomy().vocabulary() == meta.info.vocabulary
    assert [e.instance for e in meta.episodes] == ["robotiq_2f85"] * 2 + ["ur10_suction_cup"] * 3
    frames = _names_per_frame(out)
    assert len(frames) == 2 * 5 + 3 * 4
    for e, platform, gtype, instance in frames:
        ep = meta.episodes[e]
        assert (platform, gtype, instance) == (ep.platform, ep.type, ep.instance)
    # statistics are consistent with the data (validate checks min / max / mean)
    assert validate_dataset(out) == []


USER_GRIPPER = """
[gripper_instance.{name}]
type = "parallel_jaw"
description = "{name}, a user's own two-finger gripper"
finger_count = 2
dof = 1
max_aperture_m = 0.05
mass_kg = 0.4
max_force_n = 40.0
contact = "friction"
"""


def test_datasets_with_user_grippers_merge_by_name(tmp_path, monkeypatch):
    """Different vocabularies (user grippers through MIGA_TAXONOMY_PATH): LeRobot's own feature
    check refuses them; miga-merge reconciles them by name, moving indices where needed."""
    from lerobot.datasets.aggregate import aggregate_datasets

    from miga_dataset.generate import generate

    roots = {}
    for name in ("gripper_a", "gripper_b"):
        user = tmp_path / f"{name}.toml"
        user.write_text(USER_GRIPPER.format(name=name))
        monkeypatch.setenv("MIGA_TAXONOMY_PATH", str(user))
        plan = synthetic_plan(
            f"test/{name}",
            grippers=["franka_hand", name],
            episodes_per_cell=1,
            episodes_per_part=1,
            failure_rate=0.0,
            seed=11,
        )
        roots[name] = tmp_path / name
        generate(plan, roots[name], num_workers=0, progress=False)
        assert validate_dataset(roots[name]) == []
    monkeypatch.delenv("MIGA_TAXONOMY_PATH")
    a, b = roots["gripper_a"], roots["gripper_b"]
    before_a, before_b = _names_per_frame(a), _names_per_frame(b)
    # both put their own gripper at the same index: the raw indices alone would collide
    assert feature_vocabulary(_features(a))["instance"].index("gripper_a") == feature_vocabulary(
        _features(b)
    )["instance"].index("gripper_b")
    with pytest.raises(ValueError, match="Same features is expected"):
        aggregate_datasets(repo_ids=["a", "b"], aggr_repo_id="ab", roots=[a, b], aggr_root=tmp_path / "lr")
    out = aggregate_miga([a, b], "test/merged", tmp_path / "merged")
    assert validate_dataset(out) == []
    vocab = feature_vocabulary(_features(out))
    assert vocab["instance"] == [*default_taxonomy().vocabulary()["instance"], "gripper_a", "gripper_b"]
    offset = max(e for e, *_ in before_a) + 1
    assert _names_per_frame(out) == before_a + [(e + offset, *rest) for e, *rest in before_b]
    info = read_miga_info(out)
    assert info.vocabulary == vocab and info.gripper_instances["gripper_b"]["max_force_n"] == 40.0
    assert [s.name for s in tmp_path.iterdir() if "reconcile" in s.name] == []


def test_merge_refuses_incompatible(two_tagged, synth_dataset, tmp_path):
    a, _ = two_tagged
    root, _ = synth_dataset
    with pytest.raises(MigaFormatError, match="robot_type|features differ"):
        aggregate_miga([a, root], "x/y", tmp_path / "out")
    assert not (tmp_path / "out").exists() and leftovers(tmp_path, "out") == []
    plain = make_plain_dataset(tmp_path / "plain", "me/plain", n_episodes=1, length=3)
    with pytest.raises(MigaFormatError, match="not a MiGA dataset"):
        aggregate_miga([a, plain], "x/y", tmp_path / "out")


def test_tag_errors_leave_dataset_untouched(tmp_path, capsys):
    root = make_plain_dataset(tmp_path / "ds", "me/ds", n_episodes=2, length=4)
    before = tree_digest(root)
    for args, message in (
        (["--platform", "ur10", "--gripper", "vacuum_9000"], "unknown gripper instance 'vacuum_9000'"),
        (["--platform", "robot_x", "--gripper", "franka_hand"], "unknown platform 'robot_x'"),
        (["--platform", "ur10", "--gripper", "franka_hand", "--category", "kitchen"], "--category 'kitchen'"),
        (["--gripper", "franka_hand"], "--platform and --gripper are required"),
    ):
        assert tag_main(["--repo_id", "me/ds", "--root", str(root), *args]) == 2
        assert message in capsys.readouterr().err
        assert tree_digest(root) == before


def test_tag_is_atomic(tmp_path, monkeypatch):
    root = make_plain_dataset(tmp_path / "ds", "me/ds", n_episodes=2, length=4)
    before = tree_digest(root)

    def boom(*a, **k):
        raise OSError("disk full")

    # a failure while building the new metadata ...
    monkeypatch.setattr(tagger, "write_miga_info", boom)
    with pytest.raises(OSError, match="disk full"):
        tagger.tag_dataset(root, platform="ur10", gripper="franka_hand")
    assert tree_digest(root) == before
    monkeypatch.undo()

    # ... and one in the middle of the swap (after meta/ was exchanged) roll back
    real_rename = tagger.os.rename
    calls = {"n": 0}

    def flaky_rename(src, dst):
        calls["n"] += 1
        if calls["n"] == 3:  # data/ -> backup
            raise OSError("device busy")
        return real_rename(src, dst)

    monkeypatch.setattr(tagger.os, "rename", flaky_rename)
    with pytest.raises(OSError, match="device busy"):
        tagger.tag_dataset(root, platform="ur10", gripper="franka_hand")
    monkeypatch.undo()
    after = tree_digest(root)
    assert set(after) == set(before)
    assert json.loads((root / "meta" / "info.json").read_text())["features"].keys() >= {"observation.state"}
    assert not (root / "meta" / "miga.json").exists()

    # after the rollback the dataset tags normally
    tagger.tag_dataset(root, platform="ur10", gripper="franka_hand")
    assert validate_dataset(root) == []


def test_tag_recovers_interrupted_swap(tmp_path):
    root = make_plain_dataset(tmp_path / "ds", "me/ds", n_episodes=1, length=3)
    tagger.tag_dataset(root, platform="ur10", gripper="franka_hand")
    # simulate a kill after meta/ was swapped but before data/: staging READY, old data parked
    staging, backup = root / tagger.STAGING, root / tagger.BACKUP
    staging.mkdir()
    (staging / tagger.READY).write_text("complete\n")
    backup.mkdir()
    (root / "data").rename(staging / "data")  # the "new" data still in staging
    assert tagger.recover(root) == "completed"
    assert validate_dataset(root) == []


def test_retag(tmp_path, capsys):
    root = make_plain_dataset(tmp_path / "ds", "me/ds", n_episodes=1, length=3)
    assert (
        tag_main(
            ["--repo_id", "me/ds", "--root", str(root), "--platform", "ur10", "--gripper", "franka_hand"]
        )
        == 0
    )
    assert (
        tag_main(["--repo_id", "me/ds", "--root", str(root), "--platform", "ur5", "--gripper", "soft_2f"])
        == 2
    )
    assert "pass --retag=true" in capsys.readouterr().err
    assert (
        tag_main(
            [
                "--repo_id",
                "me/ds",
                "--root",
                str(root),
                "--platform",
                "ur5",
                "--gripper",
                "soft_2f",
                "--retag",
                "true",
            ]
        )
        == 0
    )
    meta = MigaMetadata("me/ds", root=root)
    assert meta.episodes[0].instance == "soft_2f" and meta.episodes[0].type == "soft"
    assert meta.episodes[0].gripper_description == default_taxonomy().instance("soft_2f").description
    assert validate_dataset(root) == []
    assert [h["instance"] for h in meta.info.provenance["tagged"]] == ["franka_hand", "soft_2f"]


def test_tag_native_recordings_with_images(tmp_path):
    """A 6-DoF joint-space recording, images in the parquet files: tagged, valid, mergeable."""
    from lerobot.datasets import LeRobotDataset

    roots = []
    for i, (platform, gripper) in enumerate((("ur5", "robotiq_2f85"), ("ur5", "soft_2f"))):
        root = make_plain_dataset(
            tmp_path / f"rec{i}",
            f"me/rec{i}",
            n_episodes=2,
            length=4,
            seed=i,
            state_dim=6,
            action_dim=6,
            images=True,
        )
        tagger.tag_dataset(root, platform=platform, gripper=gripper)
        assert validate_dataset(root) == []
        roots.append(root)
    info = read_miga_info(roots[0])
    assert info.state_layout == "native" and info.action_layout == "native"
    out = aggregate_miga(roots, "me/recs", tmp_path / "merged")
    assert validate_dataset(out) == []
    ds = LeRobotDataset("me/recs", root=out, video_backend="pyav")
    item = ds[len(ds) - 1]
    assert tuple(item["observation.images.front"].shape) == (3, 48, 48)
    meta = MigaMetadata("me/recs", root=out)
    assert meta.info.vocabulary["instance"][int(item[GRIPPER_KEYS["instance"]])] == "soft_2f"


def test_tag_gripper_description_flag(tmp_path):
    root = make_plain_dataset(tmp_path / "ds", "me/ds", n_episodes=2, length=3, task="stack the cups")
    args = ["--repo_id", "me/ds", "--root", str(root), "--platform", "ur5", "--gripper", "robotiq_2f85"]
    assert tag_main([*args, "--gripper_description", "a Robotiq 2F-85 with soft finger pads"]) == 0
    meta = MigaMetadata("me/ds", root=root)
    assert [e.gripper_description for e in meta.episodes] == ["a Robotiq 2F-85 with soft finger pads"] * 2
    assert [e.task for e in meta.episodes] == ["stack the cups"] * 2  # the instruction is untouched
    assert validate_dataset(root) == []
