"""miga-validate catches each kind of corruption it claims to, and says where."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from miga_testlib import make_plain_dataset

from miga_dataset.schema import GRIPPER_KEYS, SUBSTEP_KEY
from miga_dataset.scripts.validate import main as validate_main
from miga_dataset.validate import validate_dataset


def _edit_json(path: Path, fn: Callable[[dict], None]) -> None:
    d = json.loads(path.read_text())
    fn(d)
    path.write_text(json.dumps(d))


def _edit_parquet(root: Path, sub: str, fn: Callable[[pa.Table], pa.Table]) -> None:
    path = sorted(root.glob(f"{sub}/*/*.parquet"))[0]
    pq.write_table(fn(pq.read_table(path)), path)


def _set_col(table: pa.Table, name: str, fn) -> pa.Table:
    i = table.column_names.index(name)
    values = fn(table.column(name).to_pylist())
    return table.set_column(i, table.schema.field(i), pa.array(values, type=table.schema.field(i).type))


def miga_json(fn):
    return lambda root: _edit_json(root / "meta" / "miga.json", fn)


def info_json(fn):
    return lambda root: _edit_json(root / "meta" / "info.json", fn)


def stats_json(fn):
    return lambda root: _edit_json(root / "meta" / "stats.json", fn)


def episodes_col(name, fn):
    return lambda root: _edit_parquet(root, "meta/episodes", lambda t: _set_col(t, name, fn))


def data_col(name, fn):
    return lambda root: _edit_parquet(root, "data", lambda t: _set_col(t, name, fn))


def _first_episode(values, new):
    return [new, *values[1:]]


def _swap_instance(values):
    return [1 - v if i < 3 else v for i, v in enumerate(values)]


CORRUPTIONS = {
    "no miga.json": (lambda r: (r / "meta" / "miga.json").unlink(), "meta/miga.json: missing"),
    "format version": (miga_json(lambda d: d.update(format_version="3.0")), "is not supported"),
    "older format": (
        miga_json(lambda d: d.update(format_version="1.0")),
        "is an older MiGA layout",
    ),
    "cached vocabulary differs": (
        miga_json(lambda d: d["vocabulary"]["instance"].reverse()),
        "its cached vocabulary",
    ),
    "cached sub-steps differ": (
        miga_json(lambda d: d["substep_vocabulary"].pop()),
        "its cached substep_vocabulary",
    ),
    "features hold no vocabulary": (
        info_json(lambda d: d["features"][GRIPPER_KEYS["instance"]].update(names=["instance"])),
        "feature 'observation.gripper.instance' has names ['instance'], which hold no vocabulary",
    ),
    "sub-step feature holds no vocabulary": (
        info_json(lambda d: d["features"][SUBSTEP_KEY].update(names=["substep"])),
        "hold no sub-step vocabulary",
    ),
    "duplicate vocabulary": (
        miga_json(lambda d: d["vocabulary"]["instance"].append("franka_hand")),
        "has duplicate names",
    ),
    "no descriptor": (
        miga_json(lambda d: d["gripper_instances"].pop("franka_hand")),
        "has no entry in gripper_instances",
    ),
    "bad descriptor": (
        miga_json(lambda d: d["gripper_instances"]["franka_hand"].update(descriptor=[1.0])),
        "descriptor must be",
    ),
    "type vs taxonomy": (
        miga_json(lambda d: d["gripper_instances"]["franka_hand"].update(type="suction")),
        "the taxonomy says",
    ),
    "sub-step without description": (
        miga_json(lambda d: d["substep_descriptions"].pop("grasp")),
        "sub-step 'grasp' has no description",
    ),
    "state shape": (
        info_json(lambda d: d["features"]["observation.state"].update(shape=[7])),
        "expected float32 (8,)",
    ),
    "missing identity feature": (
        info_json(lambda d: d["features"].pop(GRIPPER_KEYS["type"])),
        "missing feature 'observation.gripper.type'",
    ),
    "depth not native": (
        info_json(lambda d: d["features"]["observation.images.front_depth"]["info"].pop("is_depth_map")),
        "not marked as a LeRobot depth map",
    ),
    "depth unit": (
        info_json(lambda d: d["features"]["observation.images.wrist_depth"]["info"].pop("depth_unit")),
        "has no depth_unit",
    ),
    "episode count": (info_json(lambda d: d.update(total_episodes=7)), "total_episodes is 7"),
    "missing episode column": (
        lambda r: _edit_parquet(r, "meta/episodes", lambda t: t.drop_columns(["miga/success"])),
        "missing per-episode column(s) ['miga/success']",
    ),
    "success not a flag": (
        lambda r: _edit_parquet(
            r,
            "meta/episodes",
            lambda t: t.set_column(
                t.column_names.index("miga/success"),
                "miga/success",
                pa.array([None] * t.num_rows, pa.bool_()),
            ),
        ),
        "miga/success is None, expected a bool",
    ),
    "unknown instance name": (
        episodes_col("miga/instance", lambda v: _first_episode(v, "my_own_gripper")),
        "is not in vocabulary['instance']",
    ),
    "episode type mismatch": (
        episodes_col("miga/type", lambda v: _first_episode(v, "suction")),
        "is of type 'parallel_jaw'",
    ),
    "bad category": (
        episodes_col("miga/category", lambda v: _first_episode(v, "kitchen")),
        "category 'kitchen'",
    ),
    "success with failure mode": (
        episodes_col("miga/failure_mode", lambda v: _first_episode(v, "drop")),
        "marked successful but has failure_mode",
    ),
    "instance index out of range": (
        data_col(GRIPPER_KEYS["instance"], lambda v: [99, *v[1:]]),
        "data episode 0 frame 0: observation.gripper.instance=99",
    ),
    "frames disagree with episode": (
        data_col(GRIPPER_KEYS["instance"], lambda v: [1] * len(v)),
        "observation.gripper.instance=1 reads 'robotiq_2f85' in the features' vocabulary but the episode's "
        "miga/instance says 'franka_hand'",
    ),
    "identity changes in episode": (
        data_col(GRIPPER_KEYS["platform"], lambda v: [0, 0, 5, *v[3:]]),
        "changes inside the episode",
    ),
    "sub-step out of range": (
        data_col(SUBSTEP_KEY, lambda v: [*v[:-1], 999]),
        "substep_index=999 is outside the sub-step vocabulary",
    ),
    "missing quantile": (
        stats_json(lambda d: d["observation.state"].pop("q50")),
        "missing statistic(s) ['q50']",
    ),
    "stats vs data": (
        stats_json(lambda d: d["action"].update(min=[5.0] * 7)),
        "action.min does not match the data",
    ),
    "stats out of order": (
        stats_json(lambda d: d["observation.state"].update(q10=[9.0] * 8)),
        "q10 > q50 (statistics out of order)",
    ),
    "stats count": (stats_json(lambda d: d["observation.state"].update(count=[3])), "count is 3"),
    "per-episode stats": (
        lambda r: _edit_parquet(r, "meta/episodes", lambda t: t.drop_columns(["stats/action/q99"])),
        "per-episode statistics of 'action' lack ['q99']",
    ),
    "frame count": (episodes_col("length", lambda v: [v[0] + 1, *v[1:]]), "frames in the data but length"),
    "missing video": (
        lambda r: [p.unlink() for p in r.glob("videos/observation.images.wrist/*/*.mp4")],
        "of 'observation.images.wrist' is missing",
    ),
    "video cut to a third": (
        lambda r: _cut_video(r, "observation.images.front"),
        "would raise FrameTimestampError",
    ),
    "depth video of random bytes": (
        lambda r: _random_video(r, "observation.images.front_depth"),
        "cannot be decoded past frame 0",
    ),
    "NaN in action": (
        data_col("action", lambda v: [v[0], [float("nan"), *v[1][1:]], *v[2:]]),
        "data episode 0 frame 1: 'action' holds non-finite values (NaN at dimension(s) [0])",
    ),
    "inf in state": (
        data_col("observation.state", lambda v: [*v[:3], [*v[3][:7], float("inf")], *v[4:]]),
        "'observation.state' holds non-finite values (inf at dimension(s) [7])",
    ),
    "NaN in environment state": (
        data_col("observation.environment_state", lambda v: [[float("nan")] * len(v[0]), *v[1:]]),
        "'observation.environment_state' holds non-finite values (NaN",
    ),
}


def _video(root: Path, key: str) -> Path:
    return sorted(root.glob(f"videos/{key}/*/*.mp4"))[0]


def _cut_video(root: Path, key: str) -> None:
    path = _video(root, key)
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 3])


def _random_video(root: Path, key: str) -> None:
    path = _video(root, key)
    path.write_bytes(np.random.default_rng(0).integers(0, 256, path.stat().st_size, dtype=np.uint8).tobytes())


def test_valid_dataset_passes(synth_dataset, capsys):
    root, plan = synth_dataset
    assert validate_dataset(root) == []
    assert validate_main(["--repo_id", plan.repo_id, "--root", str(root)]) == 0
    assert "valid MiGA dataset" in capsys.readouterr().out


@pytest.mark.parametrize("kind", list(CORRUPTIONS))
def test_validate_catches(kind, synth_copy):
    corrupt, expected = CORRUPTIONS[kind]
    corrupt(synth_copy)
    problems = [str(p) for p in validate_dataset(synth_copy)]
    assert any(expected in p for p in problems), f"{kind}: expected {expected!r} in {problems}"


@pytest.mark.parametrize("kind", ["video cut to a third", "depth video of random bytes"])
def test_damaged_video_fails_lerobot_and_validate_says_so(kind, synth_copy, capsys):
    """What validate reports is what LeRobotDataset trips on; --quick skips the decoding."""
    from lerobot.datasets import LeRobotDataset

    CORRUPTIONS[kind][0](synth_copy)
    ds = LeRobotDataset("x/y", root=synth_copy, video_backend="pyav")
    with pytest.raises(Exception):  # noqa: B017  (FrameTimestampError, or PyAV's InvalidDataError)
        ds[len(ds) - 1]
    assert validate_main(["--root", str(synth_copy)]) == 1
    assert CORRUPTIONS[kind][1] in capsys.readouterr().out
    assert validate_main(["--root", str(synth_copy), "--quick", "true"]) == 0
    assert "valid MiGA dataset" in capsys.readouterr().out


def test_cli_lists_every_problem_with_location(synth_copy, capsys):
    CORRUPTIONS["missing quantile"][0](synth_copy)
    CORRUPTIONS["bad category"][0](synth_copy)
    assert validate_main(["--repo_id", "x/y", "--root", str(synth_copy)]) == 1
    out = capsys.readouterr().out
    assert "2 problem(s)" in out
    assert "meta/stats.json: observation.state: missing statistic(s) ['q50']" in out
    assert "meta/episodes episode 0: category 'kitchen'" in out


def test_plain_lerobot_dataset_is_not_miga(tmp_path):

    root = make_plain_dataset(tmp_path / "plain", "me/plain", n_episodes=1, length=3)
    problems = [str(p) for p in validate_dataset(root)]
    assert any(
        "meta/miga.json: missing (not a MiGA dataset; make it one with miga-tag)" in p for p in problems
    )
    assert np.any(["missing feature 'observation.gripper.platform'" in p for p in problems])
