"""The holder tasks of the constrained category (CupHolder, FoamInsert, BoardStand, EggCup,
BottleRack, BallChannel): what the per-task contract test does not cover: the geometry each
strategy relies on, constraint parts tripping on constructed states, and the physics that makes a
strategy fail where its docstring says it does (the naive baselines, a strategy of another type)."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from tasks_testlib import evaluate_step, make_env

import miga_envs
from miga_envs.experts import load_all_strategies, strategies_for
from miga_envs.tasks.constrained.ball_channel import BallChannel
from miga_envs.tasks.constrained.board_stand import BoardStand
from miga_envs.tasks.constrained.bottle_rack import BottleRack
from miga_envs.tasks.constrained.cup_holder import CupHolder
from miga_envs.tasks.constrained.egg_cup import EggCup
from miga_envs.tasks.constrained.foam_insert import FoamInsert

HOLDER_TASKS = (CupHolder, FoamInsert, BoardStand, EggCup, BottleRack, BallChannel)


def _rollout(env, seed: int, fixture_geoms, strategy: str | None = None) -> tuple[dict, bool]:
    """One seeded expert episode; returns the last info and whether a gripper geom ever touched
    one of ``fixture_geoms``."""
    obs, _ = env.reset(seed=seed)
    expert = miga_envs.make_expert(env, seed=seed, strategy=strategy)
    touched = False
    contacts = env.task_def.contacts
    for _ in range(env.task_def.max_episode_steps):
        obs, _, term, trunc, info = env.step(expert.act(obs))
        touched = touched or contacts.touches_geoms(env.data, fixture_geoms)
        if term or trunc:
            break
    return info, touched


# --- identity ---------------------------------------------------------------------------------------
def test_registered_in_the_constrained_category():
    load_all_strategies()
    listed = {t["name"]: t for t in miga_envs.list_tasks(category="constrained", benchmark_only=True)}
    for cls in HOLDER_TASKS:
        assert cls.name in listed, cls.name
        assert len(cls.gripper_types) >= 3
        for gtype in cls.gripper_types:  # every supported type has its own default strategy
            assert strategies_for(cls.name, gtype), (cls.name, gtype)
        doc = cls.__doc__ or ""
        for part in ("Scene", "Strategies", "Randomization", "Success rule"):
            assert f"**{part}" in doc, (cls.name, part)
        assert "novel" in cls.variants and "novel" in cls.variant_descriptions
    # the hands' tasks: both hands' own strategies exist for these three
    assert {c.name for c in HOLDER_TASKS if "dexterous" in c.gripper_types} == {
        "EggCup",
        "BottleRack",
        "BallChannel",
    }


def test_registered_with_the_task_package():
    """The holder tasks register when miga_envs.tasks loads its modules (no sibling imports them)."""
    import miga_envs
    from miga_envs.tasks import TASK_MODULES

    assert "constrained.cup_holder" in TASK_MODULES
    assert miga_envs.get_task_class("CupHolder") is CupHolder
    assert "CupHolder" in [t["name"] for t in miga_envs.list_tasks(category="constrained")]


# --- geometry the strategies rely on ---------------------------------------------------------------
def test_cupholder_ring_is_tight_and_covers_the_lower_half():
    env = make_env("CupHolder", "ur10_suction_cup")
    for s in range(8):
        env.reset(seed=s)
        t = env.task_def
        assert 0.004 <= t.inner_radius - t.radius <= 0.006  # thinner than any finger
        can_bottom = t.top_z
        assert t.rim_z - can_bottom >= 0.055  # the lower half (and more) is out of reach
        assert t.rim_z < can_bottom + 2 * t.half_height - 0.04  # >= 4 cm exposed above the rim
        # every ring segment's inner face is at the inner radius (no gap a can could slip into)
        for g in t.wall_ids:
            d = np.linalg.norm(env.data.geom_xpos[g][:2] - t.holder_center)
            assert d == pytest.approx(t.inner_radius + t.WALL_HALF_THICK, abs=1e-6)
    env.close()


def test_boardstand_edge_is_narrower_than_cups_and_board_wider_than_jaws():
    env = make_env("BoardStand", "franka_hand")
    for s in range(8):
        env.reset(seed=s)
        t = env.task_def
        assert 2 * t.board_half[0] < 0.025 < 0.032  # the edge is narrower than either cup
        assert 2 * t.board_half[1] > 0.085  # wider than the Robotiq 2F-85's stroke
        n = t.face_normal()
        assert n[1] * t.side < 0  # the sealed face looks back towards the table's centre line
    env.close()


# --- constraint parts on constructed states ---------------------------------------------------------
def test_eggcup_not_dropped_trips_and_stays_tripped():
    env = make_env("EggCup", "franka_hand")
    env.reset(seed=0)
    t = env.task_def
    ball = t.objects["ball"]
    rest = ball.pos(env.data).copy()
    assert evaluate_step(env)["not_dropped"]
    ball.set_pose(env.data, (rest[0] + 0.1, rest[1], t.top_z + t.radius - 0.001), (1, 0, 0, 0))
    mujoco.mj_forward(env.model, env.data)
    assert not evaluate_step(env)["not_dropped"]
    ball.set_pose(env.data, rest, (1, 0, 0, 0))  # back on the cup: the part stays failed
    mujoco.mj_forward(env.model, env.data)
    info = evaluate_step(env)
    assert not info["not_dropped"] and not info["constraint_ok"]
    env.close()


def test_bottlerack_stays_level_trips_when_tipped():
    env = make_env("BottleRack", "franka_hand")
    env.reset(seed=1)
    t = env.task_def
    b = t.objects["bottle"]
    assert evaluate_step(env)["stays_level"]
    tip = np.array([math.cos(math.radians(20)), math.sin(math.radians(20)), 0.0, 0.0])  # 40 deg about x
    q = np.zeros(4)
    mujoco.mju_mulQuat(q, tip, b.quat(env.data))
    b.set_pose(env.data, b.pos(env.data) + np.array([0.0, 0.0, 0.05]), q)
    mujoco.mj_forward(env.model, env.data)
    assert not evaluate_step(env)["stays_level"]
    env.close()


# --- the physics of the strategies ------------------------------------------------------------------
@pytest.mark.parametrize(
    ("task", "fixture"),
    [("CupHolder", "wall_ids"), ("FoamInsert", "foam_ids"), ("BallChannel", "rail_ids")],
)
def test_native_finger_strategy_keeps_clear_of_the_fixture(task, fixture):
    env = make_env(task, "franka_hand")
    ids = getattr(env.task_def, fixture)
    ids = list(ids.values()) if isinstance(ids, dict) else list(ids)
    info, touched = _rollout(env, 0, ids)
    assert info["is_success"] and not touched
    env.close()


@pytest.mark.parametrize(
    ("task", "gripper", "strategy", "fixture"),
    [
        # the 3F's fingers close around the can's middle: they land on the rim and the can stays
        ("CupHolder", "robotiq_3f", "pinch_can_middle", "wall_ids"),
        # fingertips aimed at the box's middle meet the foam
        ("FoamInsert", "robotiq_3f", "pinch_box_middle", "foam_ids"),
        # closing across the channel: the jaws come down on the rails
        ("BallChannel", "franka_hand", "pinch_across_channel", "rail_ids"),
    ],
)
def test_naive_grasp_fails_on_the_fixture(task, gripper, strategy, fixture):
    env = make_env(task, gripper)
    ids = getattr(env.task_def, fixture)
    ids = list(ids.values()) if isinstance(ids, dict) else list(ids)
    info, touched = _rollout(env, 0, ids, strategy=strategy)
    assert not info["is_success"] and touched
    env.close()


@pytest.mark.parametrize(
    ("task", "gripper", "strategy"),
    [
        # across the board's width: wider than the jaws open, nothing is grasped
        ("BoardStand", "franka_hand", "pinch_across_width"),
        # along the bottle: longer than the aperture
        ("BottleRack", "franka_hand", "pinch_along_axis"),
        # a jaw strategy on the hand: the Inspire hand's fingers closing on the ball's top half
        ("EggCup", "inspire_hand", "pinch_high"),
    ],
)
def test_wrong_grasp_geometry_fails(task, gripper, strategy):
    env = make_env(task, gripper)
    info, _ = _rollout(env, 0, [], strategy=strategy)
    assert not info["is_success"] and not info["lifted"]
    env.close()


def test_bottlerack_hand_grasp_sits_past_its_power_offset():
    """The hands' grasp on the raised bottle is the power grasp shifted towards the fingertips
    (UNDERCURL_SHIFT): the tcp lands beyond the bottle's axis along the fingers."""
    from miga_envs.tasks.constrained.bottle_rack import UNDERCURL_SHIFT

    env = make_env("BottleRack", "shadow_hand")
    obs, _ = env.reset(seed=0)
    expert = miga_envs.make_expert(env, seed=0)
    while expert.substep != "grasp":
        obs, *_ = env.step(expert.act(obs))
    t = env.task_def
    d = env.data.site_xpos[env.gripper.tcp_site_id] - t.objects["bottle"].pos(env.data)
    x = env.data.site_xmat[env.gripper.tcp_site_id].reshape(3, 3)[:, 0]
    assert float(d @ x) > expert.profile.power_offset[0] + UNDERCURL_SHIFT - 0.015
    env.close()
