"""The flat (singulated) tasks: registration, randomization, success rules, physics, experts."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from tasks_testlib import PLATFORMS, evaluate_step, make_env, run_expert

import miga_envs
from miga_envs.tasks.flat.flat_ball import FlatBall
from miga_envs.tasks.flat.flat_can import FlatCan
from miga_envs.tasks.flat.flat_case import FlatCase

FLAT = (FlatCase, FlatBall, FlatCan)
CASES = [(cls.name, t) for cls in FLAT for t in cls.gripper_types]


def test_registered_and_listed():
    listed = {t["name"]: t for t in miga_envs.list_tasks(category="flat", benchmark_only=True)}
    for cls in FLAT:
        t = listed[cls.name]
        assert t["id"] == f"miga/{cls.name}-v0"
        assert len(t["supported_gripper_types"]) >= 3
        assert 0.10 <= t["success_height"] <= 0.15
        assert cls.__doc__ and "Success rule" in cls.__doc__ and "Randomization" in cls.__doc__


def test_gym_make_instruction_is_the_objective_and_the_gripper_has_its_own_text():
    env = gym.make("miga/FlatCase-v0", platform="ur5", gripper="cobot_pump", obs_type="state")
    env.reset(seed=0)
    u = env.unwrapped
    assert u.category == "flat" and "suction" in u.supported_gripper_types
    assert "case" in u.task_description and "pump" not in u.task_description
    assert "pump" in u.gripper_description and "top face" in u.gripper_description
    env.close()


def test_randomization_ranges():
    env = make_env("FlatCase", "franka_hand")
    sides, masses = set(), []
    for s in range(12):
        env.reset(seed=s)
        t = env.task_def
        h = t.half_size
        assert 0.092 <= h[0] <= 0.102 and 0.0785 <= h[1] <= 0.0835 and 0.0065 <= h[2] <= 0.0085
        sides.add(t.edge_side)
        masses.append(env.model.body_mass[t.objects["case"].body_id])
        # the case lies fully on the stand, inside the chosen edge
        assert abs(t.objects["case"].pos(env.data)[1]) < t.STAND_HALF[1]
    assert sides == {1.0, -1.0}
    assert min(masses) >= 0.10 and max(masses) <= 0.18 and np.ptp(masses) > 0.02


# --- success rules on constructed states ----------------------------------------------------------------
def _lift(env, name, dz):
    import mujoco

    obj = env.task_def.objects[name]
    p = obj.pos(env.data)
    obj.set_pose(env.data, p + np.array([0, 0, dz]), obj.quat(env.data))
    mujoco.mj_forward(env.model, env.data)


def test_flatcase_rule(patch_held):
    env = make_env("FlatCase", "ur10_suction_cup")
    env.reset(seed=0)
    t = env.task_def
    info = evaluate_step(env)
    assert not info["is_success"] and not info["lifted"] and info["not_dropped"]
    # lifted but not held: no success
    _lift(env, "case", 0.12)
    assert evaluate_step(env)["held"] is False
    # lifted and held: success only after hold_steps consecutive steps
    patch_held(env, [t.objects["case"].body_id])
    for k in range(t.hold_steps):
        info = evaluate_step(env)
        assert info["is_success"] == (k == t.hold_steps - 1)
    # once on the table (pushed off the stand) the constraint fails for good
    env.reset(seed=0)
    patch_held(env, [t.objects["case"].body_id])
    case = t.objects["case"]
    case.set_pose(env.data, (0.46, 0.3, env.table_top_z + t.half_size[2] - 0.0005), case.quat(env.data))
    import mujoco

    mujoco.mj_forward(env.model, env.data)
    info = evaluate_step(env)
    assert info["not_dropped"] is False and info["constraint_ok"] is False
    _lift(env, "case", 0.5)
    for _ in range(t.hold_steps + 2):
        info = evaluate_step(env)
    assert info["lifted"] and info["held"] and not info["is_success"]


def test_flatball_rule_coasters(patch_held):
    env = make_env("FlatBall", "franka_hand")
    env.reset(seed=1)
    t = env.task_def
    patch_held(env, [t.objects["ball"].body_id])
    _lift(env, "ball", 0.13)
    for _ in range(t.hold_steps):
        info = evaluate_step(env)
    assert info["is_success"] and info["coasters_still"]
    env.reset(seed=1)
    patch_held(env, [t.objects["ball"].body_id])
    _lift(env, "coaster0", 0.0)
    c = t.objects["coaster0"]
    c.set_pose(env.data, c.pos(env.data) + np.array([0.05, 0, 0]))
    _lift(env, "ball", 0.13)
    for _ in range(t.hold_steps + 1):
        info = evaluate_step(env)
    assert not info["is_success"] and info["coasters_still"] is False


def test_flatcan_rule_level(patch_held):
    env = make_env("FlatCan", "franka_hand")
    env.reset(seed=2)
    t = env.task_def
    patch_held(env, [t.objects["can"].body_id])
    can = t.objects["can"]
    _lift(env, "can", 0.13)
    assert evaluate_step(env)["stays_level"]
    # hanging by one end: the axis near vertical
    can.set_pose(env.data, can.pos(env.data), (1, 0, 0, 0))
    import mujoco

    mujoco.mj_forward(env.model, env.data)
    for _ in range(t.hold_steps + 1):
        info = evaluate_step(env)
    assert info["lifted"] and not info["stays_level"] and not info["is_success"]


# --- the physics, not the labels ----------------------------------------------------------------------------------
class _BallForSuction(FlatBall):
    """FlatBall with suction allowed: to show the cup cannot hold the ball."""

    name = "TestBallSuction"
    gripper_types = ("suction",)
    benchmark = False


@pytest.mark.parametrize("gripper", ["ur10_suction_cup", "cobot_pump"])
def test_suction_cannot_hold_the_ball(gripper):
    from miga_envs.experts.base import Expert, Strategy
    from miga_envs.experts.primitives import down_mat, top_pick_phases

    env = make_env(_BallForSuction, gripper)

    def build(ex):
        p = ex.obj_pos("ball")
        r = ex.task.radius
        return top_pick_phases(
            ex, p + np.array([0, 0, r + ex.profile.grasp_z_offset]), down_mat(0.0), lift=0.16, stall=3
        )

    for seed in range(2):
        obs, _ = env.reset(seed=seed)
        ex = Expert(env, Strategy("TestBallSuction", "suction_top", ("suction",), build), seed=seed)
        best_seal, success = 0.0, False
        for _ in range(120):
            obs, _, _term, _, info = env.step(ex.act(obs))
            best_seal = max(
                best_seal, float(env.gripper.seal(env.data, env.task_def.objects["ball"].body_id))
            )
            success |= info["is_success"]
        assert not success and info["lift"] < 0.02
        assert best_seal < 0.5  # the lip ring never seals on the felt-covered curved surface


@pytest.mark.parametrize("gripper", ["franka_hand", "robotiq_3f", "inspire_hand"])
def test_fingers_cannot_pinch_the_case_from_above(gripper):
    """The naive top pinch fails on the thin, wide case (wider than every aperture, too thin to
    get under); the push-and-side-grasp succeeds."""
    env = make_env("FlatCase", gripper)
    ok_top = [run_expert(env, s, strategy="pinch_top")[0] for s in range(2)]
    ok_side = [run_expert(env, s)[0] for s in range(2)]
    assert not any(ok_top) and all(ok_side)


# --- experts -------------------------------------------------------------------------------------------------------------------------------
def _sweep_cases():
    from tasks_testlib import instances_of

    from miga_envs.tasks.flat.flat_board import FlatBoard
    from miga_envs.tasks.flat.flat_bottle import FlatBottle
    from miga_envs.tasks.flat.flat_remote import FlatRemote
    from miga_envs.tasks.flat.flat_soap import FlatSoap
    from miga_envs.tasks.flat.flat_sponge import FlatSponge
    from miga_envs.tasks.flat.flat_tin import FlatTin

    return [
        (cls.name, g, p)
        for cls in (*FLAT, FlatSponge, FlatRemote, FlatTin, FlatBoard, FlatBottle, FlatSoap)
        for t in cls.gripper_types
        for g in instances_of(t)
        for p in PLATFORMS
        if cls.cell_support(g, p) is None  # the cells a task refuses (the one-fixed-jaw jaws) say why
    ]


@pytest.mark.slow
@pytest.mark.parametrize(("task", "gripper", "platform"), _sweep_cases())
def test_expert_sweep_every_instance(task, gripper, platform):
    env = make_env(task, gripper, platform)
    ok = sum(run_expert(env, s)[0] for s in range(5))
    assert ok >= 4, f"{task} {gripper} {platform}: {ok}/5"
