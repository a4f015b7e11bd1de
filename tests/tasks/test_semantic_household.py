"""The household semantic tasks (HotPan, RipeFruit, WetPaintBox, LooseLidJar, PaintBucket,
KitchenKnife) and the hands' gentle grasp of FragileBox: registration, the rules on constructed
states, and the physics each task's docstring gives for why a strategy fails (another type's
strategy, or the obvious grasp). The per-task contract (seeding, random actions, rule keys, the
default expert on seeds 0 and 1 per type) is in ``test_task_contract.py``."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from tasks_testlib import make_env, run_expert

import miga_envs
from miga_envs.contact import GripperContacts
from miga_envs.experts.base import Expert, Strategy
from miga_envs.experts.primitives import down_mat, top_pick_phases
from miga_envs.tasks.semantic.hot_pan import HotPan
from miga_envs.tasks.semantic.kitchen_knife import KitchenKnife
from miga_envs.tasks.semantic.loose_lid_jar import LooseLidJar
from miga_envs.tasks.semantic.paint_bucket import PaintBucket
from miga_envs.tasks.semantic.ripe_fruit import RipeFruit
from miga_envs.tasks.semantic.wet_paint_box import WetPaintBox

HOUSEHOLD = (HotPan, RipeFruit, WetPaintBox, LooseLidJar, PaintBucket, KitchenKnife)


def _advance(env) -> None:
    env.data.time += env.control_dt


def _hold(env, steps: int) -> dict:
    info = {}
    for _ in range(steps):
        _advance(env)
        info = env.task_def.evaluate(env.model, env.data)
    return info


def _raise(env, name: str, dz: float = 0.12) -> None:
    obj = env.task_def.objects[name]
    obj.set_pose(env.data, obj.pos(env.data) + np.array([0, 0, dz]), obj.quat(env.data))
    mujoco.mj_forward(env.model, env.data)


@pytest.fixture
def touching(monkeypatch):
    """Make the rules see the gripper touching exactly the listed geoms."""

    def _patch(geom_ids):
        ids = {int(g) for g in geom_ids}
        monkeypatch.setattr(
            GripperContacts, "touches_geoms", lambda self, data, gs: bool(ids & {int(g) for g in gs})
        )

    return _patch


def _run(env, strategy: Strategy, seed: int = 0, steps: int = 200) -> tuple[bool, dict, dict]:
    """Roll out a scratch strategy; returns (success at any step, last info, running maxima)."""
    obs, _ = env.reset(seed=seed)
    ex = Expert(env, strategy)
    ok, peak = False, {"lift": -1.0}
    info = {}
    for _ in range(steps):
        obs, _, term, _, info = env.step(ex.act(obs))
        ok = ok or bool(info["is_success"])
        peak["lift"] = max(peak["lift"], info["lift"])
        if term:
            break
    return ok, info, peak


# --- identity -------------------------------------------------------------------------------------------
def test_registered_listed_and_documented():
    listed = {t["name"]: t for t in miga_envs.list_tasks(category="semantic", benchmark_only=True)}
    variants = miga_envs.list_variants()
    for cls in HOUSEHOLD:
        t = listed[cls.name]
        assert t["id"] == f"miga/{cls.name}-v0"
        assert len(t["supported_gripper_types"]) >= 3
        assert "novel" in variants[cls.name]
        doc = cls.__doc__ or ""
        for part in ("Scene", "Randomization", "Success rule", "Gripper strategies", "throughout"):
            assert part in doc or (cls is LooseLidJar and part == "throughout"), (cls.name, part)


def test_semantic_category_covers_both_hands_in_three_tasks():
    listed = miga_envs.list_tasks(category="semantic", benchmark_only=True)
    with_hands = [t["name"] for t in listed if "dexterous" in t["supported_gripper_types"]]
    assert len(with_hands) >= 3
    assert sum(len(t["supported_gripper_types"]) for t in listed) >= 33


def test_strategies_differ_by_gripper_type():
    for task, grippers in (
        ("HotPan", ("franka_hand", "ur10_suction_cup", "inspire_hand")),
        ("RipeFruit", ("robotiq_3f", "soft_2f", "shadow_hand")),
        ("WetPaintBox", ("franka_hand", "robotiq_3f", "ur10_suction_cup")),
        ("LooseLidJar", ("franka_hand", "soft_2f", "ur10_suction_cup")),
        ("PaintBucket", ("franka_hand", "inspire_hand")),
        ("KitchenKnife", ("franka_hand", "ur10_suction_cup")),
    ):
        names = set()
        for g in grippers:
            env = make_env(task, g)
            env.reset(seed=0)
            names.add(miga_envs.make_expert(env).strategy)
        assert len(names) == len(grippers), (task, names)


# --- rules on constructed states -----------------------------------------------------------------------
@pytest.mark.parametrize(
    ("task", "obj", "ok_geom", "bad_geom", "flag"),
    [
        ("HotPan", "pan", "handle_geom", "pan_geom", "pan_contact"),
        ("WetPaintBox", "box", "body_geom", "paint_geom", "paint_contact"),
        ("PaintBucket", "bucket", "bar_geom", "bucket_geom", "bucket_contact"),
        ("KitchenKnife", "knife", "handle_geom", "blade_geom", "blade_contact"),
    ],
)
def test_forbidden_part_touched_once_fails_for_good(touching, task, obj, ok_geom, bad_geom, flag):
    env = make_env(task, "franka_hand")
    env.reset(seed=0)
    t = env.task_def
    _raise(env, obj)
    touching([getattr(t, ok_geom)])
    info = _hold(env, t.hold_steps)
    assert info["held"] and not info[flag] and info["is_success"]
    env.reset(seed=0)
    _raise(env, obj)
    touching([getattr(t, bad_geom)])  # the forbidden part alone: not held, and latched
    info = _hold(env, 2)
    assert info[flag] and not info["held"] and not info["constraint_ok"]
    touching([getattr(t, ok_geom)])  # back on the allowed part: still failed
    info = _hold(env, t.hold_steps + 2)
    assert info["held"] and info[flag] and not info["is_success"]


def test_bruised_fruit_fails(monkeypatch):
    env = make_env("RipeFruit", "robotiq_3f")
    env.reset(seed=0)
    t = env.task_def
    _raise(env, "fruit")
    monkeypatch.setattr(t, "gripper_touches", lambda data, body_id: body_id == t.objects["fruit"].body_id)
    force = {"value": t.bruise_force + 0.5}
    monkeypatch.setattr(t, "grip_force", lambda model, data: force["value"])
    _hold(env, 1)
    force["value"] = 5.0
    info = _hold(env, t.hold_steps + 2)
    assert info["bruised"] and not info["not_bruised"] and not info["is_success"]


def test_jar_held_only_by_its_lid_is_not_held():
    env = make_env("LooseLidJar", "franka_hand")
    env.reset(seed=0)
    t = env.task_def
    assert t.objects["lid"].body_id != t.objects["jar"].body_id
    assert not t.is_held(env.model, env.data)


# --- the physics behind the strategies ------------------------------------------------------------------
def test_hot_pan_centre_pick_touches_the_pan():
    """The obvious pick at the saucepan's centre of mass closes on the hot pan."""
    env = make_env("HotPan", "franka_hand")
    ok, info, _ = run_expert(env, seed=0, strategy="naive_pinch_at_centre")
    assert not ok and info["pan_contact"]


def test_rigid_full_close_bruises_the_fruit():
    """Three rigid fingers at full command (no force limit) squeeze far past the bruise force."""
    env = make_env("RipeFruit", "robotiq_3f")
    ok, info, _ = run_expert(env, seed=0, strategy="naive_full_close")
    assert not ok and info["bruised"] and info["max_grip_force"] > 2 * info["bruise_force"]


@pytest.mark.parametrize("gripper", ["inspire_hand", "shadow_hand"])
def test_hand_full_close_crushes_but_gentle_cage_lifts(gripper):
    """A hand at full command crushes the fragile box; its force-feedback close lifts it whole."""
    env = make_env("FragileBox", gripper)
    ok, info, _ = run_expert(env, seed=0, strategy="naive_full_close")
    assert not ok and info["crushed"]
    ok, info, _ = run_expert(env, seed=0, strategy="hand_gentle_cage")
    assert ok and info["max_grip_force"] < info["crush_force"]


def test_suction_on_the_wet_top_touches_the_paint():
    env = make_env("WetPaintBox", "ur10_suction_cup")
    ok, info, _ = run_expert(env, seed=0, strategy="naive_top_pick")
    assert not ok and info["paint_contact"]


def test_short_jaws_from_above_land_on_the_paint():
    """The Koch jaw's servo housing lands on the paint before its pads are low on the sides."""
    env = make_env("WetPaintBox", "koch_jaw")
    ok, info, _ = run_expert(env, seed=0, strategy="pinch_sides_below_paint")
    assert not ok and info["paint_contact"]
    ok, info, _ = run_expert(env, seed=0)  # its own side pinch
    assert ok and not info["paint_contact"]


def test_suction_on_the_loose_lid_lifts_only_the_lid():
    env = make_env("LooseLidJar", "ur10_suction_cup")
    ok, info, _ = run_expert(env, seed=0, strategy="naive_top_pick")
    assert not ok and info["lid_lift"] > 0.10 and info["lift"] < 0.02


def test_suction_cannot_seal_on_the_bucket_bail(monkeypatch):
    """A cup pressed on the round grip bar holds nothing: no lip can seal on it (the task is
    opened to suction for the measurement)."""
    monkeypatch.setattr(PaintBucket, "gripper_types", (*PaintBucket.gripper_types, "suction"))
    env = make_env("PaintBucket", "ur10_suction_cup")

    def bar_seal(ex):
        t = ex.task
        p = ex.obj_pos("bucket")
        bar = ex.obj_mat("bucket")[:2, 1]
        z = p[2] + t.bar_z + t.bar_radius + ex.profile.grasp_z_offset
        return top_pick_phases(ex, np.array([p[0], p[1], z]), down_mat(math.atan2(bar[1], bar[0])), 0.15)

    ok, info, peak = _run(env, Strategy("PaintBucket", "bar_seal", ("suction",), bar_seal))
    assert not ok and peak["lift"] < 0.02 and not info["bucket_contact"]


def test_knife_balance_pick_touches_the_blade():
    """Picking the knife at its balance point, where handle meets blade, touches the blade."""
    env = make_env("KitchenKnife", "franka_hand")
    ok, info, _ = run_expert(env, seed=0, strategy="naive_balance_pick")
    assert not ok and info["blade_contact"]
