"""Action / state layouts end to end: written by ``miga-generate --action_layout``, recorded in
``meta/miga.json``, shown by ``miga-info``, checked by ``miga-validate``, kept apart by ``miga-merge``.

The joint-position layout is the simulator's ``action_layout="joint_pos"`` (LeRobot's ``<joint>.pos``
names of the arm); its recorded actions, replayed in a ``joint_pos`` env, must play the episode again.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from miga_testlib import IMAGE_SIZE

from miga_dataset.aggregate import aggregate_miga
from miga_dataset.metadata import MigaMetadata, read_miga_info
from miga_dataset.schema import LayoutMismatchError
from miga_dataset.validate import validate_dataset

REPO = "test/so101_joint_state"
SO101 = (
    "shoulder_pan.pos",
    "shoulder_lift.pos",
    "elbow_flex.pos",
    "wrist_flex.pos",
    "wrist_roll.pos",
    "gripper.pos",
)


@pytest.fixture(scope="module")
def joint_sim(tmp_path_factory) -> Path:
    """Two state-only SO-101 Minimal episodes in the joint_pos layout, through the console script."""
    from miga_dataset.scripts.generate import main

    root = tmp_path_factory.mktemp("joint") / "ds"
    args = [
        f"--repo_id={REPO}",
        f"--root={root}",
        "--tasks=[Minimal]",
        "--platforms=[so101]",
        "--grippers=[so101_jaw]",
        "--episodes_per_cell=2",
        "--failure_rate=0",
        "--render=false",
        "--action_layout=joint_pos",
    ]
    assert main(args) == 0
    return root


def _features(root: Path) -> dict:
    return json.loads((root / "meta" / "info.json").read_text())["features"]


def _frames(root: Path, episode: int) -> tuple[np.ndarray, np.ndarray]:
    from lerobot.datasets import LeRobotDataset

    table = LeRobotDataset(REPO, root=root).hf_dataset.with_format("numpy")
    ep = np.asarray(table["episode_index"]).reshape(-1) == episode
    return np.asarray(table["observation.state"])[ep], np.asarray(table["action"])[ep]


def test_generate_records_the_env_joint_pos_layout(joint_sim, capsys):
    from miga_dataset.scripts.info import main as info_main
    from miga_envs.env import MigaEnv

    env = MigaEnv(
        task="Minimal", platform="so101", gripper="so101_jaw", obs_type="state", action_layout="joint_pos"
    )
    assert env.action_names == env.state_names == SO101
    feats = _features(joint_sim)
    assert feats["action"]["names"] == list(env.action_names) and feats["action"]["shape"] == [6]
    assert feats["observation.state"]["names"] == list(env.state_names)
    info = read_miga_info(joint_sim)
    assert (info.state_layout, info.action_layout) == ("joint_pos", "joint_pos")
    assert validate_dataset(joint_sim) == []
    capsys.readouterr()
    assert info_main([f"--root={joint_sim}", f"--repo_id={REPO}"]) == 0
    out = capsys.readouterr().out
    assert "state: joint_pos (6-D: shoulder_pan.pos, shoulder_lift.pos" in out
    assert "action: joint_pos (6-D: shoulder_pan.pos" in out
    assert info_main([f"--root={joint_sim}", f"--repo_id={REPO}", "--json=true"]) == 0
    c = json.loads(capsys.readouterr().out)
    assert c["action_layout"] == "joint_pos" and c["action_names"] == list(SO101)


def test_joint_pos_actions_replay_the_episode_in_a_joint_pos_env(joint_sim):
    """The recorded action is the joint target each step commanded: replayed, the states follow."""
    from miga_envs.env import MigaEnv

    meta = MigaMetadata(REPO, root=joint_sim)
    ep = meta.episodes[0]
    assert ep.success
    states, actions = _frames(joint_sim, 0)
    assert np.ptp(actions[:, :5], axis=0).max() > 5.0, "the arm moves (degrees)"
    assert actions[:, 5].min() < 50.0 < actions[:, 5].max(), "the jaw opens (100) and closes (0)"
    env = MigaEnv(
        task="Minimal", platform="so101", gripper="so101_jaw", obs_type="state", action_layout="joint_pos"
    )
    obs, _ = env.reset(seed=int(ep.seed))
    np.testing.assert_allclose(obs["agent_pos"], states[0], atol=1e-4)
    for k, action in enumerate(actions):
        obs, _, _, _, info = env.step(action)
        if k + 1 < len(states):
            np.testing.assert_allclose(obs["agent_pos"][:5], states[k + 1][:5], atol=0.05)
    assert info["is_success"]


def test_default_layout_is_the_eef_one(synth_dataset):
    from miga_dataset.schema import ACTION_NAMES, STATE_NAMES, miga_features

    root, plan = synth_dataset
    assert "action_layout" not in plan.source_options
    info = read_miga_info(root)
    assert (info.state_layout, info.action_layout) == ("miga_eef8", "miga_eef_delta7")
    feats = _features(root)
    assert feats["action"]["names"] == ACTION_NAMES and feats["observation.state"]["names"] == STATE_NAMES
    assert miga_features(None, (), ()) == miga_features(
        None, (), (), state_names=STATE_NAMES, action_names=ACTION_NAMES
    )


def test_layout_flag_errors(tmp_path, capsys):
    from miga_dataset.scripts.generate import main

    base = [
        "--repo_id=t/x",
        "--tasks=[SyntheticLift]",
        "--platforms=[so101]",
        "--grippers=[so101_jaw]",
        "--episodes_per_cell=1",
    ]
    assert main([*base, f"--root={tmp_path / 'a'}", "--source=synthetic", "--action_layout=joint_pos"]) == 2
    err = capsys.readouterr().err
    assert "--source=synthetic records the eef_delta layout only" in err and "--source=expert" in err
    assert main([*base, f"--root={tmp_path / 'b'}", "--source=expert", "--action_layout=joints"]) == 2
    assert "unknown --action_layout 'joints'; valid: eef_delta, joint_pos" in capsys.readouterr().err
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()


def _edit(root: Path, path: str, change) -> None:
    p = root / path
    obj = json.loads(p.read_text())
    change(obj)
    p.write_text(json.dumps(obj, indent=4))


def test_validate_checks_names_against_the_layout(joint_sim, synth_copy, tmp_path):
    bad = tmp_path / "bad"
    shutil.copytree(joint_sim, bad)
    _edit(bad, "meta/info.json", lambda i: i["features"]["action"].update(names=[*SO101[:5], "jaw"]))
    problems = [str(p) for p in validate_dataset(bad)]
    assert any("'action' is declared 'joint_pos'" in p and "gripper.pos" in p for p in problems), problems

    declared_eef = tmp_path / "declared_eef"
    shutil.copytree(joint_sim, declared_eef)
    _edit(declared_eef, "meta/miga.json", lambda m: m.update(action_layout="miga_eef_delta7"))
    problems = [str(p) for p in validate_dataset(declared_eef)]
    assert any("'action' has names ['shoulder_pan.pos'" in p and "miga_eef_delta7" in p for p in problems)

    _edit(
        synth_copy,
        "meta/info.json",
        lambda i: i["features"]["observation.state"].update(names=[f"s{k}" for k in range(8)]),
    )
    problems = [str(p) for p in validate_dataset(synth_copy)]
    assert any("'observation.state' has names ['s0'" in p and "miga_eef8" in p for p in problems), problems

    _edit(synth_copy, "meta/miga.json", lambda m: m.update(state_layout="joints"))
    problems = [str(p) for p in validate_dataset(synth_copy)]
    assert any(
        "state_layout is 'joints', expected one of ('miga_eef8', 'joint_pos', 'native')" in p
        for p in problems
    )


def _so101_recording(root: Path, repo_id: str, fps: int = 30) -> Path:
    """A LeRobot SO-101 follower recording: its ``<joint>.pos`` names, one camera, no MiGA metadata."""
    from lerobot.datasets import LeRobotDataset

    feats = {
        "observation.images.front": {
            "dtype": "image",
            "shape": (IMAGE_SIZE, IMAGE_SIZE, 3),
            "names": ["height", "width", "channels"],
        },
        "observation.state": {"dtype": "float32", "shape": (6,), "names": list(SO101)},
        "action": {"dtype": "float32", "shape": (6,), "names": list(SO101)},
    }
    ds = LeRobotDataset.create(
        repo_id, fps=fps, features=feats, root=root, robot_type="so101_follower", use_videos=False
    )
    rng = np.random.default_rng(0)
    for _ in range(4):
        ds.add_frame(
            {
                "observation.images.front": rng.integers(0, 255, (IMAGE_SIZE, IMAGE_SIZE, 3), dtype=np.uint8),
                "observation.state": rng.uniform(-90, 90, 6).astype(np.float32),
                "action": rng.uniform(-90, 90, 6).astype(np.float32),
                "task": "pick up the cube",
            }
        )
    ds.save_episode(parallel_encoding=False)
    ds.finalize()
    return root


def test_tagged_lerobot_recording_is_joint_pos(tmp_path):
    from miga_dataset import tagger

    rec = _so101_recording(tmp_path / "rec", "me/so101_rec")
    tagger.tag_dataset(rec, platform="so101", gripper="so101_jaw")
    info = read_miga_info(rec)
    assert (info.state_layout, info.action_layout) == ("joint_pos", "joint_pos")
    assert validate_dataset(rec) == []


def test_merge_refuses_different_layouts_before_any_work(joint_sim, synth_dataset, tmp_path, capsys):
    from miga_dataset import tagger
    from miga_dataset.scripts.merge import main as merge_main

    eef, _ = synth_dataset
    out = tmp_path / "merged"
    with pytest.raises(LayoutMismatchError) as err:
        aggregate_miga([eef, joint_sim], "me/mixed", out)
    msg = str(err.value)
    assert "\n" not in msg and not out.exists() and not list(tmp_path.iterdir())
    assert f"{eef} [state miga_eef8 (8-D); action miga_eef_delta7 (7-D)]" in msg
    assert f"{joint_sim} [state joint_pos (6-D: shoulder_pan.pos," in msg
    assert "train on them separately" in msg and "miga-generate --action_layout=joint_pos" in msg

    # a real joint-position recording (30 fps) and eef sim data: the layouts are named, nothing written
    rec = _so101_recording(tmp_path / "rec", "me/so101_rec")
    tagger.tag_dataset(rec, platform="so101", gripper="so101_jaw")
    # drop what writing the recording printed (datasets' progress bars show once a step runs slow)
    capsys.readouterr()
    code = merge_main(["--repo_id=me/mixed", f"--root={out}", f"--sources=[{eef},{rec}]"])
    line = capsys.readouterr().err.strip()
    assert code == 2 and "\n" not in line and not out.exists()
    assert line.startswith("miga-merge: error: cannot merge datasets of different action / state layouts")
    assert f"{rec} [state joint_pos (6-D: shoulder_pan.pos" in line

    # the same layout and arm (sim joint_pos and the recording): LeRobot's own rule, one fps
    with pytest.raises(Exception, match=r"fps 30.*fps 20|fps 20.*fps 30"):
        aggregate_miga([joint_sim, rec], "me/same_layout", out)
    assert not out.exists()


@pytest.mark.parametrize(
    ("feature", "state", "action"),
    [
        ({"dtype": "float32", "shape": (6,), "names": list(SO101)}, "joint_pos", "joint_pos"),
        ({"dtype": "float32", "shape": (6,), "names": None}, "native", "native"),
        ({"dtype": "int64", "shape": (6,), "names": list(SO101)}, "native", "native"),  # not a float vector
        ({"dtype": "float32", "shape": (2, 3), "names": None}, "native", "native"),
    ],
)
def test_dataset_writer_and_policy_classify_a_layout_alike(feature, state, action):
    """``meta/miga.json`` (writer, tagger) and a checkpoint's ``trained_layout`` use one rule per feature."""
    from lerobot_gvla.layouts import features_layout
    from miga_dataset.schema import features_layouts

    features = {"observation.state": feature, "action": feature}
    assert features_layouts(features) == (state, action)
    policy_side = features_layout(features)
    assert (policy_side["state"]["layout"], policy_side["action"]["layout"]) == (state, action)


def test_eef_layouts_are_named_alike_on_both_sides():
    from lerobot_gvla.layouts import features_layout
    from miga_dataset.schema import ACTION_LAYOUT, STATE_LAYOUT, features_layouts

    features = {
        "observation.state": {"dtype": "float32", "shape": (8,), "names": None},  # unnamed, as older tags
        "action": {"dtype": "float32", "shape": (7,), "names": None},
    }
    assert features_layouts(features) == (STATE_LAYOUT, ACTION_LAYOUT)
    assert features_layout(features)["state"]["layout"] == STATE_LAYOUT
    assert features_layout(features)["action"]["layout"] == ACTION_LAYOUT
