"""Language and sub-step contracts of every task: a gripper-agnostic objective (``task_description``),
a gripper-specific ``gripper_description``, the declared ``gripper_vocabulary`` of the ``gripper``
observation, and experts that only emit labels of the taxonomy's sub-step vocabulary."""

from __future__ import annotations

import re

import numpy as np
import pytest
from tasks_testlib import ONE_PER_TYPE, make_env

import miga_envs
from miga_envs.experts import list_strategies, load_all_strategies, make_expert, strategies_for
from miga_envs.tasks.base import Task
from miga_taxonomy import default_taxonomy
from miga_taxonomy.keys import ENV_GRIPPER_KEY, GRIPPER_LEVELS

TASKS = [t["name"] for t in miga_envs.list_tasks()]
CASES = [(t["name"], g) for t in miga_envs.list_tasks() for g in t["supported_gripper_types"]]
SEEDS = (0, 1, 2, 3, 4)

#: words that name a kind of gripper, whatever the taxonomy's descriptions say
TYPE_WORDS = {
    "gripper",
    "grippers",
    "parallel",
    "jaw",
    "jaws",
    "parallel-jaw",
    "suction",
    "cup",
    "cups",
    "vacuum",
    "pump",
    "finger",
    "fingers",
    "fingered",
    "three-finger",
    "two-finger",
    "five-finger",
    "soft",
    "compliant",
    "hand",
    "hands",
    "dexterous",
}
_STOP = {"the", "a", "an", "with", "for", "of", "and", "to", "on", "in", "that"}


def _tokens(text: str) -> set[str]:
    """Lower-case words of ``text``, hyphenated words also split into their parts."""
    words = set(re.findall(r"[a-z0-9]+(?:-[a-z0-9]+)*", text.lower()))
    return words | {part for w in words for part in w.split("-")}


def _identity_words() -> set[str]:
    """Every word that tells a gripper apart: instance / type / platform names and their parts, the
    words of the instances' descriptions, and the generic type words."""
    tax = default_taxonomy()
    words = set(TYPE_WORDS)
    for name in (*tax.instance_names, *tax.type_names, *tax.platform_names):
        words |= {name.lower(), *name.lower().split("_")}
    for inst in tax.instance_names:
        words |= set(re.findall(r"[a-z0-9]+(?:-[a-z0-9]+)*", tax.instance(inst).description.lower()))
    return words - _STOP


def _descriptions(env, seeds=SEEDS) -> list[str]:
    out = []
    for s in seeds:
        env.reset(seed=s)
        out.append(env.task_description)
    return out


# --- language -----------------------------------------------------------------------------------------
def test_identity_words_catch_the_old_gripper_phrases():
    """The word check bites: the phrases the instructions used to carry are all caught."""
    ident = _identity_words()
    for old in (
        "pick up the box with the Franka Hand parallel-jaw gripper",
        "using the Robotiq 3-finger adaptive gripper, lift the tool",
        "lift the fragile box softly with a two-finger soft gripper with compliant fingers",
        "seal the cup on the box",
        "take the case with the shadow dexterous hand",
    ):
        assert _tokens(old) & ident, old


@pytest.mark.parametrize("task", TASKS)
def test_task_description_is_gripper_agnostic_and_gripper_description_is_not(task):
    types = miga_envs.get_task_class(task).supported_gripper_types()
    ident = _identity_words()
    per_type: dict[str, list[str]] = {}
    gripper_text: dict[str, str] = {}
    for gtype in types:
        env = make_env(task, ONE_PER_TYPE[gtype])
        try:
            per_type[gtype] = _descriptions(env)
            gripper_text[gtype] = env.gripper_description
        finally:
            env.close()
    first = per_type[types[0]]
    for gtype, texts in per_type.items():
        assert texts == first, f"{task}: objective differs between {types[0]} and {gtype}"
        for text in texts:
            assert text.strip(), f"{task}: empty task_description"
            leak = _tokens(text) & ident
            assert not leak, f"{task} ({gtype}): task_description {text!r} names the gripper: {sorted(leak)}"
    assert set(first) <= set(miga_envs.get_task_class(task).instruction_templates)
    for gtype, text in gripper_text.items():
        assert text.strip() and ONE_PER_TYPE[gtype] != text
        phrase = default_taxonomy().instance(ONE_PER_TYPE[gtype]).description.split(" ", 1)[1]
        assert phrase in text, f"{task} ({gtype}): {text!r} does not name the gripper ({phrase!r})"
    assert len(set(gripper_text.values())) == len(types), f"{task}: {gripper_text}"


def test_template_choice_follows_the_seed_not_the_objects_stream():
    env = make_env("FlatCase", "franka_hand")
    try:
        texts = _descriptions(env, range(12))
        assert len(set(texts)) > 1, "one template for twelve seeds: the draw does not vary"
        assert _descriptions(env, range(12)) == texts  # same seeds, same texts
        env.reset(seed=3)
        a = env.task_description
        env.np_random.integers(10, size=100)  # disturb the objects' stream
        env.reset(seed=3)
        assert env.task_description == a
    finally:
        env.close()


def test_gripper_description_is_fixed_per_pair_and_names_the_instance():
    a = make_env("StackTop", "franka_hand")
    b = make_env("StackTop", "robotiq_2f85")
    try:
        ga = a.gripper_description
        a.reset(seed=5)
        assert a.gripper_description == ga
        assert "Franka Hand" in ga and "Robotiq 2F-85" in b.gripper_description
        assert ga.split(" to ", 1)[1] == b.gripper_description.split(" to ", 1)[1]  # type-level strategy
    finally:
        a.close()
        b.close()


@pytest.mark.parametrize("gtype", list(ONE_PER_TYPE))
def test_gripper_vocabulary_names_the_observation_indices(gtype):
    gripper = ONE_PER_TYPE[gtype]
    env = make_env("StackTop", gripper, platform="ur5")
    try:
        obs, _ = env.reset(seed=0)
        vocab = env.gripper_vocabulary
        assert list(vocab) == list(GRIPPER_LEVELS)
        assert vocab == default_taxonomy().vocabulary()
        expected = {"platform": "ur5", "type": gtype, "instance": gripper}
        for level in GRIPPER_LEVELS:
            idx = obs[ENV_GRIPPER_KEY][level]
            assert idx.dtype == np.int64 and idx.shape == (1,)
            assert vocab[level][int(idx[0])] == expected[level]
            space = env.observation_space[ENV_GRIPPER_KEY][level]
            assert int(space.high[0]) == len(vocab[level]) - 1 and space.contains(idx)
    finally:
        env.close()


def _probe(**attrs) -> type[Task]:
    return type("_LanguageProbe", (Task,), {"name": "LanguageProbe", **attrs})


@pytest.mark.parametrize(
    ("attrs", "message"),
    [
        ({"instruction_templates": ("lift the box with the {gripper}",)}, "placeholders \\['gripper'\\]"),
        ({"instruction_templates": ("a {gripper_type} lifts the box",)}, "gripper_instructions"),
        ({"instruction_templates": ()}, "non-empty strings"),
        (
            {"gripper_instructions": {"jelly": "wobble"}},
            "unknown gripper types \\['jelly'\\]; known: parallel_jaw",
        ),
        ({"gripper_instructions": {"soft": ""}}, "must be non-empty"),
    ],
)
def test_gripper_leaking_language_is_refused_at_registration(attrs, message):
    cls = _probe(**attrs)
    with pytest.raises(ValueError, match=message) as err:
        miga_envs.register_task(cls)
    assert "LanguageProbe" in str(err.value)
    assert "LanguageProbe" not in miga_envs.registration.TASKS


# --- sub-step vocabulary ------------------------------------------------------------------------------
def _labels_of_episode(task: str, gtype: str, seed: int = 0, **expert_kwargs) -> set[str]:
    """Every label the expert plans or emits in one episode (run past success)."""
    env = make_env(task, ONE_PER_TYPE[gtype], terminate_on_success=False)
    try:
        obs, _ = env.reset(seed=seed)
        ex = make_expert(env, seed=seed, **expert_kwargs)
        labels = set(ex.substeps)
        for _ in range(env.task_def.max_episode_steps):
            action = ex.act(obs)
            labels.add(ex.substep)
            labels.update(ex.substeps)  # phases planned later (``Later``) show up here
            obs, _, _, truncated, _ = env.step(action)
            if truncated or ex.done:
                break
        return labels
    finally:
        env.close()


@pytest.mark.parametrize(("task", "gtype"), CASES)
def test_every_expert_label_is_in_the_substep_vocabulary(task, gtype):
    """Each strategy written for the type (defaults, non-defaults, naive baselines) and an
    early-release failure of the default: one episode each."""
    load_all_strategies()
    vocab = set(default_taxonomy().substep_vocabulary())
    runs = [{"strategy": name} for name in strategies_for(task, gtype)] + [{"failure": "early_release"}]
    for kwargs in runs:
        labels = _labels_of_episode(task, gtype, **kwargs)
        missing = sorted(labels - vocab)
        assert not missing, (
            f"{task} ({gtype}, {kwargs}): labels {missing} are not in the sub-step vocabulary; "
            "append them to the [substep.*] section of miga_taxonomy/taxonomy.toml"
        )
    assert "early_release" in labels


@pytest.mark.slow
@pytest.mark.parametrize("task", TASKS)
def test_every_strategy_on_every_type_and_failure_stays_in_the_vocabulary(task):
    """The full sweep: every strategy of the task on every supported type (cross-strategy), every
    failure mode, with noise."""
    load_all_strategies()
    vocab = set(default_taxonomy().substep_vocabulary())
    types = miga_envs.get_task_class(task).supported_gripper_types()
    runs = [(g, {"strategy": s.name}) for s in list_strategies(task) for g in types]
    runs += [(g, {"failure": f}) for g in types for f in ("early_release", "missed_grasp", "wrong_strategy")]
    for gtype, kwargs in runs:
        if kwargs.get("failure") == "wrong_strategy" and not [
            s for s in list_strategies(task) if gtype not in s.gripper_types and s.default
        ]:
            continue
        missing = sorted(_labels_of_episode(task, gtype, seed=1, noise=1.0, **kwargs) - vocab)
        assert not missing, f"{task} ({gtype}, {kwargs}): labels {missing} are not in the vocabulary"
