"""Gripper-agnostic language: only the ``language`` baseline puts gripper text into the prompt.

The batches come from the real path: a ``miga`` env's observation through LeRobot's
``preprocess_observation``, the env's processors and the gvla preprocessor, with the env's own
``task_description`` as the task; what reaches the model is read back from the token ids.
"""

from __future__ import annotations

import logging

import pytest
import torch
from gvla_helpers import gripper_text, make_dataset, make_policy
from lerobot.envs.utils import preprocess_observation
from lerobot.processor import TransitionKey
from lerobot.processor.converters import batch_to_transition
from lerobot.utils.constants import OBS_LANGUAGE_TOKENS

from lerobot_gvla.env_config import MigaEnvConfig
from lerobot_gvla.processor_gvla import (
    GVLAGripperProcessorStep,
    load_tiny_tokenizer,
    make_gvla_pre_post_processors,
)
from miga_taxonomy import default_taxonomy

TYPE_WORDS = ("parallel", "jaw", "suction", "cup", "finger", "soft", "hand", "dexterous", "vacuum", "gripper")
CELLS = [("Minimal", "franka_hand"), ("Minimal", "ur10_suction_cup"), ("FlatCase", "franka_hand")]


def _squash(text: str) -> str:
    return "".join(text.lower().replace("_", "").split())


def _gripper_words() -> list[str]:
    tax = default_taxonomy()
    words = [*TYPE_WORDS, *tax.instance_names, *tax.type_names]
    return sorted({_squash(w) for w in words})


def _live_batch(task: str, gripper: str) -> tuple[dict, object]:
    """One observation of the env, as lerobot-eval hands it to the policy's preprocessor."""
    cfg = MigaEnvConfig(task=task, grippers=[gripper], obs_type="state")
    (vec,) = (group[0] for group in cfg.create_envs(n_envs=1).values())
    try:
        raw, _ = vec.reset(seed=0)
        obs = preprocess_observation(raw)
        obs["task"] = list(vec.call("task_description"))
        env = vec.envs[0].unwrapped
        env_pre, _ = cfg.get_env_processors()
        return env_pre(obs), env
    finally:
        vec.close()


def _decoded(pre, batch) -> str:
    out = pre(dict(batch))
    tokens = out[OBS_LANGUAGE_TOKENS][0]
    return load_tiny_tokenizer().decode(tokens, skip_special_tokens=True)


def _roundtrip(text: str) -> str:
    tok = load_tiny_tokenizer()
    return _squash(tok.decode(tok(text)["input_ids"], skip_special_tokens=True))


@pytest.mark.parametrize("task,gripper", CELLS)
def test_no_gripper_text_reaches_the_tokenizer_of_the_agnostic_baselines(task, gripper):
    batch, env = _live_batch(task, gripper)
    assert batch["task"] == [env.task_description]
    words = _gripper_words()
    for kind in ("none", "noise", "padding"):
        policy = make_policy(gripper_tokenizer=kind, tokenizer_max_length=None)
        pre, _ = make_gvla_pre_post_processors(policy.config)
        text = _squash(_decoded(pre, batch))
        assert _roundtrip(env.task_description) in text, (kind, text)
        leaked = [w for w in words if w in text]
        assert not leaked, (kind, text, leaked)
    # the language baseline does get the gripper's description (the instance's, for a live batch
    # without a recorded (task, instance) pair)
    policy = make_policy(gripper_tokenizer="language", tokenizer_max_length=None)
    pre, _ = make_gvla_pre_post_processors(policy.config)
    text = _squash(_decoded(pre, batch))
    description = default_taxonomy().instance(gripper).description
    assert _roundtrip(description) in text and _roundtrip(env.task_description) in text


def test_language_baseline_reads_the_episode_description_and_saves_its_table(tmp_path, caplog):
    from lerobot.processor import PolicyProcessorPipeline

    ds = make_dataset(tmp_path / "ds")
    policy = make_policy(gripper_tokenizer="language", tokenizer_max_length=None)
    pre, _ = make_gvla_pre_post_processors(policy.config, dataset_stats=ds.meta.stats, dataset_meta=ds.meta)
    for frame, instance in ((0, "franka_hand"), (6, "ur10_suction_cup")):
        item = ds[frame]
        raw = {k: (v[None] if isinstance(v, torch.Tensor) else [v]) for k, v in item.items()}
        text = _squash(_decoded(pre, raw))
        assert _roundtrip(gripper_text(instance)) in text and _roundtrip(item["task"]) in text
    # the (task, instance) -> description table travels with the saved processor
    pre.save_pretrained(tmp_path / "proc")
    loaded = PolicyProcessorPipeline.from_pretrained(tmp_path / "proc", "policy_preprocessor.json")
    step = next(s for s in loaded.steps if isinstance(s, GVLAGripperProcessorStep))
    assert step.language_descriptions["franka_hand"] == {"pick up the red cube": gripper_text("franka_hand")}
    assert step.description("pick up the red cube", "franka_hand") == gripper_text("franka_hand")
    # a live pair the dataset never had falls back to the instance's description, with a warning
    with caplog.at_level(logging.WARNING):
        text = step.description("stack the books", "franka_hand")
    assert text == default_taxonomy().instance("franka_hand").description
    assert "no gripper description recorded" in caplog.text


def test_only_the_language_pipeline_changes_the_task():
    batch, env = _live_batch("Minimal", "ur10_suction_cup")
    tasks = {}
    for kind in ("gvla", "mlp", "language"):
        policy = make_policy(gripper_tokenizer=kind, tokenizer_max_length=None)
        pre, _ = make_gvla_pre_post_processors(policy.config)
        step = next(s for s in pre.steps if isinstance(s, GVLAGripperProcessorStep))
        out = step(batch_to_transition(dict(batch)))
        tasks[kind] = out[TransitionKey.COMPLEMENTARY_DATA]["task"]
    assert tasks["gvla"] == tasks["mlp"] == [env.task_description]
    assert tasks["language"][0].endswith(env.task_description) and tasks["language"] != tasks["gvla"]
