"""Experts of the ``flat`` (singulated) tasks, and of the development scene ``Minimal``."""

from __future__ import annotations

import math

import numpy as np

from miga_envs.experts.base import Expert, register_strategy
from miga_envs.experts.primitives import (
    closing_yaw_for_box,
    down_mat,
    nearest_equivalent_yaw,
    pinch_mat,
    push_to_edge_side_grasp_phases,
    suction_plate_phases,
    top_grasp_height,
    top_pick_phases,
    yaw_of_mat,
    yaw_of_quat,
)

FINGERED = ("parallel_jaw", "three_finger", "soft", "dexterous")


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


@register_strategy("Minimal", "pinch_top", FINGERED, "close the fingers across the cube from above and lift")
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
    ("parallel_jaw", "three_finger", "soft", "dexterous"),
    "push the case over the stand's edge, then pinch the overhang from the side (closing axis vertical)",
)
def flatcase_push_side(ex: Expert):
    return push_to_edge_side_grasp_phases(ex, "case", ex.task.stand_top_z, noun="case")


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
    ("parallel_jaw", "three_finger", "soft", "dexterous"),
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
