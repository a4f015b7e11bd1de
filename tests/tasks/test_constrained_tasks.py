"""The constrained tasks (WallSlot, NarrowBin, LowShelf): registration, randomization, success
rules on constructed states, the physics of the constraint, random actions, experts."""

from __future__ import annotations

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from tasks_testlib import PLATFORMS, instances_of, make_env, run_expert

import miga_envs
from miga_envs.tasks.constrained.low_shelf import LowShelf
from miga_envs.tasks.constrained.narrow_bin import NarrowBin
from miga_envs.tasks.constrained.wall_slot import WallSlot

CONSTRAINED = (WallSlot, NarrowBin, LowShelf)
CASES = [(cls.name, t) for cls in CONSTRAINED for t in cls.gripper_types]


def _advance(env, dt: float | None = None) -> None:
    """Let the rule count one control step on a constructed state (its counters follow data.time)."""
    env.data.time += env.control_dt if dt is None else dt


def _place(env, name, pos, quat=None):
    obj = env.task_def.objects[name]
    obj.set_pose(env.data, pos, obj.quat(env.data) if quat is None else quat)
    mujoco.mj_forward(env.model, env.data)


# --- identity -----------------------------------------------------------------------------------------
def test_registered_and_listed():
    listed = {t["name"]: t for t in miga_envs.list_tasks(category="constrained", benchmark_only=True)}
    assert {c.name for c in CONSTRAINED} <= set(listed)
    for cls in CONSTRAINED:
        t = listed[cls.name]
        assert t["id"] == f"miga/{cls.name}-v0" and f"miga/{cls.name}-v0" in gym.registry
        assert len(t["supported_gripper_types"]) >= 3
        assert 0.10 <= t["success_height"] <= 0.15
        doc = cls.__doc__ or ""
        assert "Success rule" in doc and "Randomization" in doc and "Strategies" in doc


def test_instruction_is_the_objective_and_platform_kwarg():
    env = gym.make("miga/LowShelf-v0", platform="xarm7", gripper="cobot_pump", obs_type="state")
    env.reset(seed=0)
    u = env.unwrapped
    assert u.category == "constrained" and u.platform == "xarm7"
    assert "shelf" in u.task_description and "pump" not in u.task_description
    assert "pump" in u.gripper_description and "front face" in u.gripper_description
    env.close()


# --- randomization ------------------------------------------------------------------------------------
def test_wallslot_leaves_no_room_for_open_fingers():
    env = make_env("WallSlot", "ur10_suction_cup")
    for s in range(10):
        env.reset(seed=s)
        t = env.task_def
        assert 0.006 <= t.clearance <= 0.010  # < every finger's thickness (Franka pads + fingers: 16 mm)
        assert 2 * t.box_half[1] > 0.155  # longer than the widest aperture (Robotiq 3F)
        assert t.wall_height > 2 * t.box_half[2]  # the box top is below the walls' top
        assert t.report_parts(env.model, env.data)["in_slot"]


def test_narrowbin_and_lowshelf_geometry():
    env = make_env("NarrowBin", "ur10_suction_cup")
    for s in range(10):
        env.reset(seed=s)
        t = env.task_def
        side_gap, end_gap = t.bin_inner - t.box_half[:2]
        assert 0.007 <= side_gap <= 0.010 and 0.05 <= end_gap <= 0.055
        assert 2 * t.box_half[2] - 0.0101 <= t.wall_height <= 2 * t.box_half[2] + 1e-9
        assert t.report_parts(env.model, env.data)["in_bin"]
    env = make_env("LowShelf", "ur10_suction_cup")
    sides = set()
    for s in range(12):
        env.reset(seed=s)
        t = env.task_def
        box = t.objects["object"].pos(env.data)
        assert 0.025 - 1e-9 <= t.underside_z - (box[2] + t.box_half[2]) <= 0.035 + 1e-3
        assert t.report_parts(env.model, env.data)["under_shelf"]
        sides.add(int(np.sign(t.shelf_axis[1])))
    assert sides == {1, -1}


# --- success rules on constructed states -----------------------------------------------------------------
def test_rule_needs_lift_hold_and_consecutive_steps(patch_held):
    env = make_env("WallSlot", "ur10_suction_cup")
    env.reset(seed=0)
    t = env.task_def
    info = t.evaluate(env.model, env.data)
    assert not info["is_success"] and info["held_steps"] == 0 and info["hold_steps"] == t.hold_steps
    p = t.objects["object"].pos(env.data)
    _place(env, "object", p + np.array([0, 0, 0.12]))
    _advance(env)
    info = t.evaluate(env.model, env.data)
    assert info["lifted"] and not info["held"] and not info["is_success"]  # not touched: not held
    patch_held(env, [t.objects["object"].body_id])
    for k in range(t.hold_steps):
        _advance(env)
        info = t.evaluate(env.model, env.data)
        assert info["held_steps"] == k + 1 and info["is_success"] == (k == t.hold_steps - 1)
    # evaluating the same state again does not count a step
    assert t.evaluate(env.model, env.data)["held_steps"] == t.hold_steps
    # not high enough: the streak restarts
    _place(env, "object", p + np.array([0, 0, t.success_height - 0.01]))
    _advance(env)
    info = t.evaluate(env.model, env.data)
    assert not info["lifted"] and info["held_steps"] == 0 and not info["is_success"]


def test_rule_parts_report_where_the_object_is():
    env = make_env("LowShelf", "franka_hand")
    env.reset(seed=1)
    t = env.task_def
    assert t.evaluate(env.model, env.data)["under_shelf"] is True
    p = t.objects["object"].pos(env.data)
    _place(env, "object", np.r_[t.front_point - 0.08 * t.shelf_axis, p[2]])
    assert t.evaluate(env.model, env.data)["under_shelf"] is False
    env = make_env("NarrowBin", "franka_hand")
    env.reset(seed=1)
    t = env.task_def
    p = t.objects["object"].pos(env.data)
    _place(env, "object", p + np.array([0, 0, 0.12]))
    assert t.evaluate(env.model, env.data)["in_bin"] is False


# --- the physics makes the strategy gripper-specific ---------------------------------------------------
@pytest.mark.parametrize(
    ("task", "gripper", "foreign"),
    [
        ("WallSlot", "franka_hand", "suction_from_above"),  # open fingers land on the walls
        ("NarrowBin", "franka_hand", "suction_from_above"),  # closing across the tight axis hits the walls
    ],
)
def test_a_foreign_strategy_fails_in_the_physics(task, gripper, foreign):
    env = make_env(task, gripper)
    ok, info, _ = run_expert(env, seed=0, strategy=foreign)
    assert not ok and not info["lifted"]


# --- experts ------------------------------------------------------------------------------------------------
def test_expert_substeps_are_gripper_specific():
    envs = [make_env("WallSlot", g) for g in ("franka_hand", "cobot_pump")]
    for e in envs:
        e.reset(seed=0)
    jaw, cup = (miga_envs.make_expert(e) for e in envs)
    assert "slide_out" in jaw.substeps and "slide_out" not in cup.substeps
    assert jaw.strategy != cup.strategy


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


# --- the experts' gripper tables still match the gripper models ----------------------------------------
PADS = {
    "franka_hand": ("pad_left", "pad_right"),
    "robotiq_2f85": ("right_pad", "left_pad"),
    "robotiq_3f": ("b_pad", "a_pad"),
    "soft_2f": ("right_seg4", "left_seg4"),
}


@pytest.mark.parametrize("instance", sorted(PADS))
def test_aperture_table_matches_the_gripper_model(instance):
    from miga_envs.experts.primitives import APERTURE_COMMANDS
    from miga_envs.grippers import GRIPPERS

    table = GRIPPERS[instance].grasp.aperture_half_gaps

    env = make_env("Minimal", instance)
    env.reset(seed=0)
    m, d = env.model, env.data
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
    ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "gripper/" + n) for n in PADS[instance]]
    for cmd, expected in zip(APERTURE_COMMANDS[::2], table[::2], strict=True):
        a = np.zeros(7)
        a[6] = cmd
        for _ in range(30):
            env.step(a)
        pt, R = env.tcp_pose()
        lo = []
        for g in ids:
            c, h = m.geom_aabb[g, :3], m.geom_aabb[g, 3:]
            pts = ((corners * h + c) @ d.geom_xmat[g].reshape(3, 3).T + d.geom_xpos[g] - pt) @ R
            lo.append(pts[:, 0])
        # first pad on +x (its inner face: smallest x), second on -x (largest x); they may cross
        inner = (lo[0].min() - lo[1].max()) / 2
        assert abs(inner - expected) < 0.003, (
            f"{instance} command {cmd:+.1f}: half gap {inner:.4f} vs table {expected:.4f}"
        )
