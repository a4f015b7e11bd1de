"""Experts of the household ``stacked`` tasks (:mod:`miga_envs.tasks.stacked_household`)."""

from __future__ import annotations

import math

import numpy as np

from miga_envs.experts.base import Expert, MoveTo, register_strategy
from miga_envs.experts.primitives import (
    CASE_LIFT_STEP,
    down_mat,
    fixed_jaw_shift,
    nearest_equivalent_yaw,
    pinch_mat,
    push_to_edge_side_grasp_phases,
    suction_plate_phases,
    top_grasp_height,
    top_pick_phases,
    yaw_of_mat,
)
from miga_envs.experts.stacked import _box_top_pick
from miga_envs.gripper_types import FINGERED_TYPES


# --- StackedCans ----------------------------------------------------------------------------------
def _can_half(ex: Expert) -> tuple[float, float, float]:
    t = ex.task
    return (t.radius, t.radius, t.half_height)


@register_strategy(
    "StackedCans", "suction_lid", ("suction",), "seal on the top can's flat lid at its axis and lift it"
)
def cans_suction(ex: Expert):
    return _box_top_pick(ex, "top", _can_half(ex), ex.task.lower_top_z, labels={"grasp": "seal"})


@register_strategy(
    "StackedCans",
    "pinch_across",
    ("parallel_jaw", "three_finger", "soft"),
    "close across the top can's diameter at its middle, fingertips above the lower can",
)
def cans_pinch(ex: Expert):
    t = ex.task
    pr = ex.profile
    if pr.grasp.fixed_pad_offset is None:
        return _box_top_pick(ex, "top", _can_half(ex), t.lower_top_z, clearance=0.01)
    # a fixed jaw and a rotating one (the SO-101's): the open jaw swings out and up, so its pad
    # cannot pass down beside the can to its middle without striking the lid's edge: close on
    # the can's upper end, the fixed pad placed at the can's side
    p = ex.obj_pos("top")
    R = down_mat(nearest_equivalent_yaw(0.0, yaw_of_mat(ex.tcp_mat), pr.yaw_period))
    g = np.array([p[0], p[1], p[2] + t.half_height - 0.018]) + fixed_jaw_shift(pr, t.radius) * R[:, 0]
    return top_pick_phases(ex, g, R, lift=0.16, approach_height=0.08)


@register_strategy(
    "StackedCans",
    "wrap_can",
    ("dexterous",),
    "wrap the hand round the top can from above, at its power-grasp offset",
)
def cans_wrap(ex: Expert):
    # the hand branch of the top pick: the grasp centre sits off the tcp (power_offset) and the
    # thumb opposes along the hand's opposition axis
    return _box_top_pick(ex, "top", _can_half(ex), ex.task.lower_top_z, clearance=0.01)


# --- BallOnGlass --------------------------------------------------------------------------------------
def _ball_pick(ex: Expert, above_center: float, clearance: float = 0.004, along: float = 0.0) -> list:
    """A top-down grasp of the ball ``above_center`` over its centre, the fingertips kept
    ``clearance`` above the glass's rim (whatever the gripper's reach)."""
    t = ex.task
    p = ex.obj_pos("ball")
    yaw = nearest_equivalent_yaw(0.0, yaw_of_mat(ex.tcp_mat), ex.profile.yaw_period)
    R = down_mat(yaw)
    z = max(p[2] + above_center, t.rim_z + ex.profile.reach_depth + clearance)
    along += fixed_jaw_shift(ex.profile, t.radius)
    g = np.array([p[0], p[1], z]) + along * R[:, 0]
    return top_pick_phases(ex, g, R, lift=0.16, approach_height=0.08)


@register_strategy(
    "BallOnGlass",
    "pinch_equator",
    ("parallel_jaw",),
    "close the jaws across the ball at its equator, fingertips above the rim",
)
def ball_cup_pinch(ex: Expert):
    return _ball_pick(ex, 0.0)


@register_strategy(
    "BallOnGlass",
    "envelop_above_rim",
    ("three_finger", "soft"),
    "close the fingers round the ball from just above its equator, fingertips above the rim",
)
def ball_cup_envelop(ex: Expert):
    return _ball_pick(ex, 0.004)


@register_strategy(
    "BallOnGlass",
    "cup_from_above",
    ("dexterous",),
    "cup the ball from above with the palm, the fingers curling round it above the rim",
)
def ball_cup_hand(ex: Expert):
    dx, dz = ex.profile.power_offset
    # the hand's fingertips curl inwards below its tcp: keep them 1.2 cm above the rim
    return _ball_pick(ex, dz, clearance=0.012, along=dx)


def crown_press(radius: float, lip_radius: float) -> float:
    """How far (m) to press a cup's bellows onto a sphere's crown: the sphere falls away under
    the lip's edge by ``r - sqrt(r^2 - lip^2)``; less the lip's 3 mm sealing gap, at most 8 mm."""
    sag = radius - math.sqrt(max(radius * radius - lip_radius * lip_radius, 0.0))
    return min(max(sag - 0.003, 0.0), 0.008)


@register_strategy(
    "BallOnGlass",
    "seal_crown_pressed",
    ("suction",),
    "seal on the ball's crown, the bellows pressed down until the lip follows the sphere",
)
def ball_cup_suction(ex: Expert):
    pr = ex.profile
    p = ex.obj_pos("ball")
    r = float(ex.task.radius)
    g = np.array([p[0], p[1], p[2] + r + pr.grasp_z_offset - crown_press(r, 0.5 * pr.aperture)])
    return top_pick_phases(
        ex, g, down_mat(yaw_of_mat(ex.tcp_mat)), lift=0.16, approach_height=0.08, labels={"grasp": "seal"}
    )


# --- PizzaBoxOnBox ------------------------------------------------------------------------------------
@register_strategy(
    "PizzaBoxOnBox", "suction_lid", ("suction",), "seal on the pizza box's lid at its centre and lift it"
)
def pizza_suction(ex: Expert):
    return suction_plate_phases(ex, "pizza", ex.task.support_top_z, lift=0.14)


@register_strategy(
    "PizzaBoxOnBox",
    "side_pinch_overhang",
    FINGERED_TYPES,
    "pinch the pizza box's overhanging edge from the side, closing axis vertical, and lift it",
)
def pizza_side_pinch(ex: Expert):
    t = ex.task
    take = push_to_edge_side_grasp_phases(
        ex, "pizza", t.support_top_z, lift=0.20, noun="pizza box", push=False
    )
    # turn the wrist 22 cm above the carton, out past its edge, before the recipe lowers to the
    # overhang: a 4 cm box stands high, and a wide open hand (the 3-finger's 15 cm) swept into
    # it when the turn was done lower
    out = t.stand_edge_y() + t.edge_side * (ex.profile.reach_depth + 0.06)
    high = np.array([float(ex.obj_pos("pizza")[0]), out, t.support_top_z + 0.22])
    turn = MoveTo(
        "reorient",
        high,
        take[0].rot,
        grip=ex.profile.open_cmd,
        free=True,
        tol=0.01,
        rot_tol=0.06,
        max_steps=70,
        description="move out past the carton's edge, high, turning the closing axis vertical",
    )
    return [turn, *take]


# --- RodAcrossBlocks ----------------------------------------------------------------------------------
def _rod_pick(ex: Expert, above_center: float = 0.0, along: float = 0.0, hand: bool = False) -> list:
    """A top-down grasp at the rod's middle, the closing axis across the rod (a hand: its
    opposition axis across it), the grasp centre ``above_center`` over the rod's axis."""
    t = ex.task
    p = ex.obj_pos("rod")
    a = t.axis(ex.env.data)
    yaw = nearest_equivalent_yaw(math.atan2(a[1], a[0]) + math.pi / 2, yaw_of_mat(ex.tcp_mat), math.pi)
    R = down_mat(yaw)
    if hand:
        R = pinch_mat(R, ex.profile.opposition_axis)
    along += fixed_jaw_shift(ex.profile, t.radius)
    g = np.array([p[0], p[1], p[2] + above_center]) + along * R[:, 0]
    return top_pick_phases(ex, g, R, lift=0.16, approach_height=0.08)


@register_strategy(
    "RodAcrossBlocks",
    "pinch_middle",
    ("parallel_jaw",),
    "close the jaws across the rod's middle, the fingertips dipping into the gap below it",
)
def rod_pinch(ex: Expert):
    return _rod_pick(ex)


@register_strategy(
    "RodAcrossBlocks",
    "wrap_middle",
    ("three_finger", "soft"),
    "close the fingers round the rod's middle from just above its axis, curling under it",
)
def rod_wrap(ex: Expert):
    return _rod_pick(ex, 0.003)


@register_strategy(
    "RodAcrossBlocks",
    "power_grasp_middle",
    ("dexterous",),
    "a power grasp round the rod's middle: fingers under it from the far side, thumb opposing",
)
def rod_power(ex: Expert):
    dx, dz = ex.profile.power_offset
    return _rod_pick(ex, dz, along=dx, hand=True)


# --- PotLid -------------------------------------------------------------------------------------------
def _knob_center(ex: Expert) -> np.ndarray:
    t = ex.task
    return ex.obj_pos("lid") + ex.obj_mat("lid")[:, 2] * (t.lid_half + t.knob_half)


def _lid_top_z(ex: Expert) -> float:
    return float(ex.obj_pos("lid")[2] + ex.task.lid_half)


@register_strategy(
    "PotLid",
    "pinch_knob",
    ("parallel_jaw", "three_finger", "soft"),
    "close on the lid's knob from above, the fingertips stopping above the lid's face",
)
def lid_pinch_knob(ex: Expert):
    k = _knob_center(ex)
    z = max(float(k[2]), _lid_top_z(ex) + ex.profile.reach_depth + 0.004)
    yaw = nearest_equivalent_yaw(0.0, yaw_of_mat(ex.tcp_mat), ex.profile.yaw_period)
    return top_pick_phases(ex, np.array([k[0], k[1], z]), down_mat(yaw), lift=0.14, approach_height=0.08)


@register_strategy(
    "PotLid",
    "hand_on_knob",
    ("dexterous",),
    "close the hand on the lid's knob from above, at its grasp-centre offset, above the lid's face",
)
def lid_hand_knob(ex: Expert):
    pr = ex.profile
    # the power grasp's height offset, but not its offset along the fingers: that centres a
    # 5 cm object under the curling fingers, and a 4 cm knob placed there is missed by the
    # fingers (the Shadow hand: 0/20); on the palm's centre line the fingers close round it
    _, dz = pr.power_offset
    k = _knob_center(ex)
    z = max(float(k[2]) + dz, _lid_top_z(ex) + pr.reach_depth + 0.004)
    R = pinch_mat(down_mat(yaw_of_mat(ex.tcp_mat)), pr.opposition_axis)
    return top_pick_phases(ex, np.array([k[0], k[1], z]), R, lift=0.14, approach_height=0.08)


@register_strategy(
    "PotLid",
    "seal_beside_knob",
    ("suction",),
    "seal on the lid's flat face beside the knob (the knob is narrower than the lip) and lift slowly",
)
def lid_seal_beside(ex: Expert):
    t = ex.task
    pr = ex.profile
    lid = ex.obj_pos("lid")
    # beside the knob, towards the robot: the cup's housing (wider than its lip) clears the
    # knob by 8 mm
    d = t.knob_radius + max(pr.half_x, pr.half_y, 0.5 * pr.aperture) + 0.008
    toward = -lid[:2] / np.linalg.norm(lid[:2])
    top = _lid_top_z(ex)
    z = top_grasp_height(pr, top - t.lid_half, top, t.rim_z)
    g = np.array([lid[0] + d * toward[0], lid[1] + d * toward[1], z])
    return top_pick_phases(
        ex,
        g,
        down_mat(yaw_of_mat(ex.tcp_mat)),
        lift=0.14,
        approach_height=0.08,
        labels={"grasp": "seal"},
        lift_speed=CASE_LIFT_STEP,
    )


# --- StackedPlates ------------------------------------------------------------------------------------
@register_strategy("StackedPlates", "suction_top", ("suction",), "seal on the top plate's centre and lift it")
def plates_suction(ex: Expert):
    return suction_plate_phases(ex, "plate", ex.task.support_top_z)


@register_strategy(
    "StackedPlates",
    "slide_to_edge_side_grasp",
    FINGERED_TYPES,
    "slide the top plate over the stack's edge, then pinch the overhang from the side",
)
def plates_slide_side(ex: Expert):
    return push_to_edge_side_grasp_phases(
        ex, "plate", ex.task.support_top_z, lift=0.18, push_label="slide_to_edge", noun="plate"
    )
