"""The stacked tasks: registration, randomization, success rules (the rest must stay), experts."""

from __future__ import annotations

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from tasks_testlib import PLATFORMS, evaluate_step, make_env, run_expert

import miga_envs
from miga_envs.tasks.stacked.covered_box import CoveredBox
from miga_envs.tasks.stacked.stack_top import StackTop
from miga_envs.tasks.stacked.stacked_books import StackedBooks
from miga_taxonomy import TaxonomyError

STACKED = (StackTop, StackedBooks, CoveredBox)
CASES = [(cls.name, t) for cls in STACKED for t in cls.gripper_types]


def _move(env, name, dpos=(0, 0, 0), quat=None):
    obj = env.task_def.objects[name]
    obj.set_pose(env.data, obj.pos(env.data) + np.asarray(dpos), obj.quat(env.data) if quat is None else quat)
    mujoco.mj_forward(env.model, env.data)


def test_registered_and_listed():
    listed = {t["name"]: t for t in miga_envs.list_tasks(category="stacked", benchmark_only=True)}
    for cls in STACKED:
        t = listed[cls.name]
        assert t["id"] == f"miga/{cls.name}-v0" and len(t["supported_gripper_types"]) >= 3
        assert 0.10 <= t["success_height"] <= 0.15
        assert "Success rule" in cls.__doc__ and "Randomization" in cls.__doc__


def test_every_type_supported_and_bad_names_are_clear_errors():
    for cls in STACKED:
        assert set(cls.gripper_types) == {"parallel_jaw", "three_finger", "soft", "suction", "dexterous"}
    with pytest.raises(TaxonomyError, match="unknown gripper instance 'tentacle'"):
        gym.make("miga/StackedBooks-v0", gripper="tentacle", obs_type="state")


def test_stack_settles_at_rest():
    for cls in STACKED:
        env = make_env(cls.name, "cobot_pump")
        env.reset(seed=3)
        for _ in range(10):
            _, _, _, _, info = env.step(np.zeros(7, np.float32))
        assert info["constraint_ok"], f"{cls.name}: the scene does not stay put by itself: {info}"
        assert np.abs(env.data.qvel).max() < 0.05


def test_stacktop_rule(patch_held):
    env = make_env("StackTop", "franka_hand")
    env.reset(seed=0)
    t = env.task_def
    assert not evaluate_step(env)["is_success"]
    patch_held(env, [t.objects["top"].body_id])
    _move(env, "top", (0, 0, 0.13))
    for _ in range(t.hold_steps):
        info = evaluate_step(env)
    assert info["is_success"] and info["rest_stays_put"]
    # lifted and held, but the middle box was knocked: fails, and stays failed
    env.reset(seed=0)
    patch_held(env, [t.objects["top"].body_id])
    _move(env, "top", (0, 0, 0.13))
    _move(env, "middle", (0.03, 0, 0))
    evaluate_step(env)
    _move(env, "middle", (-0.03, 0, 0))  # put back: the latch keeps the failure
    for _ in range(t.hold_steps + 2):
        info = evaluate_step(env)
    assert info["lifted"] and info["held"] and not info["rest_stays_put"] and not info["is_success"]
    # a toppled (tilted) bottom box fails too
    env.reset(seed=0)
    patch_held(env, [t.objects["top"].body_id])
    _move(env, "bottom", quat=(np.cos(0.15), np.sin(0.15), 0, 0))
    assert evaluate_step(env)["rest_stays_put"] is False


def test_stackedbooks_rule(patch_held):
    env = make_env("StackedBooks", "ur10_suction_cup")
    env.reset(seed=1)
    t = env.task_def
    patch_held(env, [t.objects["book"].body_id])
    _move(env, "book", (0, 0, 0.11))
    for _ in range(t.hold_steps):
        info = evaluate_step(env)
    assert info["is_success"]
    env.reset(seed=1)
    patch_held(env, [t.objects["book"].body_id])
    _move(env, "book", (0, 0, 0.11))
    _move(env, "lower1", (0, 0.02, 0))  # dragged along by the push
    for _ in range(t.hold_steps + 1):
        info = evaluate_step(env)
    assert not info["is_success"] and not info["rest_stays_put"]


def test_coveredbox_rule(patch_held):
    env = make_env("CoveredBox", "cobot_pump")
    env.reset(seed=2)
    t = env.task_def
    info = evaluate_step(env)
    assert info["uncovered"] is False and not info["is_success"]
    # box and board lifted together (the board still on it): no success
    patch_held(env, [t.objects["box"].body_id])
    _move(env, "box", (0, 0, 0.13))
    _move(env, "board", (0, 0, 0.13))
    for _ in range(t.hold_steps + 1):
        info = evaluate_step(env)
    assert info["lifted"] and info["held"] and not info["uncovered"] and not info["is_success"]
    # board put away: success
    _move(env, "board", (0, 0.3, -0.1))
    for _ in range(t.hold_steps):
        info = evaluate_step(env)
    assert info["uncovered"] and info["is_success"]
    # the box knocked off the stand onto the table: the constraint fails for good
    env.reset(seed=2)
    box = t.objects["box"]
    box.set_pose(env.data, (0.46, 0.3, env.table_top_z + t.box_half[2] - 0.0005))
    mujoco.mj_forward(env.model, env.data)
    assert evaluate_step(env)["box_stays_on_stand"] is False


def _sweep_cases():
    from tasks_testlib import instances_of

    return [
        (cls.name, g, p)
        for cls in STACKED
        for t in cls.gripper_types
        for g in instances_of(t)
        for p in PLATFORMS
        if cls.cell_support(g, p) is None  # the cells a task refuses (the Shadow hand) say why
    ]


@pytest.mark.slow
@pytest.mark.parametrize(("task", "gripper", "platform"), _sweep_cases())
def test_expert_sweep_every_instance(task, gripper, platform):
    env = make_env(task, gripper, platform)
    ok = sum(run_expert(env, s)[0] for s in range(5))
    assert ok >= 4, f"{task} {gripper} {platform}: {ok}/5"
