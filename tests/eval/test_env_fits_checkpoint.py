"""A ``miga`` env that cannot feed a checkpoint's cameras is refused at config time.

``--env.obs_type=state`` for a vision checkpoint used to start lerobot-eval's workers and fail at the
first step ("All image features are missing"); an ``--env.image_size`` other than the checkpoint's
was evaluated without a word (the policy resizes, so the success rate measured a distribution
shift). Now the first is one line before any env starts, the second is refused when given and
adopted from the checkpoint when not.
"""

from __future__ import annotations

import logging
import sys
from pathlib import Path

import pytest
from lerobot.configs import FeatureType, PolicyFeature

from cli_testlib import refused_line
from lerobot_gvla import register  # noqa: F401  (the miga env type and the CLI hooks)
from lerobot_gvla.configuration_gvla import GVLAConfig
from lerobot_gvla.env_config import MigaEnvConfig, MigaEnvConfigError, fit_env_to_policy

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "policy"))


def _policy(size: int = 48, cameras=("front", "wrist")) -> GVLAConfig:
    features = {
        f"observation.images.{c}": PolicyFeature(FeatureType.VISUAL, (3, size, size)) for c in cameras
    }
    features["observation.state"] = PolicyFeature(FeatureType.STATE, (8,))
    return GVLAConfig(backbone_size="tiny", input_features=features)


def test_state_only_env_for_a_vision_checkpoint_is_refused():
    env = MigaEnvConfig(task="Minimal", obs_type="state")
    with pytest.raises(MigaEnvConfigError) as err:
        fit_env_to_policy(env, _policy())
    assert str(err.value) == (
        "--env.obs_type=state: the env gives no camera images, but the checkpoint reads "
        "observation.images.front, observation.images.wrist; use --env.obs_type=rgb (front and wrist "
        "cameras + state)"
    )


def test_a_given_image_size_other_than_the_checkpoints_is_refused():
    env = MigaEnvConfig(task="Minimal", image_size=32)
    with pytest.raises(MigaEnvConfigError) as err:
        fit_env_to_policy(env, _policy(48), image_size_given=True)
    assert str(err.value) == (
        "--env.image_size=32: the checkpoint was trained on 48x48 images (observation.images.front), the "
        "env would render 32x32; use --env.image_size=48"
    )
    assert fit_env_to_policy(MigaEnvConfig(task="Minimal", image_size=48), _policy(48)).image_size == 48


def test_an_image_size_not_given_becomes_the_checkpoints(caplog):
    env = MigaEnvConfig(task="Minimal")  # the default, 128
    with caplog.at_level(logging.INFO, logger="lerobot_gvla.env_config"):
        fitted = fit_env_to_policy(env, _policy(48), image_size_given=False)
    assert fitted.image_size == 48 and fitted.features["pixels/front"].shape == (48, 48, 3)
    assert env.image_size == 128  # the caller's config is not changed in place
    assert "--env.image_size=48: the checkpoint's images" in caplog.text


def test_a_camera_the_env_lacks_and_a_renamed_one():
    with pytest.raises(MigaEnvConfigError, match=r"reads image input\(s\) observation\.images\.top, which"):
        fit_env_to_policy(MigaEnvConfig(task="Minimal", image_size=48), _policy(48, ("front", "top")))
    renamed = {"observation.images.wrist": "observation.images.top"}
    env = MigaEnvConfig(task="Minimal", image_size=48)
    assert fit_env_to_policy(env, _policy(48, ("front", "top")), renamed) is env


def test_lerobot_eval_refuses_a_state_env_before_any_env_starts(tmp_path):
    """The real command, through the plugin's hook on EvalPipelineConfig: one line, exit 1."""
    from gvla_helpers import make_config, make_dataset

    from lerobot_gvla.modeling_gvla import GVLAPolicy
    from lerobot_gvla.processor_gvla import make_gvla_pre_post_processors

    ds = make_dataset(tmp_path / "ds", episodes=2, frames=2)
    cfg = make_config()
    policy = GVLAPolicy(cfg, dataset_meta=ds.meta)
    pre, post = make_gvla_pre_post_processors(cfg, dataset_stats=ds.meta.stats, dataset_meta=ds.meta)
    ckpt = tmp_path / "ckpt"
    for part in (policy, pre, post):
        part.save_pretrained(ckpt)
    common = [f"--policy.path={ckpt}", "--env.type=miga", "--env.task=Minimal", "--policy.device=cpu"]
    line = refused_line("lerobot-eval", *common, "--env.obs_type=state", f"--output_dir={tmp_path / 'eval'}")
    assert line.startswith("error: --env.obs_type=state: the env gives no camera")  # at config time


@pytest.mark.parametrize("trained_blind", [True, False])
def test_the_other_gripper_mode_than_the_checkpoints_is_refused(trained_blind):
    policy = _policy(48)
    policy.trained_hide_gripper = trained_blind
    same = MigaEnvConfig(task="Minimal", image_size=48, hide_gripper=trained_blind)
    assert fit_env_to_policy(same, policy) is same
    other = MigaEnvConfig(task="Minimal", image_size=48, hide_gripper=not trained_blind)
    with pytest.raises(MigaEnvConfigError) as err:
        fit_env_to_policy(other, policy)
    flag = str(trained_blind).lower()
    assert str(err.value).startswith(
        f"--env.hide_gripper={str(not trained_blind).lower()}: the checkpoint was"
    )
    assert str(err.value).endswith(f"evaluate it with --env.hide_gripper={flag}")
    assert MigaEnvConfig(task="Minimal", hide_gripper=True).gym_kwargs["hide_gripper"] is True


def test_training_records_whether_the_data_was_blind(tmp_path):
    import json

    from gvla_helpers import make_config, make_dataset
    from lerobot.datasets import LeRobotDatasetMetadata

    from lerobot_gvla.vocabulary import GripperVocabularyError

    root = tmp_path / "ds"
    make_dataset(root, episodes=2, frames=2)
    cfg = make_config()
    cfg.resolve_vocabulary(LeRobotDatasetMetadata("test/miga_tiny", root=root))
    assert cfg.trained_hide_gripper is False  # a sighted dataset (no hide_gripper in its miga.json)
    raw = json.loads((root / "meta" / "miga.json").read_text())
    (root / "meta" / "miga.json").write_text(json.dumps({**raw, "hide_gripper": True}))
    blind_meta = LeRobotDatasetMetadata("test/miga_tiny", root=root)
    fresh = make_config()
    fresh.resolve_vocabulary(blind_meta)
    assert fresh.trained_hide_gripper is True
    with pytest.raises(GripperVocabularyError, match=r"hide_gripper=true but this checkpoint was trained"):
        cfg.resolve_vocabulary(blind_meta)  # a sighted checkpoint fine-tuned on blind data
