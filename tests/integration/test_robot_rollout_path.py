"""A gvla checkpoint on a LeRobot robot's rollout path, through LeRobot's own processors.

LeRobot 0.6.1 drives a policy on a robot with ``lerobot-rollout --policy.path=<checkpoint>``
(``lerobot-record`` records teleoperation only) and ships no mock robot, so the robot side is played
by recorded observations: a joint-position SO-101 dataset written by ``miga-generate
--action_layout=joint_pos`` trains a tiny gvla with the real ``lerobot-train``; its checkpoint is
loaded the way ``lerobot.rollout.context.build_rollout_context`` loads it, and each robot observation
(``<joint>.pos`` floats and HxWx3 uint8 camera frames, no gripper keys: the checkpoint's
``fixed_gripper`` supplies the identity) goes through LeRobot's robot processors,
``build_dataset_frame`` and its ``SyncInferenceEngine``. The action must carry the robot's action
names and equal what the policy gives on the same frame read through the dataset.

A checkpoint meeting data of another layout (an eef-layout robot, the eef-layout miga env under
lerobot-eval, an eef dataset under ``--policy.path``) is refused at start-up, naming both layouts.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
import torch

os.environ.setdefault("HF_HUB_OFFLINE", "1")
os.environ.setdefault("MUJOCO_GL", "egl")

import lerobot_policy_gvla  # noqa: F401  (what LeRobot's plugin discovery imports: registers gvla)
from cli_testlib import TINY_GVLA_ARGS
from cli_testlib import run_console_script as _cli

pytest.importorskip("accelerate", reason="lerobot-train needs accelerate (lerobot[training])")

IMG = 48
REPO = "test/so101_joint"
#: the motor names of LeRobot's ``so101_follower`` (``lerobot.robots.so_follower``), in its order;
#: building the robot class needs the Feetech SDK, so they are spelt here and checked against the
#: class where the SDK is installed
SO101_FOLLOWER = (
    "shoulder_pan.pos",
    "shoulder_lift.pos",
    "elbow_flex.pos",
    "wrist_flex.pos",
    "wrist_roll.pos",
    "gripper.pos",
)
CAMERAS = ("front", "wrist")
#: the lerobot-train flags this test trains with (docs/real_robot.md shows the same ones)
TRAIN_ARGS = (
    *TINY_GVLA_ARGS,
    "--policy.num_inference_steps=2",
    "--batch_size=2",
    "--num_workers=0",
    "--steps=2",
    "--save_freq=2",
    "--log_freq=2",
)


@pytest.fixture(scope="module")
def joint_dataset(tmp_path_factory) -> Path:
    """Two SO-101 episodes in LeRobot's joint-position layout, cameras as a follower records them."""
    from miga_dataset.scripts.generate import main

    root = tmp_path_factory.mktemp("so101") / "ds"
    args = [
        f"--repo_id={REPO}",
        f"--root={root}",
        "--tasks=[Minimal]",
        "--platforms=[so101]",
        "--grippers=[so101_jaw]",
        "--episodes_per_cell=2",
        "--failure_rate=0",
        f"--image_size={IMG}",
        "--depth=false",
        "--action_layout=joint_pos",
    ]
    assert main(args) == 0
    return root


@pytest.fixture(scope="module")
def checkpoint(joint_dataset, tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("train") / "run"
    _cli(
        "lerobot-train",
        *TRAIN_ARGS,
        f"--dataset.repo_id={REPO}",
        f"--dataset.root={joint_dataset}",
        f"--output_dir={out}",
    )
    return out / "checkpoints" / "last" / "pretrained_model"


def _so101_hw_features() -> tuple[dict, dict]:
    """``robot.observation_features`` / ``robot.action_features`` of an so101_follower with two cameras."""
    try:
        from lerobot.cameras.opencv import OpenCVCameraConfig
        from lerobot.robots import make_robot_from_config
        from lerobot.robots.so_follower import SO101FollowerConfig

        cams = {
            c: OpenCVCameraConfig(index_or_path=i, width=IMG, height=IMG, fps=30)
            for i, c in enumerate(CAMERAS)
        }
        robot = make_robot_from_config(SO101FollowerConfig(port="/dev/null", cameras=cams))
        return dict(robot.observation_features), dict(robot.action_features)
    except ImportError:  # no Feetech SDK here: the class's features, as it builds them
        obs = {**{n: float for n in SO101_FOLLOWER}, **{c: (IMG, IMG, 3) for c in CAMERAS}}
        return obs, {n: float for n in SO101_FOLLOWER}


def _load_like_rollout(ckpt: Path, obs_hw: dict, action_hw: dict, task: str):
    """Policy, processors and inference engine as ``build_rollout_context`` wires them."""
    from lerobot.configs import PreTrainedConfig
    from lerobot.datasets import aggregate_pipeline_dataset_features, create_initial_features
    from lerobot.policies import get_policy_class, make_pre_post_processors
    from lerobot.processor import make_default_processors
    from lerobot.rollout.context import _resolve_action_key_order
    from lerobot.rollout.inference.sync import SyncInferenceEngine
    from lerobot.utils.feature_utils import combine_feature_dicts

    cfg = PreTrainedConfig.from_pretrained(ckpt)
    cfg.pretrained_path = ckpt
    cfg.device = "cpu"
    policy = get_policy_class(cfg.type).from_pretrained(ckpt, config=cfg)
    policy.eval()
    teleop_action_processor, _, robot_observation_processor = make_default_processors()
    dataset_features = combine_feature_dicts(
        aggregate_pipeline_dataset_features(
            pipeline=teleop_action_processor, initial_features=create_initial_features(action=action_hw)
        ),
        aggregate_pipeline_dataset_features(
            pipeline=robot_observation_processor, initial_features=create_initial_features(observation=obs_hw)
        ),
    )
    keys = _resolve_action_key_order(cfg.action_feature_names, list(action_hw))
    pre, post = make_pre_post_processors(
        policy_cfg=cfg,
        pretrained_path=str(ckpt),
        dataset_stats=None,
        preprocessor_overrides={
            "device_processor": {"device": "cpu"},
            "rename_observations_processor": {"rename_map": {}},
        },
    )
    engine = SyncInferenceEngine(
        policy, pre, post, dataset_features, keys, task=task, device="cpu", robot_type="so101_follower"
    )
    return policy, pre, post, engine, dataset_features, robot_observation_processor, keys


def _robot_observation(item: dict) -> dict:
    """What ``robot.get_observation()`` of an SO-101 follower returns for a recorded frame."""
    obs = {name: float(v) for name, v in zip(SO101_FOLLOWER, item["observation.state"].tolist(), strict=True)}
    for cam in CAMERAS:
        chw = item[f"observation.images.{cam}"]
        obs[cam] = (chw.permute(1, 2, 0) * 255).round().clamp(0, 255).to(torch.uint8).numpy()
    return obs


def test_rollout_path_gives_the_dataset_path_action_with_the_robot_names(joint_dataset, checkpoint):
    from lerobot.datasets import LeRobotDataset
    from lerobot.utils.constants import OBS_STR
    from lerobot.utils.feature_utils import build_dataset_frame

    from miga_dataset.schema import GRIPPER_KEYS

    obs_hw, action_hw = _so101_hw_features()
    assert list(action_hw) == list(SO101_FOLLOWER)
    ds = LeRobotDataset(REPO, root=joint_dataset, video_backend="pyav")
    assert tuple(ds.meta.features["action"]["names"]) == SO101_FOLLOWER, "generated names = the robot's"
    for index in (0, len(ds) - 1):
        item = ds[index]
        policy, pre, post, engine, features, robot_obs_processor, keys = _load_like_rollout(
            checkpoint, obs_hw, action_hw, item["task"]
        )
        assert keys == list(SO101_FOLLOWER)
        raw = _robot_observation(item)
        assert set(raw) == {*SO101_FOLLOWER, *CAMERAS}, "joints and cameras only: no gripper identity"
        frame = build_dataset_frame(features, robot_obs_processor(raw), prefix=OBS_STR)
        engine.reset()
        torch.manual_seed(0)
        robot_action = engine.get_action(frame)
        action_dict = {k: float(robot_action[i]) for i, k in enumerate(keys)}  # what send_next_action sends
        assert list(action_dict) == list(SO101_FOLLOWER) and robot_action.shape == (len(SO101_FOLLOWER),)
        assert all(np.isfinite(list(action_dict.values())))

        # the dataset path: the same frame as lerobot-train reads it, gripper ids from the dataset
        batch = {k: (v[None] if isinstance(v, torch.Tensor) else [v]) for k, v in item.items()}
        assert GRIPPER_KEYS["instance"] in batch
        policy.reset()
        torch.manual_seed(0)
        with torch.inference_mode():
            dataset_action = post(policy.select_action(pre(batch))).reshape(-1)
        torch.testing.assert_close(robot_action, dataset_action.cpu(), atol=1e-5, rtol=1e-5)


def test_robot_of_another_layout_is_refused_naming_both(checkpoint):
    """An eef-layout robot (8 state values): refused before any action, not a normalizer shape error."""
    from lerobot.utils.constants import OBS_STR
    from lerobot.utils.feature_utils import build_dataset_frame

    from miga_dataset.schema import LayoutMismatchError
    from miga_taxonomy import EEF_DELTA_ACTION_NAMES, EEF_STATE_NAMES

    obs_hw = {**{n: float for n in EEF_STATE_NAMES}, **{c: (IMG, IMG, 3) for c in CAMERAS}}
    action_hw = {n: float for n in EEF_DELTA_ACTION_NAMES}
    *_, engine, features, robot_obs_processor, _ = _load_like_rollout(checkpoint, obs_hw, action_hw, "lift")
    raw = {**{n: 0.1 for n in EEF_STATE_NAMES}, **{c: np.zeros((IMG, IMG, 3), np.uint8) for c in CAMERAS}}
    frame = build_dataset_frame(features, robot_obs_processor(raw), prefix=OBS_STR)
    with pytest.raises(
        LayoutMismatchError,
        match=r"has 8 values.*trained on the state layout joint_pos \(6-D: shoulder_pan\.pos",
    ):
        engine.get_action(frame)


def test_eval_env_of_another_layout_is_refused_at_start_up(checkpoint):
    """lerobot-eval's make_policy with the miga env (eef_delta, 7-D action): refused before any episode."""
    from lerobot.configs import PreTrainedConfig
    from lerobot.policies.factory import make_policy

    from lerobot_gvla.env_config import MigaEnvConfig
    from miga_dataset.schema import LayoutMismatchError

    cfg = PreTrainedConfig.from_pretrained(checkpoint)
    cfg.pretrained_path = checkpoint
    env_cfg = MigaEnvConfig(task="Minimal", platforms=["so101"], grippers=["so101_jaw"], obs_type="state")
    with pytest.raises(
        LayoutMismatchError, match=r"action has 7 values.*trained on the action layout joint_pos \(6-D"
    ):
        make_policy(cfg, env_cfg=env_cfg)


def test_finetune_on_another_layout_needs_a_new_run(checkpoint, tmp_path):
    """``--policy.path`` on an eef dataset is refused naming both layouts; ``init_from`` trains on it."""
    from lerobot.configs import PreTrainedConfig
    from lerobot.datasets import LeRobotDataset
    from lerobot.policies.factory import make_policy

    from miga_dataset.generate import GenerationPlan, generate
    from miga_dataset.schema import LayoutMismatchError

    root = tmp_path / "eef"
    plan = GenerationPlan(
        repo_id="test/eef",
        tasks=["SyntheticLift"],
        platforms=["so101"],
        grippers=["so101_jaw"],
        episodes_per_cell=1,
        failure_rate=0.0,
        source="synthetic",
        source_options={"image_size": IMG, "depth": False},
    )
    generate(plan, root, num_workers=1, progress=False)
    meta = LeRobotDataset("test/eef", root=root).meta
    cfg = PreTrainedConfig.from_pretrained(checkpoint)
    cfg.pretrained_path = checkpoint
    with pytest.raises(
        LayoutMismatchError,
        match=r"test/eef: its state is in the layout miga_eef8 \(8-D\), this checkpoint was trained on joint_pos.*init_from",
    ):
        make_policy(cfg, ds_meta=meta)
    # the new run the message asks for: same weights, processors of the eef layout
    out = tmp_path / "run"
    _cli(
        "lerobot-train",
        "--policy.type=gvla",
        f"--policy.init_from={checkpoint}",
        "--policy.device=cpu",
        "--policy.push_to_hub=false",
        *TRAIN_ARGS[len(TINY_GVLA_ARGS) :],
        "--dataset.repo_id=test/eef",
        f"--dataset.root={root}",
        f"--output_dir={out}",
    )
    new = PreTrainedConfig.from_pretrained(out / "checkpoints" / "last" / "pretrained_model")
    assert (
        new.trained_layout["action"]["layout"] == "miga_eef_delta7"
        and new.trained_layout["state"]["dim"] == 8
    )
