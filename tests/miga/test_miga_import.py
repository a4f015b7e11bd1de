"""miga-import: the published (LIBERO-style LeRobot) layout into a MiGA dataset."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pyarrow.compute as pc
import pyarrow.parquet as pq
import pytest
from miga_testlib import IMAGE_SIZE, leftovers

from miga_dataset import importer
from miga_dataset.importer import import_published
from miga_dataset.metadata import MigaMetadata
from miga_dataset.schema import GRIPPER_KEYS, MigaFormatError
from miga_dataset.scripts.import_published import main as import_main
from miga_dataset.validate import validate_dataset
from miga_taxonomy import default_taxonomy, feature_vocabulary

GRIPPER_MAP = {
    "0": {"platform": "franka_panda", "type": "parallel_jaw", "instance": "franka_hand"},
    "3": {
        "platform": "ur10",
        "type": "suction",
        "instance": "ur10_suction_cup",
        "description": "the UR10's suction cup, used from above",
    },
}
EPISODES = [
    (0, 5, "pick up the dvd case"),
    (3, 4, "lift the dvd case from above"),
    (0, 6, "pick up the dvd case"),
]


def _frames(ep: int, n: int):
    rng = np.random.default_rng(ep)
    for t in range(n):
        img = np.zeros((IMAGE_SIZE, IMAGE_SIZE, 3), np.uint8)
        img[..., 0] = 10 * t
        img[4 + ep : 12 + ep, 8:20] = (200, 50, 30)
        yield {
            "image": img,
            "wrist_image": np.roll(img, 5, axis=1),
            "state": rng.normal(size=8).astype(np.float32),
            "actions": rng.normal(size=7).astype(np.float32),
        }


def build_published(root: Path, *, video: bool = False) -> Path:
    """A published-layout dataset (LeRobot v3.0) with images in the parquet files (or videos)."""
    from lerobot.datasets import LeRobotDataset

    dtype = "video" if video else "image"
    feats = {
        "image": {
            "dtype": dtype,
            "shape": (IMAGE_SIZE, IMAGE_SIZE, 3),
            "names": ["height", "width", "channel"],
        },
        "wrist_image": {
            "dtype": dtype,
            "shape": (IMAGE_SIZE, IMAGE_SIZE, 3),
            "names": ["height", "width", "channel"],
        },
        "state": {"dtype": "float32", "shape": (8,), "names": ["state"]},
        "actions": {"dtype": "float32", "shape": (7,), "names": ["actions"]},
        "gripper_id": {"dtype": "int32", "shape": (1,), "names": None},
    }
    ds = LeRobotDataset.create(
        "miga/published",
        fps=10,
        features=feats,
        root=root,
        robot_type="panda",
        use_videos=video,
        video_backend="pyav",
    )
    for ep, (gid, n, task) in enumerate(EPISODES):
        for fr in _frames(ep, n):
            ds.add_frame({**fr, "gripper_id": np.array([gid], np.int32), "task": task})
        ds.save_episode(parallel_encoding=False)
    ds.finalize()
    return root


def to_v21(src: Path, dst: Path) -> Path:
    """The same data in the LeRobot v2.1 layout (one parquet per episode, jsonl metadata)."""
    (dst / "meta").mkdir(parents=True)
    info = json.loads((src / "meta" / "info.json").read_text())
    info.update(
        codebase_version="v2.1",
        chunks_size=1000,
        data_path="data/chunk-{episode_chunk:03d}/episode_{episode_index:06d}.parquet",
    )
    (dst / "meta" / "info.json").write_text(json.dumps(info))
    table = pq.read_table(sorted(src.glob("data/*/*.parquet"))[0])
    (dst / "data" / "chunk-000").mkdir(parents=True)
    lines = []
    for ep, (_, n, task) in enumerate(EPISODES):
        sub = table.filter(pc.equal(table.column("episode_index"), ep))
        pq.write_table(sub, dst / "data" / "chunk-000" / f"episode_{ep:06d}.parquet")
        lines.append(json.dumps({"episode_index": ep, "tasks": [task], "length": n}))
    (dst / "meta" / "episodes.jsonl").write_text("\n".join(lines))
    tasks = sorted({t for *_, t in EPISODES}, key=[t for *_, t in EPISODES].index)
    (dst / "meta" / "tasks.jsonl").write_text(
        "\n".join(json.dumps({"task_index": i, "task": t}) for i, t in enumerate(tasks))
    )
    return dst


@pytest.fixture(scope="module")
def published(tmp_path_factory):
    return build_published(tmp_path_factory.mktemp("pub") / "published")


@pytest.fixture
def gmap(tmp_path) -> Path:
    p = tmp_path / "gripper_map.json"
    p.write_text(json.dumps(GRIPPER_MAP))
    return p


def _check_imported(root: Path, src_frames_tol: float = 0.5):
    from lerobot.datasets import LeRobotDataset

    assert validate_dataset(root) == []
    meta = MigaMetadata("me/imported", root=root)
    assert [e.instance for e in meta.episodes] == ["franka_hand", "ur10_suction_cup", "franka_hand"]
    assert [e.platform for e in meta.episodes] == ["franka_panda", "ur10", "franka_panda"]
    assert all(e.origin == "imported" and e.success for e in meta.episodes)
    assert [e.task for e in meta.episodes] == [t for *_, t in EPISODES]
    # the whole taxonomy's vocabulary, stored in the features (read with plain LeRobot)
    ds = LeRobotDataset("me/imported", root=root, video_backend="pyav")
    assert feature_vocabulary(ds.meta.features) == default_taxonomy().vocabulary() == meta.vocabulary
    # the gripper-specific text: the map's description, else the taxonomy's; the task is untouched
    franka = default_taxonomy().instance("franka_hand").description
    assert [e.gripper_description for e in meta.episodes] == [
        franka,
        "the UR10's suction cup, used from above",
        franka,
    ]
    i = 0
    for ep, (_, n, _) in enumerate(EPISODES):
        for fr in _frames(ep, n):
            item = ds[i]
            np.testing.assert_array_equal(item["observation.state"].numpy(), fr["state"])
            np.testing.assert_array_equal(item["action"].numpy(), fr["actions"])
            front = item["observation.images.front"].numpy().transpose(1, 2, 0) * 255
            assert np.abs(front - fr["image"]).mean() < 8.0
            inst = feature_vocabulary(ds.meta.features)["instance"][int(item[GRIPPER_KEYS["instance"]])]
            assert inst == meta.episodes[ep].instance
            i += 1


def test_import_v30_images(published, gmap, tmp_path, capsys):
    out = tmp_path / "imported"
    assert (
        import_main(
            [
                "--repo_id",
                "me/imported",
                "--root",
                str(out),
                "--src_root",
                str(published),
                "--gripper_map",
                str(gmap),
                "--category",
                "flat",
            ]
        )
        == 0
    )
    _check_imported(out)
    assert MigaMetadata("me/imported", root=out).episodes[0].category == "flat"


def test_import_v21_layout(published, gmap, tmp_path):
    src = to_v21(published, tmp_path / "v21")
    out = tmp_path / "imported"
    import_published(src, gmap, "me/imported", out, progress=False)
    _check_imported(out)


def test_import_videos(tmp_path, gmap):
    src = build_published(tmp_path / "pub_video", video=True)
    out = tmp_path / "imported"
    import_published(src, gmap, "me/imported", out, progress=False)
    _check_imported(out)


def _expect_clean_failure(capsys, out: Path, args: list[str], message: str):
    assert import_main(args) == 2
    err = capsys.readouterr().err
    assert message in err, err
    assert not out.exists() and leftovers(out.parent, out.name) == []


def test_import_errors_are_clear_and_leave_nothing(published, tmp_path, capsys):
    out = tmp_path / "imported"
    base = ["--repo_id", "me/imported", "--root", str(out), "--src_root", str(published)]
    bad = tmp_path / "bad_map.json"

    bad.write_text(json.dumps({"0": GRIPPER_MAP["0"]}))
    _expect_clean_failure(capsys, out, [*base, "--gripper_map", str(bad)], "gripper_id(s) [3] of")
    bad.write_text(json.dumps({**GRIPPER_MAP, "3": {**GRIPPER_MAP["3"], "type": "parallel_jaw"}}))
    _expect_clean_failure(
        capsys,
        out,
        [*base, "--gripper_map", str(bad)],
        "instance 'ur10_suction_cup' is of type 'suction', not 'parallel_jaw'",
    )
    bad.write_text(json.dumps({**GRIPPER_MAP, "3": {**GRIPPER_MAP["3"], "instance": "vacuum_9000"}}))
    _expect_clean_failure(
        capsys, out, [*base, "--gripper_map", str(bad)], "unknown gripper instance 'vacuum_9000'"
    )
    _expect_clean_failure(
        capsys, out, [*base, "--gripper_map", str(tmp_path / "nope.json")], "does not exist"
    )

    good = tmp_path / "map.json"
    good.write_text(json.dumps(GRIPPER_MAP))
    for key, edit, message in (
        ("missing key", lambda f: f.pop("wrist_image"), "missing key 'wrist_image'"),
        ("state shape", lambda f: f["state"].update(shape=[9]), "'state' has shape (9,), expected (8,)"),
        ("image shape", lambda f: f["image"].update(shape=[32, 32]), "'image' must be an RGB image or video"),
        (
            "gripper id dtype",
            lambda f: f["gripper_id"].update(dtype="float32"),
            "'gripper_id' must be an integer",
        ),
    ):
        src = tmp_path / key.replace(" ", "_")
        shutil.copytree(published, src)
        info = json.loads((src / "meta" / "info.json").read_text())
        edit(info["features"])
        (src / "meta" / "info.json").write_text(json.dumps(info))
        args = [
            "--repo_id",
            "me/imported",
            "--root",
            str(out),
            "--src_root",
            str(src),
            "--gripper_map",
            str(good),
        ]
        _expect_clean_failure(capsys, out, args, message)
    _expect_clean_failure(
        capsys,
        out,
        [
            "--repo_id",
            "me/imported",
            "--root",
            str(out),
            "--src_root",
            str(tmp_path / "missing"),
            "--gripper_map",
            str(good),
        ],
        "does not exist",
    )


def test_import_failure_midway_leaves_nothing(published, gmap, tmp_path, monkeypatch):
    calls = {"n": 0}
    real = importer._decode_image

    def flaky(value, root):
        calls["n"] += 1
        if calls["n"] > 14:  # fails inside the second episode, after the first was saved
            raise OSError("disk full")
        return real(value, root)

    monkeypatch.setattr(importer, "_decode_image", flaky)
    out = tmp_path / "imported"
    with pytest.raises(OSError, match="disk full"):
        import_published(published, gmap, "me/imported", out, progress=False)
    assert not out.exists() and leftovers(tmp_path, "imported") == []


def test_gripper_map_parse_errors(tmp_path):
    for raw, message in (
        ({"x": GRIPPER_MAP["0"]}, "not an integer gripper_id"),
        ({"0": {"platform": "franka_panda"}}, "must map to"),
        ({"0": {**GRIPPER_MAP["0"], "colour": "red"}}, "must map to"),
        ({"0": {**GRIPPER_MAP["0"], "description": ""}}, "description must be a non-empty string"),
        ({}, "expected a JSON object"),
        ({"0": {**GRIPPER_MAP["0"], "platform": "robot_x"}}, "unknown platform 'robot_x'"),
    ):
        with pytest.raises(MigaFormatError, match=message):
            importer.load_gripper_map(raw)
