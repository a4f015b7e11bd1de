"""Round trip: generate, load with plain LeRobotDataset, compare with what the source produced."""

from __future__ import annotations

import shutil
import subprocess
import sys

import numpy as np
import pytest
from miga_testlib import IMAGE_SIZE

from miga_dataset.metadata import MigaMetadata
from miga_dataset.schema import GRIPPER_KEYS, SUBSTEP_KEY, depth_key, rgb_key
from miga_dataset.sources import Cell, EpisodeSpec, make_source
from miga_dataset.validate import validate_dataset
from miga_taxonomy import default_taxonomy, feature_vocabulary, vocabulary_names


def _replay(plan, ep):
    """Frames the source produces for a stored episode (same seed, same failure draw)."""
    source = make_source(plan.source, **plan.source_options)
    cell = Cell(ep.task_name, ep.platform, ep.instance)
    source.open(cell)
    spec = EpisodeSpec(cell, 0, ep.seed, inject_failure=ep.failure_mode not in ("", "natural"))
    episode = source.episode(spec)
    frames = list(episode.frames())
    source.close()
    return episode, frames


def _compare(ds, meta, plan, rgb_tol: float):
    # the vocabularies of record, read from the features with plain LeRobot
    vocab = feature_vocabulary(ds.meta.features)
    substeps = vocabulary_names(ds.meta.features[SUBSTEP_KEY])
    assert vocab == meta.vocabulary and substeps == meta.substep_vocabulary
    start = 0
    for ep in meta.episodes:
        episode, frames = _replay(plan, ep)
        assert len(frames) == ep.length
        assert episode.header.instruction == ep.task
        assert episode.success == ep.success
        for t, fr in enumerate(frames):
            item = ds[start + t]
            assert int(item["episode_index"]) == ep.episode_index and int(item["frame_index"]) == t
            np.testing.assert_array_equal(item["observation.state"].numpy(), fr.state)
            np.testing.assert_array_equal(item["action"].numpy(), fr.action)
            if fr.environment_state is not None:
                np.testing.assert_array_equal(
                    item["observation.environment_state"].numpy(), fr.environment_state
                )
            assert substeps[int(item[SUBSTEP_KEY])] == fr.substep
            for level in ("platform", "type", "instance"):
                assert vocab[level][int(item[GRIPPER_KEYS[level]])] == getattr(ep, level)
            assert item["task"] == ep.task
            for cam, img in fr.images.items():
                got = (item[rgb_key(cam)].numpy().transpose(1, 2, 0) * 255).astype(np.float64)
                assert np.abs(got - img).mean() < rgb_tol, cam
            for cam, d in fr.depth.items():
                got = item[depth_key(cam)].numpy()[0]  # metres (depth_output_unit="m")
                # LeRobot's 12-bit log quantisation over [0.01, 10] m (< 1 mm per quantum near 1 m);
                # beyond the range (the simulator's far plane) depth saturates at 10 m
                np.testing.assert_allclose(got, np.clip(d, 0.01, 10.0), atol=2e-3, rtol=2e-3)
        start += ep.length


def test_generated_roundtrip_with_plain_lerobot(synth_dataset):
    from lerobot.datasets import LeRobotDataset

    root, plan = synth_dataset
    assert validate_dataset(root) == []
    ds = LeRobotDataset(plan.repo_id, root=root, video_backend="pyav", depth_output_unit="m")
    meta = MigaMetadata(plan.repo_id, root=root)
    assert len(meta.episodes) == 6 and len(ds) == sum(e.length for e in meta.episodes)
    # frame features, LeRobot-native depth, depth in metres
    assert set(ds.meta.depth_keys) == {depth_key("front"), depth_key("wrist")}
    assert ds.meta.features[depth_key("front")]["info"]["depth_unit"] == "m"
    assert tuple(ds.meta.features[rgb_key("front")]["shape"]) == (IMAGE_SIZE, IMAGE_SIZE, 3)
    # metadata API
    assert meta.info.format_version == "2.0"
    tax = default_taxonomy()
    # the whole taxonomy's vocabularies, in the features and in the miga.json cache
    assert meta.vocabulary == tax.vocabulary() == meta.info.vocabulary
    assert meta.substep_vocabulary == tax.substep_vocabulary() == meta.info.substep_vocabulary
    assert ds.meta.features[GRIPPER_KEYS["instance"]]["names"] == {"vocabulary": tax.vocabulary()["instance"]}
    # the task is the objective only, the same for both grippers; the gripper text is its own field
    assert {e.task for e in meta.episodes} == {"lift the box"}
    descs = {e.instance: e.gripper_description for e in meta.episodes}
    assert descs["franka_hand"] != descs["ur10_suction_cup"]
    assert tax.instance("ur10_suction_cup").description in descs["ur10_suction_cup"]
    assert (
        meta.info.descriptor("ur10_suction_cup")[-1] == 0.0 and len(meta.info.descriptor("franka_hand")) == 8
    )
    assert {"approach", "grasp", "lift"} <= set(meta.info.substep_descriptions)
    failures = [e for e in meta.episodes if not e.success]
    assert len(failures) == 1 and failures[0].failure_mode == "drop"
    assert meta.select(instance="ur10_suction_cup") == [3, 4, 5]
    segs = meta.substep_segments(0)
    assert [s[0] for s in segs] == ["approach", "grasp", "lift"] and segs[-1][2] == meta.episodes[0].length
    # frames, metadata and depth against the source's own output
    _compare(ds, meta, plan, rgb_tol=12.0)
    # LeRobot's own episode filter sees the MiGA columns
    sel = LeRobotDataset(
        plan.repo_id, root=root, video_backend="pyav", episode_filter=lambda e: e["miga/success"] is False
    )
    assert sel.episodes == [failures[0].episode_index]


def test_policy_features_exclude_substep(synth_dataset):
    from lerobot.datasets import LeRobotDatasetMetadata
    from lerobot.utils.feature_utils import dataset_to_policy_features

    root, plan = synth_dataset
    feats = dataset_to_policy_features(LeRobotDatasetMetadata(plan.repo_id, root=root).features)
    assert SUBSTEP_KEY not in feats  # a label, never a policy input
    assert GRIPPER_KEYS["instance"] in feats and "observation.images.front_depth" in feats


@pytest.fixture(scope="module")
def sim_dataset(tmp_path_factory):
    envs = pytest.importorskip("miga_envs")
    if not any(t["name"] == "Minimal" for t in envs.list_tasks()):
        pytest.skip("miga/Minimal-v0 is not registered")
    from miga_dataset.generate import GenerationPlan, generate

    root = tmp_path_factory.mktemp("sim") / "ds"
    plan = GenerationPlan(
        repo_id="test/miga_sim",
        tasks=["Minimal"],
        platforms=["franka_panda"],
        grippers=["franka_hand"],
        episodes_per_cell=2,
        episodes_per_part=2,
        failure_rate=0.5,
        seed=3,
        source="expert",
        source_options={"image_size": IMAGE_SIZE, "max_steps": 60},
    )
    generate(plan, root, num_workers=0, progress=False)
    return root, plan


def test_simulator_roundtrip(sim_dataset):
    """miga/Minimal-v0 with its expert (miga_envs.make_expert): what the simulator produced comes back."""
    from lerobot.datasets import LeRobotDataset

    root, plan = sim_dataset
    assert validate_dataset(root) == []
    meta = MigaMetadata(plan.repo_id, root=root)
    assert [e.success for e in meta.episodes].count(True) >= 1
    assert meta.episodes[0].category == "flat" and meta.episodes[0].strategy == "pinch_top"
    ds = LeRobotDataset(plan.repo_id, root=root, video_backend="pyav", depth_output_unit="m")
    _compare(ds, meta, plan, rgb_tol=20.0)


def test_lerobot_dataset_viz_and_miga_view(synth_dataset, tmp_path):
    root, plan = synth_dataset
    env = {"HF_HUB_OFFLINE": "1", "SVT_LOG": "1", "PATH": "/usr/bin:/bin"}
    viz = shutil.which("lerobot-dataset-viz", path=str(sys.prefix) + "/bin")
    r = subprocess.run(
        [
            viz,
            "--repo-id",
            plan.repo_id,
            "--root",
            str(root),
            "--episode-index",
            "3",
            "--save",
            "1",
            "--output-dir",
            str(tmp_path / "viz"),
            "--mode",
            "local",
        ],
        capture_output=True,
        text=True,
        env=env,
        timeout=240,
    )
    assert r.returncode == 0, r.stderr[-2000:]
    assert list((tmp_path / "viz").glob("*.rrd"))

    from miga_dataset.scripts.view import main

    out = tmp_path / "ep.rrd"
    assert (
        main(["--repo_id", plan.repo_id, "--root", str(root), "--episode_index", "4", "--save", str(out)])
        == 0
    )
    assert out.stat().st_size > 1000
    assert (
        main(["--repo_id", plan.repo_id, "--root", str(root), "--episode_index", "99", "--save", str(out)])
        == 2
    )


@pytest.fixture(scope="module")
def expert_dataset(tmp_path_factory):
    envs = pytest.importorskip("miga_envs")
    try:
        envs.make_expert  # noqa: B018
    except (ImportError, AttributeError):
        pytest.skip("miga_envs has no experts yet")
    if not any(t["name"] == "FlatCase" for t in envs.list_tasks()):
        pytest.skip("miga/FlatCase-v0 is not registered")
    from miga_dataset.generate import GenerationPlan, generate

    root = tmp_path_factory.mktemp("expert") / "ds"
    plan = GenerationPlan(
        repo_id="test/miga_expert",
        tasks=["FlatCase"],
        platforms=["franka_panda"],
        grippers=["robotiq_2f85"],
        episodes_per_cell=2,
        episodes_per_part=2,
        failure_rate=0.5,
        seed=4,
        source="expert",
        source_options={"image_size": IMAGE_SIZE, "failure_modes": ["early_release", "missed_grasp"]},
    )
    generate(plan, root, num_workers=0, progress=False)
    return root, plan


def test_expert_roundtrip(expert_dataset):
    """miga_envs experts (gripper-specific strategy, sub-steps, an expert-made failure) round trip."""
    from lerobot.datasets import LeRobotDataset

    root, plan = expert_dataset
    assert validate_dataset(root) == []
    meta = MigaMetadata(plan.repo_id, root=root)
    assert [e.success for e in meta.episodes].count(False) == 1
    failed = next(e for e in meta.episodes if not e.success)
    assert failed.failure_mode in ("early_release", "missed_grasp")
    assert all(e.strategy == "push_to_edge_side_grasp" for e in meta.episodes)
    assert {"push_to_edge", "grasp", "lift"} <= set(meta.info.substep_vocabulary)
    ds = LeRobotDataset(plan.repo_id, root=root, video_backend="pyav", depth_output_unit="m")
    _compare(ds, meta, plan, rgb_tol=20.0)
