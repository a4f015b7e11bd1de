"""Experts of the ``stacked`` tasks (:mod:`miga_envs.tasks.stacked`)."""

from __future__ import annotations

import math

import numpy as np

from miga_envs.experts.base import Actuate, Expert, Later, MoveTo, register_strategy
from miga_envs.experts.primitives import (
    closing_yaw_for_box,
    down_mat,
    fixed_jaw_shift,
    most_reachable,
    pinch_mat,
    push_to_edge_side_grasp_phases,
    suction_plate_phases,
    top_grasp_height,
    top_pick_phases,
    yaw_of_mat,
    yaw_of_quat,
)
from miga_envs.gripper_types import FINGERED_TYPES


def _box_top_pick(
    ex: Expert,
    obj: str,
    half,
    support_z: float,
    *,
    clearance: float = 0.006,
    lift: float = 0.16,
    approach_height: float = 0.08,
    labels: dict | None = None,
    fixed_jaw_half: float | None = None,
) -> list:
    """A top-down pick of a box: suction on the top face; fingers across its narrow side, as low
    as the surface below allows (the fingertips stay ``clearance`` above ``support_z``).
    ``fixed_jaw_half``: the object's half width across the closing axis, to place a fixed jaw's
    pad at its face (:func:`~miga_envs.experts.primitives.fixed_jaw_shift`; None: no shift)."""
    p = ex.obj_pos(obj)
    pr = ex.profile
    half = np.asarray(half, dtype=float)
    # the current yaw is the reference only while the gripper points down (after a side grasp
    # its closing axis is vertical and its yaw meaningless: use the home yaw)
    ref = yaw_of_mat(ex.tcp_mat) if ex.tcp_mat[2, 2] < -0.7 else 0.0
    if pr.is_suction:
        yaw = ref
        z = top_grasp_height(pr, p[2], p[2] + half[2], support_z)
    else:
        period = math.pi if pr.yaw_period <= math.pi else 2 * math.pi
        yaw, _ = closing_yaw_for_box(yaw_of_quat(ex.obj_quat(obj)), half, ref, period)
        dz = max(pr.power_offset[1], 0.0) if pr.gripper_type == "dexterous" else 0.0
        z = max(p[2] + dz, support_z + pr.reach_depth + clearance)
        # of the symmetric choices, the one the arm reaches best (wrist limits)
        cands = [yaw + k * period for k in (0, -1, 1)]
        above = (p[0], p[1], z + approach_height)
        yaw = cands[most_reachable(ex.env, above, [down_mat(c) for c in cands])]
    R = down_mat(yaw)
    g = np.array([p[0], p[1], z])
    if pr.gripper_type == "dexterous":
        # a hand's grasp centre sits off its tcp, and its thumb may oppose along tcp y
        R = pinch_mat(R, pr.opposition_axis)
        g = g + pr.power_offset[0] * R[:, 0]
    elif fixed_jaw_half is not None:
        g = g + fixed_jaw_shift(pr, fixed_jaw_half) * R[:, 0]
    return top_pick_phases(ex, g, R, lift=lift, approach_height=approach_height, labels=labels)


# --- StackTop -----------------------------------------------------------------------------------
@register_strategy("StackTop", "suction_top", ("suction",), "seal on the top box's top face and lift it off")
def stacktop_suction(ex: Expert):
    t = ex.task
    return _box_top_pick(ex, "top", t.top_half, t.middle_top_z, labels={"grasp": "seal"})


@register_strategy(
    "StackTop",
    "pinch_high",
    FINGERED_TYPES,
    "close across the top box's narrow side, fingertips stopping above the middle box",
)
def stacktop_pinch(ex: Expert):
    t = ex.task
    return _box_top_pick(ex, "top", t.top_half, t.middle_top_z, clearance=0.008)


# --- StackedBooks -------------------------------------------------------------------------------
@register_strategy("StackedBooks", "suction_top", ("suction",), "seal on the top book's cover and lift it")
def books_suction(ex: Expert):
    return suction_plate_phases(ex, "book", ex.task.support_top_z)


@register_strategy(
    "StackedBooks",
    "slide_to_edge_side_grasp",
    FINGERED_TYPES,
    "slide the top book over the stack's edge, then pinch the overhang from the side",
)
def books_slide_side(ex: Expert):
    return push_to_edge_side_grasp_phases(
        ex, "book", ex.task.support_top_z, push_label="slide_to_edge", noun="book"
    )


# --- CoveredBox ---------------------------------------------------------------------------------
def _box_pick_later(ex: Expert):
    labels = {"grasp": "seal"} if ex.profile.is_suction else None

    def build(e: Expert) -> list:
        pick = _box_top_pick(e, "box", e.task.box_half, e.task.stand_top_z, labels=labels)
        # back to the home pose first, turning slowly (a side grasp left the wrist horizontal and
        # the arm far from its home posture): the approach then starts as in a fresh episode
        return [
            MoveTo(
                "return_home",
                e.env.home_tcp_pos,
                down_mat(0.0),
                grip=e.profile.open_cmd,
                speed=0.02,
                rot_speed=0.12,
                tol=0.01,
                rot_tol=0.06,
                max_steps=60,
                description="return to the home pose, pointing down",
            ),
            *pick,
        ]

    return Later(build, ex)


@register_strategy(
    "CoveredBox",
    "lift_cover_then_suction",
    ("suction",),
    "lift the board off by its centre, drop it beside the stand, then seal on the box's top",
)
def covered_suction(ex: Expert):
    t = ex.task
    pr = ex.profile
    b = ex.obj_pos("board")
    s = t.edge_side
    R = down_mat(yaw_of_mat(ex.tcp_mat))
    grasp = np.array([b[0], b[1], b[2] + t.BOARD_HALF[2] + pr.grasp_z_offset])
    up = grasp + np.array([0, 0, 0.07])
    aside = np.array([b[0], t.stand_edge_y() + s * 0.17, up[2]])
    return [
        MoveTo(
            "approach_cover",
            grasp + np.array([0, 0, 0.08]),
            R,
            grip=pr.open_cmd,
            free=True,
            jitter=0.004,
            tol=0.006,
            description="move above the board's centre",
        ),
        MoveTo(
            "descend_cover",
            grasp,
            R,
            grip=pr.open_cmd,
            speed=0.012,
            tol=0.003,
            settle=2,
            stall=3,
            description="lower the cup onto the board",
        ),
        Actuate("seal_cover", pr.close_cmd, description="switch the vacuum on: the cup seals on the board"),
        MoveTo(
            "lift_cover",
            up,
            R,
            grip=pr.close_cmd,
            speed=0.008,
            tol=0.005,
            description="lift the board off the box",
        ),
        MoveTo(
            "move_cover_aside",
            aside,
            R,
            grip=pr.close_cmd,
            speed=0.012,
            tol=0.006,
            description="carry the board out past the stand's edge",
        ),
        Actuate(
            "release_cover",
            pr.open_cmd,
            steps=6,
            description="vent the cup: the board drops beside the stand",
        ),
        _box_pick_later(ex),
    ]


@register_strategy(
    "CoveredBox",
    "side_pinch_cover_then_pick",
    FINGERED_TYPES,
    "pinch the board's overhanging edge from the side, draw it off, then pick the box from above",
)
def covered_side_pinch(ex: Expert):
    t = ex.task
    pr = ex.profile
    s = t.edge_side
    box_top = float(ex.obj_pos("box")[2] + t.box_half[2])
    take = push_to_edge_side_grasp_phases(
        ex, "board", box_top, lift=0.05, noun="board", push=False, hold=False
    )
    R_side = take[0].rot
    return [
        *take,
        MoveTo(
            "move_cover_aside",
            lambda e: e.tcp_pos + np.array([0.0, s * 0.14, 0.02]),
            R_side,
            grip=pr.close_cmd,
            speed=0.01,
            tol=0.006,
            description="draw the board off the box, out past the stand's edge",
        ),
        Actuate("release_cover", pr.open_cmd, description="open: the board drops beside the stand"),
        MoveTo(
            "retreat",
            lambda e: e.tcp_pos + np.array([0.0, 0.0, 0.06]),
            R_side,
            grip=pr.open_cmd,
            speed=0.02,
            tol=0.008,
            max_steps=25,
            description="move the open gripper clear",
        ),
        _box_pick_later(ex),
    ]
