"""The household flat tasks (FlatSponge, FlatRemote, FlatTin, FlatBoard, FlatBottle, FlatSoap)
and the Shadow hand's hook on FlatCase: what the per-task contract test does not cover, the
physics each task's docstring gives as the reason its strategies differ by gripper type."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from tasks_testlib import evaluate_step, make_env, run_expert

import miga_envs
from miga_envs.experts.base import Expert, Strategy
from miga_envs.experts.primitives import down_mat, top_pick_phases
from miga_envs.tasks.flat.flat_board import FlatBoard
from miga_envs.tasks.flat.flat_bottle import FlatBottle
from miga_envs.tasks.flat.flat_remote import FlatRemote
from miga_envs.tasks.flat.flat_soap import FlatSoap
from miga_envs.tasks.flat.flat_sponge import FlatSponge
from miga_envs.tasks.flat.flat_tin import FlatTin

HOUSEHOLD = (FlatSponge, FlatRemote, FlatTin, FlatBoard, FlatBottle, FlatSoap)


def test_registered_with_a_novel_variant_and_three_types():
    listed = {t["name"]: t for t in miga_envs.list_tasks(category="flat", benchmark_only=True)}
    assert len(listed) >= 9
    for cls in HOUSEHOLD:
        t = listed[cls.name]
        assert t["id"] == f"miga/{cls.name}-v0"
        assert len(t["supported_gripper_types"]) >= 3
        assert "novel" in cls.variant_names() and set(cls.variant_descriptions) == {"train", "novel"}
        doc = cls.__doc__ or ""
        for part in ("Scene", "Randomization", "Success rule", "Gripper strategies"):
            assert part in doc, (cls.name, part)
    assert sum(len(listed[n]["supported_gripper_types"]) for n in listed) >= 33


def test_existing_task_paths_still_resolve():
    from miga_envs.tasks.flat.flat_ball import FlatBall
    from miga_envs.tasks.flat.flat_can import FlatCan
    from miga_envs.tasks.flat.flat_case import FlatCase

    for cls in (FlatCase, FlatBall, FlatCan):
        assert miga_envs.get_task_class(cls.name) is cls


@pytest.mark.parametrize("cls", HOUSEHOLD, ids=lambda c: c.name)
def test_novel_variant_changes_the_object(cls):
    env = make_env(cls.name, "ur10_suction_cup" if "suction" in cls.gripper_types else "robotiq_3f")
    novel = make_env(cls.name, env.gripper_name, variant="novel")
    env.reset(seed=4)
    novel.reset(seed=4)
    t, n = env.task_def, novel.task_def
    g, gn = t.objects[t.target].geom_ids[0], n.objects[n.target].geom_ids[0]
    assert not np.allclose(env.model.geom_rgba[g], novel.model.geom_rgba[gn])
    assert not np.allclose(env.model.geom_size[g], novel.model.geom_size[gn])


# --- the physics, not the labels ----------------------------------------------------------------------
class _SpongeForSuction(FlatSponge):
    """FlatSponge with suction allowed: to show a cup cannot hold the porous foam."""

    name = "TestSpongeSuction"
    gripper_types = ("suction",)
    benchmark = False


def _cup_on_top(obj: str):
    def build(ex):
        p = ex.obj_pos(obj)
        top = p[2] + float(ex.task.half_size[2])
        return top_pick_phases(
            ex, np.array([p[0], p[1], top + ex.profile.grasp_z_offset]), down_mat(0.0), lift=0.16
        )

    return build


def test_suction_cannot_hold_the_sponge():
    env = make_env(_SpongeForSuction, "ur10_suction_cup")
    for seed in range(2):
        obs, _ = env.reset(seed=seed)
        ex = Expert(
            env, Strategy("TestSpongeSuction", "suction_top", ("suction",), _cup_on_top("sponge")), seed=seed
        )
        success = False
        for _ in range(120):
            obs, _, _term, _, info = env.step(ex.act(obs))
            success |= info["is_success"]
        # the cup pressed on the foam (its rim touches), but nothing is pulled up
        assert not success and info["lift"] < 0.02


class _TinForJaws(FlatTin):
    """FlatTin with parallel jaws allowed: to show the tin is wider than their opening."""

    name = "TestTinJaws"
    gripper_types = ("parallel_jaw",)
    benchmark = False


def test_parallel_jaws_cannot_straddle_the_tin():
    env = make_env(_TinForJaws, "franka_hand")
    from miga_envs.tasks.flat.flat_tin import flattin_envelop

    for seed in range(2):
        obs, _ = env.reset(seed=seed)
        ex = Expert(
            env, Strategy("TestTinJaws", "envelop_rim", ("parallel_jaw",), flattin_envelop), seed=seed
        )
        success = False
        for _ in range(env.task_def.max_episode_steps):
            obs, _, _term, _, info = env.step(ex.act(obs))
            success |= info["is_success"]
        # the open jaws (8 cm) land on the 8.8-9.2 cm lid instead of beside the rim
        assert not success and info["lift"] < 0.05


def test_three_finger_must_close_from_the_remotes_top_face():
    """From the remote's centre height (the jaws' pinch) the 3F's inward-swinging tips pass under
    the 2.2 cm body; from its top face (its own strategy) they close on the long edges."""
    env = make_env("FlatRemote", "robotiq_3f")
    low = [run_expert(env, s, strategy="pinch_width")[0] for s in range(2)]
    own = [run_expert(env, s)[0] for s in range(2)]
    assert not any(low) and all(own)


def test_shadow_hand_hooks_the_case_and_cannot_pinch_it():
    """The Shadow hand's power synergy has no fingertip pinch for the 1.5 cm case edge (the side
    grasp fails); the hook of its curled fingers round the overhang lifts the case."""
    env = make_env("FlatCase", "shadow_hand")
    assert miga_envs.make_expert(env).strategy == "push_to_edge_hand"
    side = run_expert(env, 0, strategy="push_to_edge_side_grasp")
    hook = run_expert(env, 0)
    assert not side[0] and hook[0]
    assert "push_to_edge" in hook[2] and hook[2].index("push_to_edge") < hook[2].index("grasp")
    assert hook[1]["not_dropped"]


def test_inspire_hand_keeps_the_side_pinch_on_the_case():
    env = make_env("FlatCase", "inspire_hand")
    ok, _info, labels = run_expert(env, 1)
    assert ok and "approach_side" in labels  # the side pinch, not the hook


# --- rules on constructed states ------------------------------------------------------------------------
def _tilt(env, name, quat, dz=0.13):
    obj = env.task_def.objects[name]
    obj.set_pose(env.data, obj.pos(env.data) + np.array([0, 0, dz]), quat)
    mujoco.mj_forward(env.model, env.data)


def _quarter_turn_about_y():
    return np.array([np.cos(np.pi / 4), 0.0, np.sin(np.pi / 4), 0.0])


@pytest.mark.parametrize(
    ("task", "gripper", "part"),
    [
        ("FlatBottle", "franka_hand", "stays_upright"),
        ("FlatRemote", "franka_hand", "stays_level"),
        ("FlatSponge", "franka_hand", "stays_flat"),
        ("FlatSoap", "franka_hand", "stays_flat"),
        ("FlatTin", "robotiq_3f", "stays_level"),
    ],
)
def test_lifted_but_tipped_is_no_success(task, gripper, part, patch_held):
    env = make_env(task, gripper)
    env.reset(seed=0)
    t = env.task_def
    patch_held(env, [t.objects[t.target].body_id])
    _tilt(env, t.target, t.objects[t.target].quat(env.data))
    for _ in range(t.hold_steps):
        info = evaluate_step(env)
    assert info["is_success"] and info[part]
    env.reset(seed=0)
    patch_held(env, [t.objects[t.target].body_id])
    _tilt(env, t.target, _quarter_turn_about_y())
    for _ in range(t.hold_steps + 2):
        info = evaluate_step(env)
    assert info["lifted"] and info["held"] and info[part] is False and not info["is_success"]
    # latched: levelled again, still failed
    _tilt(env, t.target, (1, 0, 0, 0), dz=0.0)
    assert evaluate_step(env)[part] is False


def test_board_dropped_off_the_stand_fails_for_good(patch_held):
    env = make_env("FlatBoard", "ur10_suction_cup")
    env.reset(seed=3)
    t = env.task_def
    board = t.objects["case"]
    patch_held(env, [board.body_id])
    board.set_pose(env.data, (0.46, 0.3, env.table_top_z + t.half_size[2] - 0.0005), board.quat(env.data))
    mujoco.mj_forward(env.model, env.data)
    assert evaluate_step(env)["not_dropped"] is False
    _tilt(env, "case", board.quat(env.data), dz=0.5)
    for _ in range(t.hold_steps + 2):
        info = evaluate_step(env)
    assert info["lifted"] and not info["is_success"]


def test_randomization_ranges():
    env = make_env("FlatRemote", "franka_hand")
    lengths = []
    for s in range(8):
        env.reset(seed=s)
        h = env.task_def.half_size
        assert 0.0825 <= h[0] <= 0.0925 and 0.0225 <= h[1] <= 0.0255 and 0.010 <= h[2] <= 0.012
        lengths.append(h[0])
    assert np.ptp(lengths) > 0.002
    env = make_env("FlatTin", "robotiq_3f")
    for s in range(8):
        env.reset(seed=s)
        assert 0.044 <= env.task_def.radius <= 0.046  # wider than every parallel jaw's opening
