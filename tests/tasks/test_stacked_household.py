"""The household stacked tasks (StackedCans ... StackedPlates in miga_envs.tasks.stacked): rules, constraints tripping,
and the physics that makes each gripper type's strategy the one that fits (a wrong type's
strategy fails for the reason the task's docstring gives)."""

from __future__ import annotations

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from tasks_testlib import PLATFORMS, evaluate_step, instances_of, make_env, run_expert

import miga_envs
from miga_envs.experts.primitives import fixed_jaw_shift, gripper_profile
from miga_envs.tasks.stacked.ball_on_glass import BallOnGlass
from miga_envs.tasks.stacked.pizza_box_on_box import PizzaBoxOnBox
from miga_envs.tasks.stacked.pot_lid import PotLid
from miga_envs.tasks.stacked.rod_across_blocks import RodAcrossBlocks
from miga_envs.tasks.stacked.stacked_cans import StackedCans
from miga_envs.tasks.stacked.stacked_plates import StackedPlates
from miga_taxonomy import TaxonomyError

HOUSEHOLD = (StackedCans, BallOnGlass, PizzaBoxOnBox, RodAcrossBlocks, PotLid, StackedPlates)
#: the objects each task's constraint keeps in place
REST = {
    "StackedCans": ("lower",),
    "BallOnGlass": ("glass",),
    "PizzaBoxOnBox": ("carton",),
    "RodAcrossBlocks": ("block0", "block1"),
    "PotLid": ("pot",),
    "StackedPlates": ("lower0", "lower1"),
}
#: a gripper that can run each task (the constructed-state tests)
ANY_GRIPPER = {
    "StackedCans": "franka_hand",
    "BallOnGlass": "cobot_pump",
    "PizzaBoxOnBox": "cobot_pump",
    "RodAcrossBlocks": "robotiq_2f85",
    "PotLid": "ur10_suction_cup",
    "StackedPlates": "ur10_suction_cup",
}


def _move(env, name, dpos=(0, 0, 0), quat=None):
    obj = env.task_def.objects[name]
    obj.set_pose(env.data, obj.pos(env.data) + np.asarray(dpos), obj.quat(env.data) if quat is None else quat)
    mujoco.mj_forward(env.model, env.data)


def test_registered_in_the_stacked_category():
    listed = {t["name"]: t for t in miga_envs.list_tasks(category="stacked", benchmark_only=True)}
    assert len(listed) == 9
    for cls in HOUSEHOLD:
        t = listed[cls.name]
        assert t["id"] == f"miga/{cls.name}-v0" and len(t["supported_gripper_types"]) >= 3
        for part in ("Scene", "Randomization", "Success rule", "Gripper strategies"):
            assert f"**{part}.**" in cls.__doc__, (cls.name, part)
        assert "novel" in cls.variants and set(cls.variant_descriptions) == {"train", "novel"}
    # the category's (task, gripper type) pairs
    assert sum(len(t["supported_gripper_types"]) for t in listed.values()) >= 33


def test_thin_rod_refuses_suction():
    with pytest.raises(TaxonomyError, match="does not support gripper 'ur10_suction_cup'"):
        gym.make("miga/RodAcrossBlocks-v0", gripper="ur10_suction_cup", obs_type="state")


def test_ball_needs_the_pressed_seal(monkeypatch):
    """The UR10's 5 cm lip stands off a 5-6 cm sphere by more than its sealing gap: without the
    press the cup does not seal (nothing lifted); pressed, it seals and lifts the ball."""
    env = make_env("BallOnGlass", "ur10_suction_cup")
    ok, info, _ = run_expert(env, 0)
    assert ok and info["rest_stays_put"]
    import miga_envs.tasks.stacked.ball_on_glass as sh

    assert sh.crown_press(0.0275, 0.025) == pytest.approx(0.008)
    assert sh.crown_press(0.0275, 0.005) == 0.0
    monkeypatch.setattr(sh, "crown_press", lambda radius, lip_radius: 0.0)
    ok, info, _ = run_expert(env, 0)
    assert not ok and info["lift"] < 0.02


@pytest.mark.parametrize("cls", HOUSEHOLD, ids=lambda c: c.name)
def test_scene_settles_and_randomizes(cls):
    env = make_env(cls.name, ANY_GRIPPER[cls.name])
    states = []
    for seed in (3, 4):
        env.reset(seed=seed)
        for _ in range(10):
            _, _, _, _, info = env.step(np.zeros(7, np.float32))
        assert info["constraint_ok"], f"{cls.name}: the scene does not stay put by itself: {info}"
        assert not info["is_success"] and abs(info["lift"]) < 0.005
        states.append(env.task_def.environment_state(env.model, env.data))
    assert not np.allclose(states[0], states[1]), "two seeds gave the same scene"


@pytest.mark.parametrize("cls", HOUSEHOLD, ids=lambda c: c.name)
def test_rule_and_latched_constraint(cls, patch_held):
    env = make_env(cls.name, ANY_GRIPPER[cls.name])
    t = env.task_def
    env.reset(seed=0)
    assert not evaluate_step(env)["is_success"]
    patch_held(env, [t.objects[t.target].body_id])
    _move(env, t.target, (0, 0, t.success_height + 0.01))
    for _ in range(t.hold_steps):
        info = evaluate_step(env)
    assert info["is_success"] and info["rest_stays_put"]
    # lifted and held, but a supporting object was shoved 3 cm: fails, and stays failed after
    # it is put back (the latch)
    env.reset(seed=0)
    patch_held(env, [t.objects[t.target].body_id])
    _move(env, t.target, (0, 0, t.success_height + 0.01))
    rest = REST[cls.name][-1]
    _move(env, rest, (0.03, 0, 0))
    evaluate_step(env)
    _move(env, rest, (-0.03, 0, 0))
    for _ in range(t.hold_steps + 2):
        info = evaluate_step(env)
    assert info["lifted"] and info["held"] and not info["rest_stays_put"] and not info["is_success"]
    # a tipped-over support fails too
    env.reset(seed=0)
    _move(env, REST[cls.name][0], quat=(np.cos(0.15), np.sin(0.15), 0, 0))
    assert evaluate_step(env)["rest_stays_put"] is False


def test_fixed_jaw_shift_places_the_fixed_pad_at_the_face():
    franka = gripper_profile(make_env("StackedCans", "franka_hand"))
    assert fixed_jaw_shift(franka, 0.02) == 0.0
    so101 = gripper_profile(make_env("StackedCans", "so101_jaw"))
    f = so101.grasp.fixed_pad_offset
    assert f is not None and f < 0
    # tcp + shift + f lands 3 mm outside the object's face on the fixed pad's side
    for w in (0.011, 0.023):
        assert fixed_jaw_shift(so101, w) + f == pytest.approx(-(w + 0.003))


@pytest.mark.parametrize("seed", [0, 1])
def test_rod_a_fixed_jaw_needs_the_shift(seed, monkeypatch):
    """The SO-101's rotating jaw shoves a thin rod across onto its fixed pad: with the tcp at
    the rod's axis (no shift) the 2.2 cm rod is swept off the blocks; with it, it is taken."""
    env = make_env("RodAcrossBlocks", "so101_jaw")
    assert run_expert(env, seed)[0]
    import miga_envs.tasks.stacked.rod_across_blocks as sh

    monkeypatch.setattr(sh, "fixed_jaw_shift", lambda profile, half_width, margin=0.003: 0.0)
    ok, info, _ = run_expert(env, seed)
    assert not ok and info["lift"] < 0.05


def test_pizza_box_too_wide_for_a_top_pinch():
    """The suction strategy run by a parallel jaw (a top-down close on the lid): the 26 cm box
    does not fit between the fingers, nothing is lifted."""
    env = make_env("PizzaBoxOnBox", "franka_hand")
    ok, info, _ = run_expert(env, 0, strategy="suction_lid")
    assert not ok and info["lift"] < 0.02


def test_pot_lid_too_wide_to_pinch_off_the_knob():
    """The suction strategy run by a parallel jaw (closing on the lid's flat face beside the
    knob): a 20 cm lid gives the fingers nothing to close on; on the knob they take it."""
    env = make_env("PotLid", "franka_hand")
    ok, info, _ = run_expert(env, 0, strategy="seal_beside_knob")
    assert not ok and info["lift"] < 0.02
    ok, info, _ = run_expert(env, 0)
    assert ok and info["rest_stays_put"]


def test_plates_flush_stack_gives_fingers_no_hold_from_above():
    """A parallel jaw running the suction strategy (closing on the plate's top face): nothing to
    take hold of; sliding the plate to overhang first (its own strategy) works."""
    env = make_env("StackedPlates", "franka_hand")
    ok, info, _ = run_expert(env, 0, strategy="suction_top")
    assert not ok and info["lift"] < 0.02
    ok, info, labels = run_expert(env, 0)
    assert ok and "slide_to_edge" in labels and info["rest_stays_put"]


def test_ball_fingertips_stay_above_the_rim():
    """Each finger type's grasp height keeps its fingertips above the glass's rim."""
    for gripper in ("franka_hand", "robotiq_2f85", "soft_2f", "inspire_hand"):
        env = make_env("BallOnGlass", gripper)
        env.reset(seed=1)
        ex = miga_envs.make_expert(env, seed=1)
        descend = next(p for p in ex.phases if p.label == "descend")
        z = float(np.asarray(descend.pos)[2])
        assert z - ex.profile.reach_depth > env.task_def.rim_z, gripper


def _sweep_cases():
    return [
        (cls.name, g, p)
        for cls in HOUSEHOLD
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
