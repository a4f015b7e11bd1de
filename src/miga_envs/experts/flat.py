"""Experts of the ``flat`` (singulated) tasks, and of the development scene ``Minimal``.

The household flat tasks' strategies are in :mod:`miga_envs.experts.flat_household`
(:func:`~miga_envs.experts.base.strategy_modules` loads it after this one). :func:`push_to_edge_hook_phases` is the Shadow hand's way with a thin
plate: push it over the edge, then hook the curled fingers round the overhang.
"""

from __future__ import annotations

import math

import numpy as np

from miga_envs.experts.base import Actuate, Call, Expert, Hold, MoveTo, register_strategy
from miga_envs.experts.primitives import (
    PUSH_STEP,
    closing_yaw_for_box,
    down_mat,
    nearest_equivalent_yaw,
    pinch_mat,
    plate_overhang,
    push_to_edge_side_grasp_phases,
    suction_plate_phases,
    top_grasp_height,
    top_pick_phases,
    yaw_of_mat,
    yaw_of_quat,
)
from miga_envs.gripper_types import FINGERED_TYPES


# --- Minimal ------------------------------------------------------------------------------------
def _minimal_half(ex: Expert) -> np.ndarray:
    g = ex.task.objects["box"].geom_ids[0]
    return ex.env.model.geom_size[g].copy()


@register_strategy("Minimal", "suction_top", ("suction",), "seal the cup on the cube's top face and lift")
def minimal_suction(ex: Expert):
    half = _minimal_half(ex)
    p = ex.obj_pos("box")
    yaw = yaw_of_mat(ex.tcp_mat)
    z = top_grasp_height(ex.profile, p[2], p[2] + half[2], ex.table_top_z)
    return top_pick_phases(ex, np.array([p[0], p[1], z]), down_mat(yaw), lift=0.2)


@register_strategy(
    "Minimal", "pinch_top", FINGERED_TYPES, "close the fingers across the cube from above and lift"
)
def minimal_pinch(ex: Expert):
    half = _minimal_half(ex)
    p = ex.obj_pos("box")
    # a cube fits the fingers across any of its sides: the quarter turn closest to the wrist's yaw
    yaw, _ = closing_yaw_for_box(yaw_of_quat(ex.obj_quat("box")), half, yaw_of_mat(ex.tcp_mat), math.pi / 2)
    z = top_grasp_height(ex.profile, p[2], p[2] + half[2], ex.table_top_z)
    if ex.profile.gripper_type == "dexterous":  # the hand's power grasp (see flatball_power)
        dx, dz = ex.profile.power_offset
        R = pinch_mat(down_mat(yaw), ex.profile.opposition_axis)
        g = (
            np.array([p[0], p[1], max(p[2] + dz, ex.table_top_z + ex.profile.tip_depth - 0.01)])
            + dx * R[:, 0]
        )
        return top_pick_phases(ex, g, R, lift=0.2)
    return top_pick_phases(ex, np.array([p[0], p[1], z]), down_mat(yaw), lift=0.2)


# --- FlatCase -----------------------------------------------------------------------------------
@register_strategy("FlatCase", "suction_top", ("suction",), "seal the cup on the case's top face and lift it")
def flatcase_suction(ex: Expert):
    return suction_plate_phases(ex, "case", ex.task.stand_top_z)


@register_strategy(
    "FlatCase",
    "push_to_edge_side_grasp",
    ("parallel_jaw", "three_finger", "soft"),
    "push the case over the stand's edge, then pinch the overhang from the side (closing axis vertical)",
)
def flatcase_push_side(ex: Expert):
    return push_to_edge_side_grasp_phases(ex, "case", ex.task.stand_top_z, noun="case")


#: overhang (m) a hand's hook grasp needs: its curled fingers take about 4 cm of the case's edge
HOOK_OVERHANG = 0.05
#: where the hook grasp puts the tcp: this far inside the case's outer edge and above its
#: centre plane (m), so that the open fingers lie flat over the edge and curl round and under it
HOOK_INSET, HOOK_RISE = 0.005, 0.005
#: how far the hooked case is raised (m): it hangs a little below level from the fingertips
HOOK_LIFT = 0.20


def push_to_edge_hook_phases(ex: Expert, obj: str, surface_z: float, noun: str = "plate") -> list:
    """Push a plate over its support's edge (as :func:`push_to_edge_side_grasp_phases`, kept
    going until it overhangs by :data:`HOOK_OVERHANG`), then hook it: the hand palm down, its
    fingers pointing out over the overhang's edge, curls them round the edge and under the plate
    (the palm and the proximal phalanges above it, the fingertips below) and lifts it.

    A power-synergy hand (the Shadow hand: the four fingers curl, the thumb closes under the
    palm) has no two-sided pinch for a 1.5 cm edge, but its curling fingers make a hook."""
    t = ex.task
    pr = ex.profile
    s = t.edge_side
    phases = push_to_edge_side_grasp_phases(ex, obj, surface_z, overhang=HOOK_OVERHANG, noun=noun)
    labels = [ph.label for ph in phases]
    k_push, k_retreat = labels.index("push_to_edge"), labels.index("retreat")
    R_push = phases[k_push].rot

    def push_on(e: Expert) -> np.ndarray:
        # the recipe's push is bounded in time; on a slow arm it may stop short: go on
        start = e.memory.setdefault("push_on_start", e.tcp_pos.copy())
        need = max(HOOK_OVERHANG - plate_overhang(e, obj), 0.0)
        return np.array([start[0], e.tcp_pos[1] + s * min(need + 0.002, PUSH_STEP), start[2]])

    more = MoveTo(
        "push_to_edge",
        push_on,
        R_push,
        grip=phases[k_push].grip,
        speed=PUSH_STEP,
        tol=0.0005,  # ends on the overhang (or the step bound), not on reaching a moving target
        track=True,
        max_steps=60,
        until=lambda e: plate_overhang(e, obj) >= HOOK_OVERHANG - 0.002,
        description=f"keep sliding the {noun} until it overhangs by the hook's width",
    )
    R = down_mat(math.atan2(s, 0.0))  # fingers (tcp x) pointing out over the edge

    def hook_pos(e: Expert) -> np.ndarray:
        p = e.obj_pos(obj)
        edge_y = t.stand_edge_y() + s * plate_overhang(e, obj)
        centre_z = surface_z + float(t.half_size[2])
        return np.array([p[0], edge_y - s * HOOK_INSET, centre_z + HOOK_RISE])

    hook = [
        MoveTo(
            "approach",
            lambda e: hook_pos(e) + np.array([0.0, 0.0, 0.08]),
            R,
            grip=pr.open_cmd,
            free=True,
            tol=0.006,
            max_steps=80,
            description=f"move the open hand above the {noun}'s overhang, fingers pointing out over its edge",
        ),
        MoveTo(
            "descend",
            hook_pos,
            R,
            grip=pr.open_cmd,
            speed=0.01,
            tol=0.003,
            settle=2,
            max_steps=80,
            role="reach",
            description="lower the palm onto the overhang, the fingers reaching past its edge",
        ),
        Call("remember_grasp", lambda e: e.memory.__setitem__("grasp_tcp", e.tcp_pos)),
        Actuate("grasp", pr.close_cmd, description=f"curl the fingers round the edge and under the {noun}"),
        MoveTo(
            "lift",
            lambda e: e.memory["grasp_tcp"] + np.array([0.0, 0.0, HOOK_LIFT]),
            R,
            grip=pr.close_cmd,
            speed=pr.lift_speed,
            tol=0.005,
            max_steps=80,
            role="lift",
            description=f"lift the hooked {noun}",
        ),
        Hold("hold", 14, grip=pr.close_cmd, description=f"hold the {noun} still"),
    ]
    return [*phases[: k_push + 1], more, *phases[k_push + 1 : k_retreat + 1], *hook]


@register_strategy(
    "FlatCase",
    "push_to_edge_hand",
    ("dexterous",),
    "push the case over the stand's edge, then take the overhang the hand's way: a fingertip pinch "
    "from the side (thumb against the fingertips) or a hook of the curled fingers round the edge "
    "(thumb under the palm)",
)
def flatcase_push_hand(ex: Expert):
    # a hand whose thumb opposes the fingertips (opposition along tcp x: the Inspire hand)
    # pinches the overhang from the side like a jaw; one whose thumb closes under the palm
    # (opposition along tcp y: the Shadow hand's power synergy) has no such pinch for a 1.5 cm
    # edge (0/20 on every arm) and hooks its curled fingers round the edge instead
    if ex.profile.opposition_axis == "x":
        return push_to_edge_side_grasp_phases(ex, "case", ex.task.stand_top_z, noun="case")
    return push_to_edge_hook_phases(ex, "case", ex.task.stand_top_z, noun="case")


@register_strategy(
    "FlatCase",
    "push_to_edge_hook",
    ("dexterous",),
    "push the case over the stand's edge, then hook the curled fingers round the overhang's edge and under it",
    default=False,
)
def flatcase_push_hook(ex: Expert):
    return push_to_edge_hook_phases(ex, "case", ex.task.stand_top_z, noun="case")


# --- FlatBall -----------------------------------------------------------------------------------
def _ball_pick(
    ex: Expert, above_center: float, lift: float = 0.16, clearance: float = 0.004, along: float = 0.0
) -> list:
    t = ex.task
    p = ex.obj_pos("ball")
    yaw = nearest_equivalent_yaw(0.0, yaw_of_mat(ex.tcp_mat), ex.profile.yaw_period)
    R = down_mat(yaw)
    z = max(p[2] + above_center, t.table_z + ex.profile.reach_depth + clearance)
    g = np.array([p[0], p[1], z]) + along * R[:, 0]
    return top_pick_phases(ex, g, R, lift=lift, approach_height=0.08)


@register_strategy(
    "FlatBall", "pinch_equator", ("parallel_jaw",), "pinch the ball between the jaws at its equator"
)
def flatball_pinch(ex: Expert):
    return _ball_pick(ex, 0.0)


@register_strategy(
    "FlatBall",
    "envelop",
    ("three_finger", "soft"),
    "close the fingers around the ball from just above its equator",
)
def flatball_envelop(ex: Expert):
    return _ball_pick(ex, 0.004)


@register_strategy(
    "FlatBall", "power_grasp", ("dexterous",), "cup the ball in the hand: palm above, fingers around"
)
def flatball_power(ex: Expert):
    # the hand's power-grasp offset (GripperProfile.power_offset): for the Inspire hand the palm
    # as low as the fingertips allow (the target lies below the table's virtual floor, which
    # clamps it), so the fingers curl under the ball's equator
    dx, dz = ex.profile.power_offset
    return _ball_pick(ex, dz, clearance=-0.01, along=dx)


# --- FlatCan ------------------------------------------------------------------------------------
def _can_axis_yaw(ex: Expert) -> float:
    a = ex.task.axis(ex.env.data)
    return math.atan2(a[1], a[0])


def _can_pick(ex: Expert, above_center: float, clearance: float = 0.004, along: float = 0.0) -> list:
    t = ex.task
    p = ex.obj_pos("can")
    r = float(t.radius)
    yaw = nearest_equivalent_yaw(_can_axis_yaw(ex) + math.pi / 2, yaw_of_mat(ex.tcp_mat), math.pi)
    R = down_mat(yaw)
    z = top_grasp_height(ex.profile, p[2] + above_center, p[2] + r, t.table_z, clearance=clearance)
    if ex.profile.fingered:
        z = max(z, t.table_z + ex.profile.reach_depth + clearance)
    g = np.array([p[0], p[1], z]) + along * R[:, 0]
    return top_pick_phases(ex, g, R, lift=0.16, approach_height=0.08)


@register_strategy(
    "FlatCan",
    "pinch_across",
    ("parallel_jaw", "three_finger", "soft"),
    "close across the can's diameter at its middle, closing axis perpendicular to its axis",
)
def flatcan_pinch(ex: Expert):
    return _can_pick(ex, 0.0)


@register_strategy("FlatCan", "power_grasp", ("dexterous",), "wrap the hand around the can's middle")
def flatcan_power(ex: Expert):
    # the hand's power-grasp offset (see flatball_power)
    dx, dz = ex.profile.power_offset
    return _can_pick(ex, dz, clearance=-0.01, along=dx)


@register_strategy(
    "FlatCan", "suction_top_line", ("suction",), "seal the cup on the top line of the can's side"
)
def flatcan_suction(ex: Expert):
    return _can_pick(ex, 0.0)


@register_strategy(
    "FlatCase",
    "pinch_top",
    FINGERED_TYPES,
    "naive baseline: a top-down pinch across the case's short side (the plate is too thin and too wide)",
    default=False,
)
def flatcase_pinch_top(ex: Expert):
    t = ex.task
    p = ex.obj_pos("case")
    half = np.asarray(t.half_size, dtype=float)
    yaw, _ = closing_yaw_for_box(yaw_of_quat(ex.obj_quat("case")), half, yaw_of_mat(ex.tcp_mat))
    z = max(p[2], t.stand_top_z + ex.profile.reach_depth + 0.002)
    return top_pick_phases(ex, np.array([p[0], p[1], z]), down_mat(yaw), lift=0.14, approach_height=0.08)
