"""The semantic tasks (UprightCup, ToolHandle, FragileBox): registration, randomization, success
rules on constructed states (tilted cup, rim grasp, crushed box, tool held by its head), the
physics behind them, random actions, experts."""

from __future__ import annotations

import math

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from tasks_testlib import PLATFORMS, instances_of, make_env, run_expert

import miga_envs
from miga_envs.contact import GripperContacts
from miga_envs.experts.base import Expert, Strategy
from miga_envs.experts.primitives import down_mat, top_pick_phases
from miga_envs.tasks.semantic.fragile_box import FragileBox
from miga_envs.tasks.semantic.tool_handle import ToolHandle
from miga_envs.tasks.semantic.upright_cup import UprightCup

SEMANTIC = (UprightCup, ToolHandle, FragileBox)
CASES = [(cls.name, t) for cls in SEMANTIC for t in cls.gripper_types]


def _advance(env) -> None:
    """Let the rule count one control step on a constructed state (its counters follow data.time)."""
    env.data.time += env.control_dt


def _place(env, name, pos, quat=None):
    obj = env.task_def.objects[name]
    obj.set_pose(env.data, pos, obj.quat(env.data) if quat is None else quat)
    mujoco.mj_forward(env.model, env.data)


@pytest.fixture
def touching(monkeypatch):
    """Make the semantic rules see the gripper touching exactly the listed geoms."""

    def _patch(geom_ids):
        ids = {int(g) for g in geom_ids}
        monkeypatch.setattr(
            GripperContacts, "touches_geoms", lambda self, data, gs: bool(ids & {int(g) for g in gs})
        )

    return _patch


def _tilt_quat(deg: float) -> np.ndarray:
    a = math.radians(deg) / 2
    return np.array([math.cos(a), math.sin(a), 0.0, 0.0])


# --- identity -------------------------------------------------------------------------------------------
def test_registered_and_listed():
    listed = {t["name"]: t for t in miga_envs.list_tasks(category="semantic", benchmark_only=True)}
    assert {c.name for c in SEMANTIC} <= set(listed)
    for cls in SEMANTIC:
        t = listed[cls.name]
        assert t["id"] == f"miga/{cls.name}-v0" and f"miga/{cls.name}-v0" in gym.registry
        assert len(t["supported_gripper_types"]) >= 3
        assert 0.10 <= t["success_height"] <= 0.15
        doc = cls.__doc__ or ""
        assert "Success rule" in doc and "Randomization" in doc and "throughout" in doc


def test_instruction_is_the_objective_and_the_gripper_has_its_own_text():
    env = gym.make("miga/ToolHandle-v0", platform="ur10", gripper="robotiq_3f", obs_type="state")
    env.reset(seed=0)
    u = env.unwrapped
    assert u.category == "semantic" and "handle" in u.task_description
    assert "finger" not in u.task_description and "Robotiq" not in u.task_description
    assert "Robotiq 3-finger" in u.gripper_description and "handle" in u.gripper_description
    env.close()


# --- randomization -------------------------------------------------------------------------------------
def test_randomization_ranges():
    env = make_env("UprightCup", "franka_hand")
    for s in range(8):
        env.reset(seed=s)
        t = env.task_def
        assert 0.028 <= t.radius <= 0.032 and 0.095 <= t.height <= 0.11
        assert 0.2 <= env.model.body_mass[t.objects["cup"].body_id] <= 0.35
        assert t.evaluate(env.model, env.data)["max_tilt_deg"] < 1.0
    env = make_env("ToolHandle", "franka_hand")
    for s in range(8):
        env.reset(seed=s)
        t = env.task_def
        com = env.model.body_ipos[t.objects["tool"].body_id]
        assert com[0] > 0.5 * t.handle_half[0]  # the heavy head pulls the centre of mass towards it
    env = make_env("FragileBox", "soft_2f")
    forces, sides = [], set()
    for s in range(8):
        env.reset(seed=s)
        t = env.task_def
        forces.append(t.crush_force)
        d = t.objects["distractor"].pos(env.data) - t.objects["fragile"].pos(env.data)
        assert 0.11 <= abs(d[1]) <= 0.14
        sides.add(np.sign(d[1]))
    assert min(forces) >= 35.0 and max(forces) <= 40.0 and sides == {1.0, -1.0}


# --- success rules on constructed states ----------------------------------------------------------------
def _hold(env, steps):
    for _ in range(steps):
        _advance(env)
        info = env.task_def.evaluate(env.model, env.data)
    return info


def test_upright_cup_held_by_its_body_passes(touching):
    env = make_env("UprightCup", "franka_hand")
    env.reset(seed=0)
    t = env.task_def
    p = t.objects["cup"].pos(env.data)
    _place(env, "cup", p + np.array([0, 0, 0.12]))
    touching([t.body_geom])
    info = _hold(env, t.hold_steps)
    assert info["is_success"] and info["held"] and info["upright"] and not info["rim_contact"]


def test_tilted_cup_fails_even_after_it_is_upright_again(touching):
    env = make_env("UprightCup", "franka_hand")
    env.reset(seed=0)
    t = env.task_def
    p = t.objects["cup"].pos(env.data) + np.array([0, 0, 0.12])
    touching([t.body_geom])
    _place(env, "cup", p, _tilt_quat(t.tilt_limit_deg + 8))
    info = _hold(env, 1)
    assert info["tilt_deg"] > t.tilt_limit_deg and not info["upright"] and not info["constraint_ok"]
    _place(env, "cup", p, _tilt_quat(0.0))  # spilled once: stays failed
    info = _hold(env, t.hold_steps + 2)
    assert info["tilt_deg"] < 1.0 and info["max_tilt_deg"] > t.tilt_limit_deg
    assert info["lifted"] and info["held"] and not info["is_success"]
    # a tilt inside the limit is fine
    env.reset(seed=0)
    _place(env, "cup", p, _tilt_quat(t.tilt_limit_deg - 5))
    info = _hold(env, t.hold_steps)
    assert info["upright"] and info["is_success"]


def test_rim_grasp_fails(touching):
    env = make_env("UprightCup", "franka_hand")
    env.reset(seed=0)
    t = env.task_def
    _place(env, "cup", t.objects["cup"].pos(env.data) + np.array([0, 0, 0.12]))
    touching([t.rim_geom])  # held by the rim only
    info = _hold(env, t.hold_steps + 1)
    assert info["rim_contact"] and not info["held"] and not info["is_success"]
    touching([t.rim_geom, t.body_geom])  # body and rim: the rim contact still fails the rule
    info = _hold(env, t.hold_steps + 1)
    assert info["held"] and info["rim_contact"] and not info["is_success"]


def test_rim_grasp_fails_in_the_physics():
    """A Franka hand coming from above (the soft gripper's strategy) lands its housing on the rim."""
    env = make_env("UprightCup", "franka_hand")
    ok, info, _ = run_expert(env, seed=0, strategy="body_pinch_upright")
    assert not ok and info["rim_contact"]


def test_tool_held_by_its_head_fails(touching):
    env = make_env("ToolHandle", "franka_hand")
    env.reset(seed=0)
    t = env.task_def
    _place(env, "tool", t.objects["tool"].pos(env.data) + np.array([0, 0, 0.12]))
    touching([t.head_geom])
    info = _hold(env, t.hold_steps + 1)
    assert info["head_contact"] and not info["held"] and not info["is_success"]
    touching([t.handle_geom])
    env.reset(seed=0)
    _place(env, "tool", t.objects["tool"].pos(env.data) + np.array([0, 0, 0.12]))
    info = _hold(env, t.hold_steps)
    assert info["held"] and not info["head_contact"] and info["is_success"]


def test_tool_lifted_by_its_head_fails_in_the_physics():
    """A suction cup sealed on the head's big flat top lifts the tool, and fails the rule."""
    env = make_env("ToolHandle", "ur10_suction_cup")

    def head_pick(ex):
        g = ex.task.head_geom
        top = ex.env.data.geom_xpos[g].copy()
        top[2] += ex.task.head_half[2] + ex.profile.grasp_z_offset
        return top_pick_phases(ex, top, down_mat(0.0), lift=0.15)

    env.reset(seed=0)
    ex = Expert(env, Strategy("ToolHandle", "head_pick", ("suction",), head_pick))
    obs, lifted = None, False
    for _ in range(150):
        obs, _, _, _, info = env.step(ex.act(obs))
        lifted = lifted or info["lift"] > env.task_def.success_height
        assert not info["is_success"]
    assert lifted and info["head_contact"]


def test_crushed_fragile_box_fails(monkeypatch, touching):
    env = make_env("FragileBox", "franka_hand")
    env.reset(seed=0)
    t = env.task_def
    _place(env, "fragile", t.objects["fragile"].pos(env.data) + np.array([0, 0, 0.12]))
    monkeypatch.setattr(t, "gripper_touches", lambda data, body_id: body_id == t.objects["fragile"].body_id)
    force = {"value": 5.0}
    monkeypatch.setattr(t, "grip_force", lambda model, data: force["value"])
    info = _hold(env, t.hold_steps)
    assert info["is_success"] and info["max_grip_force"] == 5.0 and not info["crushed"]
    env.reset(seed=0)
    _place(env, "fragile", t.objects["fragile"].pos(env.data) + np.array([0, 0, 0.12]))
    force["value"] = t.crush_force + 1.0
    _hold(env, 1)
    force["value"] = 5.0  # one step over the limit is enough: crushed for good
    info = _hold(env, t.hold_steps + 2)
    assert info["crushed"] and info["max_grip_force"] > info["crush_force"] and not info["is_success"]


def test_full_force_crushes_in_the_physics():
    """A Franka hand closing at full command (the soft gripper's strategy) crushes the box."""
    env = make_env("FragileBox", "franka_hand")
    ok, info, _ = run_expert(env, seed=0, strategy="soft_full_close")
    assert not ok and info["crushed"] and info["max_grip_force"] > 100.0


# --- experts --------------------------------------------------------------------------------------------
def test_strategies_differ_by_gripper_type():
    names = {}
    for g in ("franka_hand", "robotiq_3f", "soft_2f"):
        env = make_env("UprightCup", g)
        env.reset(seed=0)
        names[g] = miga_envs.make_expert(env).strategy
    assert len(set(names.values())) == 3


@pytest.mark.slow
@pytest.mark.parametrize("platform", PLATFORMS)
@pytest.mark.parametrize(("task", "gtype"), CASES)
def test_expert_every_instance_and_platform(task, gtype, platform):
    for g in instances_of(gtype):
        if miga_envs.get_task_class(task).cell_support(g, platform) is not None:
            continue  # a cell the task refuses, with its measured reason
        env = make_env(task, g, platform)
        for seed in range(3):
            ok, info, labels = run_expert(env, seed=seed)
            assert ok, f"{task} / {g} / {platform} seed {seed}: {info} {labels}"
