"""The ``miga`` EnvConfig that lerobot-eval uses: selection, errors and the observation path."""

import numpy as np
import pytest
import torch
from lerobot.envs.configs import EnvConfig
from lerobot.envs.utils import preprocess_observation

from lerobot_gvla.env_config import MigaEnvConfig
from miga_taxonomy import TaxonomyError, default_taxonomy


def test_registered_with_lerobot():
    assert EnvConfig.get_choice_class("miga") is MigaEnvConfig


def test_unknown_gripper_and_platform_are_named_errors():
    with pytest.raises(TaxonomyError, match="unknown gripper instance 'robotiq_9f'.*franka_hand"):
        MigaEnvConfig(grippers=["robotiq_9f"])
    with pytest.raises(TaxonomyError, match="unknown platform 'kuka'.*franka_panda"):
        MigaEnvConfig(platforms=["kuka"])
    with pytest.raises(ValueError, match="--env.obs_type"):
        MigaEnvConfig(obs_type="depth_only")


def test_unknown_task_lists_valid_selectors():
    """Refused when the config is built (lerobot-eval parses it before making any env or policy)."""
    from lerobot_gvla.env_config import MigaEnvConfigError

    with pytest.raises(MigaEnvConfigError, match="selects no task; valid: all, flat, stacked"):
        MigaEnvConfig(task="NoSuchTask")


def test_cells_cover_grippers_and_platforms():
    cfg = MigaEnvConfig(
        task="Minimal", grippers=["franka_hand", "cobot_pump"], platforms=["franka_panda", "ur5"]
    )
    cells = [(t["name"], p, g) for t, p, g in cfg.cells()]
    assert cells == [
        ("Minimal", "franka_panda", "franka_hand"),
        ("Minimal", "ur5", "franka_hand"),
        ("Minimal", "franka_panda", "cobot_pump"),
        ("Minimal", "ur5", "cobot_pump"),
    ]


def test_category_selection_only_keeps_supported_pairs():
    import miga_envs

    flat = [t for t in miga_envs.list_tasks("flat") if t["benchmark"]]
    if not flat:
        pytest.skip("no benchmark task in the flat category yet")
    cfg = MigaEnvConfig(task="flat", grippers=["franka_hand", "ur10_suction_cup"])
    tax = default_taxonomy()
    for task, _, gripper in cfg.cells():
        assert task["category"] == "flat"
        assert tax.type_of(gripper) in task["supported_gripper_types"]


def test_observations_reach_the_policy_keys_with_int_gripper_ids():
    cfg = MigaEnvConfig(task="Minimal", grippers=["robotiq_3f"], platforms=["ur10"], image_size=32)
    envs = cfg.create_envs(n_envs=2)
    (group,) = envs
    assert group == "Minimal__ur10__robotiq_3f"
    vec = envs[group][0]
    try:
        raw, _ = vec.reset(seed=3)
        obs = preprocess_observation(raw)
        pre, _ = cfg.get_env_processors()
        obs = pre(obs)
        tax = default_taxonomy()
        assert obs["observation.images.front"].shape == (2, 3, 32, 32)
        assert obs["observation.state"].shape == (2, 8)
        expected = {
            "platform": tax.platform_index("ur10"),
            "type": tax.type_index("three_finger"),
            "instance": tax.instance_index("robotiq_3f"),
        }
        for key, index in expected.items():
            ids = obs[f"observation.gripper.{key}"]
            assert ids.dtype == torch.int64 and ids.shape == (2, 1)
            assert ids.flatten().tolist() == [index, index]
        raw2, *_ = vec.step(np.zeros((2, 7), dtype=np.float32))
        assert raw2["gripper.instance"].tolist() == [[expected["instance"]]] * 2
        # the env processor declares the vocabulary those ids index into: the envs' own
        declared = vec.envs[0].unwrapped.gripper_vocabulary
        assert obs["info"]["gripper_vocabulary"] == declared == cfg.gripper_vocabulary()
        for key, index in expected.items():
            assert (
                declared[key][index]
                == {"platform": "ur10", "type": "three_finger", "instance": "robotiq_3f"}[key]
            )
    finally:
        vec.close()


def test_declared_vocabulary_reaches_the_gvla_step_and_maps_by_name():
    """The env pipeline's output, fed to a gvla step, is read in the env's vocabulary, not assumed."""
    from lerobot.processor.converters import batch_to_transition

    from lerobot_gvla.env_config import MigaGripperIdsStep
    from lerobot_gvla.processor_gvla import GVLAGripperProcessorStep
    from lerobot_gvla.vocabulary import GripperVocabularyError

    tax = default_taxonomy()
    env_vocab = {k: list(reversed(v)) for k, v in tax.vocabulary().items()}  # an env with another order
    ids = {
        "observation.gripper.platform": torch.tensor([[float(env_vocab["platform"].index("ur5"))]]),
        "observation.gripper.type": torch.tensor([[float(env_vocab["type"].index("suction"))]]),
        "observation.gripper.instance": torch.tensor([[float(env_vocab["instance"].index("cobot_pump"))]]),
        "task": ["lift the box"],
    }
    from lerobot.processor import PolicyProcessorPipeline, TransitionKey

    env_pre = PolicyProcessorPipeline(steps=[MigaGripperIdsStep(vocabulary=env_vocab)])
    out = env_pre(dict(ids))
    step = GVLAGripperProcessorStep(model_vocabulary=tax.vocabulary())
    mapped = step(batch_to_transition(out))
    obs = mapped[TransitionKey.OBSERVATION]
    names = {
        lv: tax.vocabulary()[lv][int(obs[f"observation.gripper.{lv}"])]
        for lv in ("platform", "type", "instance")
    }
    assert names == {"platform": "ur5", "type": "suction", "instance": "cobot_pump"}
    # without the declaration the same ids are refused, not read in some order
    bare = PolicyProcessorPipeline(steps=[MigaGripperIdsStep()])(dict(ids))
    with pytest.raises(GripperVocabularyError, match="declares no vocabulary"):
        step(batch_to_transition(bare))


def test_variant_reaches_the_envs_and_unknown_variant_is_refused():
    """``--env.variant`` is passed to ``gym.make``: the envs lerobot-eval builds carry it."""
    from lerobot_gvla.env_config import MigaEnvConfigError, _make_env

    default = MigaEnvConfig(task="FlatCan", obs_type="state")
    assert default.gym_kwargs["variant"] == "train"
    cfg = MigaEnvConfig(task="FlatCan", obs_type="state", variant="novel")
    task, platform, gripper = cfg.cells()[0]
    env = _make_env(task["id"], {**cfg.gym_kwargs, "platform": platform, "gripper": gripper}, None)()
    try:
        assert env.unwrapped.variant == "novel"
        assert env.unwrapped.task_def.RADIUS != type(env.unwrapped.task_def).RADIUS  # novel objects
    finally:
        env.close()
    with pytest.raises(
        MigaEnvConfigError, match=r"--env.variant='unseen'.*valid for --env.task='FlatCan': novel, train"
    ):
        MigaEnvConfig(task="FlatCan", obs_type="state", variant="unseen")
    with pytest.raises(MigaEnvConfigError, match=r"tasks \['Minimal'\] have no such object variant.*train"):
        MigaEnvConfig(task="Minimal", obs_type="state", variant="novel")
