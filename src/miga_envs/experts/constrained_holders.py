"""Experts of the holder tasks (:mod:`miga_envs.tasks.constrained_holders`).

One strategy per (task, gripper type family), registered with
:func:`~miga_envs.experts.base.register_strategy`, and naive baselines (``default=False``):

- ``CupHolder``: ``seal_on_lid`` (suction) / ``pinch_above_rim`` (parallel jaws, three fingers,
  soft fingers: fingertips above the rim over their whole stroke); baseline ``pinch_can_middle``;
- ``FoamInsert``: ``seal_on_top`` / ``pinch_above_foam``; baseline ``pinch_box_middle``;
- ``BoardStand``: ``side_seal_on_face`` (the cup horizontal on the broad face) / ``pinch_top_edge``
  (closing axis across the board's thickness); baselines ``suction_on_top_edge``,
  ``pinch_across_width``;
- ``EggCup``: ``pinch_equator`` (parallel jaws) / ``envelop_above_equator`` (three fingers, soft)
  / ``cup_around_stand`` (dexterous: the hand's power grasp, fingers under the ball around the
  stand); baseline ``pinch_high``;
- ``BottleRack``: ``seal_top_line`` / ``pinch_across_middle`` / ``palm_on_top_curl_under``
  (dexterous); baseline ``pinch_along_axis``;
- ``BallChannel``: ``pinch_equator_along`` / ``envelop_along`` / ``cup_along_channel``
  (dexterous); baseline ``pinch_across_channel``.

A gripper with one fixed jaw shifts its top-down grasps so that the fixed pad lands on the object
(:func:`~miga_envs.experts.primitives.fixed_jaw_shift`).
"""

from __future__ import annotations

import math

import numpy as np

from miga_envs.experts.base import Expert, register_strategy
from miga_envs.experts.primitives import (
    down_mat,
    fixed_jaw_shift,
    most_reachable,
    pinch_mat,
    side_orientations,
    side_pick_phases,
    top_grasp_height,
    top_pick_phases,
    yaw_of_mat,
)
from miga_envs.gripper_types import FINGERED_TYPES

FINGERS = ("parallel_jaw", "three_finger", "soft")
#: suction cup pressed this far past a vertical face it seals on (m)
SIDE_SUCTION_PRESS = 0.006
#: world up
UP = np.array([0.0, 0.0, 1.0])
#: fingertips stay this far above a holder's rim (m)
RIM_CLEARANCE = 0.008
#: the pads' lowest contact this far below the top of the object at least (m)
MIN_PAD_DEPTH = 0.012


def _reachable_down(ex: Expert, pos, yaws) -> np.ndarray:
    """Of the top-down orientations with these yaws, the one the arm reaches best at ``pos``."""
    cands = [down_mat(y) for y in yaws]
    return cands[most_reachable(ex.env, pos, cands)]


# --- CupHolder ----------------------------------------------------------------------------------
@register_strategy(
    "CupHolder", "seal_on_lid", ("suction",), "seal the cup on the can's lid and draw it straight up"
)
def cupholder_suction(ex: Expert):
    t = ex.task
    p = ex.obj_pos("can")
    z = top_grasp_height(ex.profile, p[2], p[2] + t.half_height, ex.table_top_z)
    R = down_mat(yaw_of_mat(ex.tcp_mat))
    return top_pick_phases(ex, np.array([p[0], p[1], z]), R, lift=0.16, labels={"grasp": "seal"})


def _above_rim_z(ex: Expert) -> float:
    """tcp height of a top-down pinch whose fingertips (at any point of the stroke) stay above the
    holder's rim, and whose pads still reach ``MIN_PAD_DEPTH`` down the can."""
    t = ex.task
    pr = ex.profile
    top = ex.obj_pos("can")[2] + t.half_height
    z = t.rim_z + pr.reach_depth + RIM_CLEARANCE
    return min(max(z, top - 0.03), top - MIN_PAD_DEPTH + pr.reach_depth)


@register_strategy(
    "CupHolder",
    "pinch_above_rim",
    FINGERS,
    "close across the can's exposed top part, fingertips held above the holder's rim",
)
def cupholder_pinch(ex: Expert):
    p = ex.obj_pos("can")
    g = np.array([p[0], p[1], _above_rim_z(ex)])
    y0 = yaw_of_mat(ex.tcp_mat)
    R = _reachable_down(ex, g + 0.1 * UP, [y0, y0 + math.pi / 2, y0 - math.pi / 2])
    g = g + fixed_jaw_shift(ex.profile, ex.task.radius) * R[:, 0]
    return top_pick_phases(ex, g, R, lift=0.16)


@register_strategy(
    "CupHolder",
    "pinch_can_middle",
    FINGERS,
    "baseline: pinch the can at its middle, as if it stood free (the fingers land on the rim)",
    default=False,
)
def cupholder_naive(ex: Expert):
    p = ex.obj_pos("can")
    z = top_grasp_height(ex.profile, p[2], p[2] + ex.task.half_height, ex.table_top_z)
    return top_pick_phases(ex, np.array([p[0], p[1], z]), down_mat(yaw_of_mat(ex.tcp_mat)), lift=0.16)


# --- FoamInsert ---------------------------------------------------------------------------------
def _foam_box_pick(ex: Expert, *, above_foam: bool = True) -> list:
    """Top-down pick of the box in the pocket: suction on the top face; fingers across the narrow
    side. With ``above_foam`` the fingertips stay above the foam (else above the table)."""
    t = ex.task
    pr = ex.profile
    p = ex.obj_pos("object")
    half = t.box_half
    top = p[2] + half[2]
    support = t.foam_top_z if above_foam else ex.table_top_z
    if pr.is_suction:
        z = top_grasp_height(pr, p[2], top, support)
        return top_pick_phases(
            ex,
            np.array([p[0], p[1], z]),
            down_mat(yaw_of_mat(ex.tcp_mat)),
            lift=0.16,
            labels={"grasp": "seal"},
        )
    z = max(p[2], support + pr.reach_depth + RIM_CLEARANCE)
    z = min(z, top - MIN_PAD_DEPTH + pr.reach_depth)
    # closing axis across the narrow side (box x): of the half-turn choices the one reached best
    yaw = t.insert_yaw
    cands = [down_mat(yaw + k * math.pi) for k in (0, 1, -1)]
    g = np.array([p[0], p[1], z])
    k = most_reachable(ex.env, g + 0.08 * UP, cands)
    g = g + fixed_jaw_shift(pr, half[0]) * cands[k][:, 0]
    return top_pick_phases(ex, g, cands[k], lift=0.16, approach_height=0.08)


@register_strategy(
    "FoamInsert", "seal_on_top", ("suction",), "seal the cup on the box's top face and lift it out"
)
def foam_suction(ex: Expert):
    return _foam_box_pick(ex)


@register_strategy(
    "FoamInsert",
    "pinch_above_foam",
    FINGERS,
    "close across the box's narrow side, fingertips held above the foam",
)
def foam_pinch(ex: Expert):
    return _foam_box_pick(ex)


@register_strategy(
    "FoamInsert",
    "pinch_box_middle",
    FINGERS,
    "baseline: grasp the box at its middle as if it stood free (the fingertips land on the foam)",
    default=False,
)
def foam_naive(ex: Expert):
    return _foam_box_pick(ex, above_foam=False)


# --- BoardStand ---------------------------------------------------------------------------------
#: the pads reach this far down the board's broad faces from its top edge (m)
EDGE_PINCH_DEPTH = 0.03


@register_strategy(
    "BoardStand",
    "pinch_top_edge",
    FINGERS,
    "come from above with the closing axis across the board's thickness and pinch its top edge",
)
def board_pinch(ex: Expert):
    t = ex.task
    p = ex.obj_pos("board")
    top = p[2] + t.board_half[2]
    z = top - EDGE_PINCH_DEPTH
    yaw = t.stand_yaw  # closing axis along the stand's x: across the board's thickness
    cands = [down_mat(yaw + k * math.pi) for k in (0, 1, -1)]
    g = np.array([p[0], p[1], z])
    k = most_reachable(ex.env, g + 0.1 * UP, cands)
    g = g + fixed_jaw_shift(ex.profile, t.board_half[0]) * cands[k][:, 0]
    return top_pick_phases(ex, g, cands[k], lift=0.16, approach_height=0.08)


@register_strategy(
    "BoardStand",
    "side_seal_on_face",
    ("suction",),
    "turn the cup horizontal, seal on the board's broad face above the rails and draw it straight up",
)
def board_suction(ex: Expert):
    t = ex.task
    pr = ex.profile
    p = ex.obj_pos("board")
    normal = t.face_normal()
    approach = -normal
    R, R_down = side_orientations(ex, approach)
    # seal centre: the upper half of the face, the cup's rim clear of the rails
    z = max(p[2] + 0.015, ex.table_top_z + t.rail_height + max(pr.half_y, pr.half_x) + 0.01)
    z = min(z, p[2] + t.board_half[2] - 0.03)
    face = p[:2] + normal * t.board_half[0]
    grasp = np.array([*(face + approach * SIDE_SUCTION_PRESS), z])
    standoff = grasp - np.r_[approach * 0.06, 0.0]
    high = standoff + np.array([0, 0, 0.06])
    return side_pick_phases(
        ex,
        R,
        R_down,
        grasp,
        standoff,
        high,
        grasp + np.array([0, 0, 0.16]),
        open_cmd=-1.0,
        insert_cmd=pr.close_cmd,
        close_cmd=pr.close_cmd,
        lift_speed=pr.lift_speed,
        turn_rise=0.04,
        turn_max_steps=140,
        insert_speed=0.004,
        insert_tol=0.002,
        insert_settle=3,
        labels={"insert": "press_on_face", "grasp": "seal"},
        descriptions={
            "orient": "turn the cup horizontal in front of the board",
            "approach_side": "move to the seal height in front of the board",
            "insert": "vacuum on, press the cup onto the board's broad face",
            "grasp": "wait for the seal",
            "lift": "draw the board straight up out of the stand",
            "hold": "hold the board above the stand",
        },
    )


@register_strategy(
    "BoardStand",
    "suction_on_top_edge",
    ("suction",),
    "baseline: seal the cup on the board's top edge from above (narrower than the cup)",
    default=False,
)
def board_naive_suction(ex: Expert):
    t = ex.task
    p = ex.obj_pos("board")
    z = top_grasp_height(ex.profile, p[2], p[2] + t.board_half[2], ex.table_top_z)
    return top_pick_phases(
        ex, np.array([p[0], p[1], z]), down_mat(yaw_of_mat(ex.tcp_mat)), lift=0.16, labels={"grasp": "seal"}
    )


@register_strategy(
    "BoardStand",
    "pinch_across_width",
    FINGERS,
    "baseline: pinch the board across its width from above (wider than a parallel gripper opens)",
    default=False,
)
def board_naive_pinch(ex: Expert):
    t = ex.task
    p = ex.obj_pos("board")
    z = p[2] + t.board_half[2] - EDGE_PINCH_DEPTH
    R = down_mat(t.stand_yaw + math.pi / 2)
    return top_pick_phases(ex, np.array([p[0], p[1], z]), R, lift=0.16, approach_height=0.08)


# --- EggCup -------------------------------------------------------------------------------------
def _ball_grasp(ex: Expert, above_center: float, along: float = 0.0, floor: float | None = None) -> list:
    """Top-down grasp of the ball on its cup: the tcp ``above_center`` over the ball's centre
    (``along`` the closing axis), never lower than ``floor`` (world z) when given."""
    p = ex.obj_pos("ball")
    along = along + fixed_jaw_shift(ex.profile, ex.task.radius)
    y0 = yaw_of_mat(ex.tcp_mat)
    cands = [pinch_mat(down_mat(y0 + k * math.pi / 2), ex.profile.opposition_axis) for k in (0, 1, -1)]
    z = p[2] + above_center if floor is None else max(p[2] + above_center, floor)
    gs = [np.array([p[0], p[1], z]) + along * R[:, 0] for R in cands]
    k = most_reachable(ex.env, gs[0] + 0.08 * UP, cands)
    return top_pick_phases(ex, gs[k], cands[k], lift=0.15, approach_height=0.08)


@register_strategy(
    "EggCup", "pinch_equator", ("parallel_jaw",), "pinch the ball between the jaws exactly at its equator"
)
def eggcup_pinch(ex: Expert):
    return _ball_grasp(ex, 0.0)


@register_strategy(
    "EggCup",
    "envelop_above_equator",
    ("three_finger", "soft"),
    "close the fingers around the ball from just above its equator",
)
def eggcup_envelop(ex: Expert):
    return _ball_grasp(ex, 0.004)


@register_strategy(
    "EggCup",
    "cup_around_stand",
    ("dexterous",),
    "cup the ball from above, the fingers curling under its equator around the stand",
)
def eggcup_hand(ex: Expert):
    dx, dz = ex.profile.power_offset
    return _ball_grasp(ex, dz, along=dx)


@register_strategy(
    "EggCup",
    "pinch_high",
    FINGERED_TYPES,
    "baseline: close on the ball's upper half, well above the equator (clear of the stand)",
    default=False,
)
def eggcup_naive(ex: Expert):
    return _ball_grasp(ex, 0.6 * ex.task.radius)


# --- BottleRack ---------------------------------------------------------------------------------
#: lift speed (m per control step) at most, for the long bottle
BOTTLE_LIFT_SPEED = 0.01
#: a hand's grasp centre moves this much further along its fingers for a raised cylinder (m)
UNDERCURL_SHIFT = 0.025


def _bottle_grasp(ex: Expert, above_center: float, along: float = 0.0) -> list:
    """Top-down grasp of the bottle's middle, the tcp x axis (a gripper's closing axis, a hand's
    finger direction) across the bottle's axis."""
    t = ex.task
    p = ex.obj_pos("bottle")
    along = along + fixed_jaw_shift(ex.profile, t.radius)
    a = t.axis(ex.env.data)
    yaw = math.atan2(a[1], a[0]) + math.pi / 2
    cands = [down_mat(yaw + k * math.pi) for k in (0, 1, -1)]
    gs = [np.array([p[0], p[1], p[2] + above_center]) + along * R[:, 0] for R in cands]
    k = most_reachable(ex.env, gs[0] + 0.08 * UP, cands)
    # lifted slowly: the long bottle's inertia otherwise twists it out of small jaws (the SO-101
    # jaw at its own 2 cm per step: 9/20)
    speed = min(ex.profile.lift_speed, BOTTLE_LIFT_SPEED)
    return top_pick_phases(ex, gs[k], cands[k], lift=0.15, approach_height=0.08, lift_speed=speed)


@register_strategy(
    "BottleRack",
    "seal_top_line",
    ("suction",),
    "seal the cup on the top line of the bottle's middle and lift it level",
)
def rack_suction(ex: Expert):
    t = ex.task
    z = top_grasp_height(ex.profile, 0.0, t.radius, 0.0)
    return _bottle_grasp(ex, z)


@register_strategy(
    "BottleRack",
    "pinch_across_middle",
    FINGERS,
    "close across the bottle's diameter at its middle, between the cradles",
)
def rack_pinch(ex: Expert):
    return _bottle_grasp(ex, 0.0)


@register_strategy(
    "BottleRack",
    "palm_on_top_curl_under",
    ("dexterous",),
    "palm on the bottle's middle, fingers across it curling under into the free space",
)
def rack_hand(ex: Expert):
    # the hand's power-grasp offset, shifted further towards the fingertips: the fingers curling
    # under a raised cylinder draw it back towards the thumb (centred on the offset alone, the
    # Shadow hand pushes the bottle out of the cradles in 3 of 8 episodes)
    dx, dz = ex.profile.power_offset
    return _bottle_grasp(ex, dz, along=dx + UNDERCURL_SHIFT)


@register_strategy(
    "BottleRack",
    "pinch_along_axis",
    FINGERS,
    "baseline: close along the bottle's axis, as on a short object (longer than the aperture)",
    default=False,
)
def rack_naive(ex: Expert):
    p = ex.obj_pos("bottle")
    a = ex.task.axis(ex.env.data)
    R = down_mat(math.atan2(a[1], a[0]))
    return top_pick_phases(ex, np.array(p), R, lift=0.15, approach_height=0.08)


# --- BallChannel --------------------------------------------------------------------------------
#: a hand's grasp centre moves this much further along its fingers for a ball that can roll (m)
ROLLING_BALL_SHIFT = 0.0125


def _channel_ball_grasp(ex: Expert, above_center: float, along: float = 0.0, across: bool = False) -> list:
    """Top-down grasp of the ball in the channel: the tcp x axis (a gripper's closing axis, a
    hand's finger direction) along the channel (``across``: across it), ``above_center`` over the
    ball's centre, ``along`` that axis."""
    t = ex.task
    p = ex.obj_pos("ball")
    along = along + fixed_jaw_shift(ex.profile, t.radius)
    a = t.channel_axis()
    yaw = math.atan2(a[1], a[0]) + (math.pi / 2 if across else 0.0)
    cands = [down_mat(yaw + k * math.pi) for k in (0, 1, -1)]
    gs = [np.array([p[0], p[1], p[2] + above_center]) + along * R[:, 0] for R in cands]
    k = most_reachable(ex.env, gs[0] + 0.08 * UP, cands)
    return top_pick_phases(ex, gs[k], cands[k], lift=0.15, approach_height=0.08)


@register_strategy(
    "BallChannel",
    "pinch_equator_along",
    ("parallel_jaw",),
    "turn the closing axis along the channel and pinch the ball at its equator",
)
def channel_pinch(ex: Expert):
    return _channel_ball_grasp(ex, 0.0)


@register_strategy(
    "BallChannel",
    "envelop_along",
    ("three_finger", "soft"),
    "close the fingers around the ball along the channel, from just above its equator",
)
def channel_envelop(ex: Expert):
    return _channel_ball_grasp(ex, 0.004)


@register_strategy(
    "BallChannel",
    "cup_along_channel",
    ("dexterous",),
    "point the fingers along the channel and cup the ball from above, palm over the rails",
)
def channel_hand(ex: Expert):
    # the hand's power-grasp offset, shifted towards the fingertips: a ball free to roll along
    # the channel is drawn back towards the thumb as the fingers curl (on the offset alone the
    # Inspire hand lost it in 8 of 15 episodes on the xarm7, ur10 and ur5)
    dx, dz = ex.profile.power_offset
    return _channel_ball_grasp(ex, dz, along=dx + ROLLING_BALL_SHIFT)


@register_strategy(
    "BallChannel",
    "pinch_across_channel",
    ("parallel_jaw", "three_finger", "soft"),
    "baseline: close across the channel (the fingers land on the rails)",
    default=False,
)
def channel_naive(ex: Expert):
    return _channel_ball_grasp(ex, 0.0, across=True)
