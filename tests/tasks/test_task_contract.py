"""The contract every registered task keeps, written once and parametrized over
``miga_envs.list_tasks()``: a task is covered the moment it registers.

Per task: an unsupported gripper type is refused with a clear error; the same seed gives the same
episode whatever ran before (a different seed another one); random actions keep the simulation
finite and warning-free; the lift-and-hold rule reports its parts and its constraint holds in the
untouched scene. Per (task, supported gripper type): the expert succeeds on seeded episodes (one
instance per type, platforms rotated). Every instance on every platform is the ``slow`` sweep of
the per-category test files and of ``bench/bench_expert_success.py``.
"""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from tasks_testlib import ONE_PER_TYPE, PLATFORMS, make_env, random_actions_check, run_expert

import miga_envs
from miga_envs.tasks.base import LiftHoldTask
from miga_taxonomy import TaxonomyError, default_taxonomy

TASKS = [t["name"] for t in miga_envs.list_tasks()]
#: the rule's parts every lift-and-hold task reports
RULE_KEYS = ("is_success", "lift", "lifted", "held", "held_steps", "hold_steps", "constraint_ok")


def _types(task: str) -> tuple[str, ...]:
    return miga_envs.get_task_class(task).supported_gripper_types()


def _first_instance(task: str) -> str:
    return ONE_PER_TYPE[_types(task)[0]]


PAIRS = [(t, g) for t in TASKS for g in _types(t)]
UNSUPPORTED = [
    (t, g) for t in TASKS for g in default_taxonomy().type_names if g not in _types(t) and g in ONE_PER_TYPE
]


def test_every_task_is_covered():
    """The lists above come from the registry: a newly registered task appears in them."""
    assert set(TASKS) == {t["name"] for t in miga_envs.list_tasks()}
    assert {t for t, _ in PAIRS} == set(TASKS)
    for t in TASKS:
        assert f"miga/{t}-v{miga_envs.get_task_class(t).version}" in gym.registry


@pytest.mark.parametrize(("task", "gtype"), UNSUPPORTED)
def test_unsupported_gripper_is_refused_naming_task_gripper_and_types(task, gtype):
    gripper = ONE_PER_TYPE[gtype]
    with pytest.raises(TaxonomyError) as err:
        gym.make(miga_envs.get_task_class(task).gym_id(), gripper=gripper, obs_type="state")
    msg = str(err.value)
    assert task in msg and gripper in msg and gtype in msg
    for t in _types(task):
        assert t in msg


@pytest.mark.parametrize("task", TASKS)
def test_same_seed_same_episode_whatever_came_before(task):
    gripper = _first_instance(task)
    a, b = make_env(task, gripper), make_env(task, gripper)
    oa, _ = a.reset(seed=7)
    for s in (1, 2):  # b runs other episodes first, and acts in them
        b.reset(seed=s)
        for _ in range(3):
            b.step(b.action_space.sample())
    ob, _ = b.reset(seed=7)
    np.testing.assert_array_equal(oa["environment_state"], ob["environment_state"])
    np.testing.assert_array_equal(oa["agent_pos"], ob["agent_pos"])
    for field in ("geom_size", "geom_pos", "body_pos", "body_quat", "body_mass", "body_inertia"):
        np.testing.assert_array_equal(getattr(a.model, field), getattr(b.model, field), err_msg=field)
    assert a.task_description == b.task_description
    oc, _ = b.reset(seed=8)
    assert not np.array_equal(oa["environment_state"], oc["environment_state"])


@pytest.mark.parametrize("task", TASKS)
def test_random_actions_stay_finite_and_warning_free(task):
    types = _types(task)
    gtype = types[TASKS.index(task) % len(types)]  # rotate the type over the tasks
    random_actions_check(make_env(task, ONE_PER_TYPE[gtype]), seconds=2.0)


@pytest.mark.parametrize("task", [t for t in TASKS if issubclass(miga_envs.get_task_class(t), LiftHoldTask)])
def test_rule_parts_and_the_untouched_scene_keeps_its_constraint(task):
    env = make_env(task, _first_instance(task))
    _, info = env.reset(seed=0)
    for k in RULE_KEYS:
        assert k in info, f"{task}: info lacks {k!r}: {sorted(info)}"
    assert info["hold_steps"] == env.task_def.hold_steps >= 1
    assert not info["is_success"] and not info["lifted"] and info["held_steps"] == 0
    for _ in range(10):  # nothing moves the objects: no success, the constraint holds
        _, _, terminated, _, info = env.step(np.zeros(7, dtype=np.float32))
        assert info["constraint_ok"], f"{task}: the scene breaks its constraint by itself: {info}"
        assert not info["is_success"] and not terminated and info["held_steps"] == 0


@pytest.mark.parametrize(("task", "gtype"), PAIRS)
def test_expert_succeeds_on_seeded_episodes(task, gtype):
    platform = PLATFORMS[PAIRS.index((task, gtype)) % len(PLATFORMS)]
    env = make_env(task, ONE_PER_TYPE[gtype], platform)
    for seed in (0, 1):
        ok, info, labels = run_expert(env, seed)
        assert ok, f"{task} / {ONE_PER_TYPE[gtype]} on {platform}, seed {seed}: {info} after {labels}"
        assert len(labels) >= 4


def _tabletop_cells() -> list[tuple[str, str, str]]:
    from miga_envs.grippers import GRIPPERS
    from miga_envs.robots import ARMS, gripper_fits

    tax = default_taxonomy()
    return [
        (t, g, p)
        for t in TASKS
        for p in miga_envs.get_task_class(t).supported_platforms()
        if ARMS[p].tabletop
        for g in sorted(GRIPPERS)
        if tax.type_of(g) in _types(t) and gripper_fits(p, g)
    ]


@pytest.mark.parametrize(("task", "gripper", "platform"), _tabletop_cells())
def test_a_tabletop_arm_does_the_tasks_that_list_it(task, gripper, platform):
    """A task lists a tabletop arm (the SO-101) only where its expert succeeds with every gripper
    the arm carries (>= 90 % over 20 seeds in bench/bench_expert_success.py; one seed here)."""
    ok, info, labels = run_expert(make_env(task, gripper, platform), 0)
    assert ok, f"{task} / {gripper} on {platform}: {info} after {labels}"


def test_the_so101_is_listed_by_the_tasks_within_its_reach():
    listed = {t for t in TASKS if "so101" in miga_envs.get_task_class(t).supported_platforms()}
    assert listed == {"Minimal", "FlatBall", "FlatCan", "ToolHandle"}
