"""Experts of the ``constrained`` tasks (``WallSlot``, ``NarrowBin``, ``LowShelf``; the holder
tasks' strategies are in :mod:`miga_envs.experts.constrained_holders`; :func:`strategy_modules`
loads both).

One strategy per (task, gripper type family), registered with
:func:`~miga_envs.experts.base.register_strategy`:

- ``WallSlot``: ``suction_from_above`` (suction) / ``slide_out_then_grasp`` (fingers: push the box
  out of an open end of the slot with the closed gripper, then pinch it in the open);
- ``NarrowBin``: ``suction_from_above`` / ``rotate_into_end_gaps`` (fingers: turn the closing axis
  along the bin's long axis, pre-shape to the box, reach down into the end gaps);
- ``LowShelf``: ``side_suction_draw_out`` (seal on the front face, draw out, lift) /
  ``side_grasp_draw_out`` (fingers horizontal, closing axis horizontal, grasp, draw out, lift).

Each task also has a naive baseline registered with ``default=False`` (the obvious top-down
pick, which the constraint defeats): ``naive_top_pinch`` (WallSlot, NarrowBin), ``naive_top_pick``
(LowShelf).

The gripper's geometry comes from its profile (:class:`~miga_envs.experts.primitives.GripperProfile`:
the aperture table behind :func:`~miga_envs.experts.primitives.command_for_half_gap`, the pusher
configuration, the fingertip reach, the body gap), set on the gripper classes.
"""

from __future__ import annotations

import math

import numpy as np

from miga_envs.experts.base import Actuate, Expert, Hold, MoveTo, register_strategy, resolve
from miga_envs.experts.primitives import (
    command_for_half_gap,
    down_mat,
    fixed_jaw_shift,
    side_orientations,
    side_pick_phases,
    tip_reach,
    top_grasp_height,
    top_pick_phases,
    yaw_near,
    yaw_of_quat,
)

FINGERS_2 = ("parallel_jaw", "soft")
SAFE_HEIGHT = 0.13  # above the table top: clear of every fixture
#: soft gripper: open fingertips this far below the table top for a top grasp (the table stops them)
SOFT_TIP_PRESS = 0.001
#: suction cup pressed this far past a vertical face it seals on (m)
SIDE_SUCTION_PRESS = 0.006
#: NarrowBin lift speed at most (m per control step) for a gripper with one fixed jaw: the SO-101
#: / Koch jaw's grip on the box's end faces slips at its own 2 cm per step (6/10 on franka_panda,
#: 2-3/5 on the other arms)
BIN_LIFT_SPEED = 0.01


def _box_half(ex: Expert, name: str = "object") -> np.ndarray:
    g = ex.task.objects[name].geom_ids[0]
    return ex.env.model.geom_size[g].copy()


def _z(ex: Expert, height: float) -> float:
    return ex.table_top_z + height


def _pick_box_in_open(ex: Expert, name: str, lift: float, *, hold_steps: int = 14, labels=None):
    """Top-down pinch of a box lying in the open (pose read at the phase's start)."""

    def grasp_pos(e: Expert):
        p = e.obj_pos(name)
        half = _box_half(e, name)
        z = top_grasp_height(e.profile, p[2], p[2] + half[2], e.table_top_z)
        if e.profile.gripper_type == "soft":
            # fingertips down to the table: the curling tips then wrap the box's lower edges (a
            # higher grasp lets the compliant fingers roll the box out)
            z = e.table_top_z + e.profile.tip_depth - SOFT_TIP_PRESS
        # a gripper with one fixed jaw: its fixed pad onto the box's face (0 for the others)
        shift = 0.0 if e.profile.is_suction else fixed_jaw_shift(e.profile, float(min(half[0], half[1])))
        return np.array([p[0], p[1], z]) + shift * resolve(mat, e)[:, 0]

    def mat(e: Expert):
        half = _box_half(e, name)
        yaw = yaw_of_quat(e.obj_quat(name))
        if e.profile.is_suction:
            return down_mat(yaw_near(e, yaw, math.pi / 2))
        # closing axis across the narrower side
        yaw = yaw if half[0] <= half[1] else yaw + math.pi / 2
        return down_mat(yaw_near(e, yaw, math.pi))

    return top_pick_phases(ex, grasp_pos, mat, lift, hold_steps=hold_steps, labels=labels)


# --- WallSlot ---------------------------------------------------------------------------------
@register_strategy(
    "WallSlot",
    "suction_from_above",
    ("suction",),
    "seal the cup on the box's top face between the walls and lift it straight out",
)
def wallslot_suction(ex: Expert):
    return _pick_box_in_open(ex, "object", lift=0.16, labels={"approach": "approach_above", "grasp": "seal"})


@register_strategy(
    "WallSlot",
    "slide_out_then_grasp",
    ("parallel_jaw", "three_finger"),
    "push the box out of the slot's open end with the closed gripper, then pinch it in the open",
)
def wallslot_slide(ex: Expert):
    t = ex.task
    cfg = ex.profile.push
    axis = np.asarray(t.slot_axis())
    center = np.asarray(t.slot_center)
    p = ex.obj_pos("object")
    half = t.box_half
    along0 = float(np.dot(p[:2] - center, axis))
    # push towards the end that leaves the box nearer the robot's centre line
    s = -1.0 if axis[1] * p[1] > 0 else 1.0
    if abs(p[1]) < 1e-3:
        s = 1.0 if along0 >= 0 else -1.0
    start_along = along0 - s * (half[1] + cfg.lead + 0.015)
    end_along = s * (t.wall_half_len + half[1] + 0.015) - s * (half[1] + cfg.lead + 0.005)
    box_top = 2 * half[2]
    wall_top = t.wall_height
    z_tip = 0.012  # tips this high above the table
    z_tcp = z_tip + cfg.tip
    z_tcp = max(z_tcp, box_top - cfg.body_gap + 0.008)  # the housing passes over the box
    if cfg.dip is not None:
        z_tcp = max(z_tcp, wall_top - cfg.dip + cfg.tip)
    yaw = yaw_near(ex, t.slot_yaw + math.pi / 2 + cfg.yaw, math.pi)  # pushing is symmetric under a half turn
    R = down_mat(yaw)

    # a gripper with one fixed jaw closes onto that jaw, off the tcp: centre the closed jaws on
    # the slot's centre line, not the tcp
    fixed = ex.profile.grasp.fixed_pad_offset
    off = -fixed * R[:2, 0] if fixed is not None else np.zeros(2)

    def at(along, height):
        xy = center + along * axis + off
        return np.array([xy[0], xy[1], _z(ex, height)])

    grip = cfg.grip
    phases = [
        MoveTo(
            "approach_slot_end",
            at(start_along, SAFE_HEIGHT),
            R,
            grip=grip,
            free=True,
            jitter=0.003,
            tol=0.006,
            max_steps=120,
            description="move above the slot, behind one end of the box, gripper closed",
        ),
        Actuate(
            "shape_pusher", grip, description="close the gripper into a compact pusher (vent a soft gripper)"
        ),
        MoveTo(
            "insert",
            at(start_along, z_tcp),
            R,
            grip=grip,
            speed=0.02,
            tol=0.004,
            settle=2,
            max_steps=60,
            description="lower the closed gripper into the slot behind the box's end face",
        ),
        MoveTo(
            "slide_out",
            at(end_along, z_tcp),
            R,
            grip=grip,
            speed=0.012,
            tol=0.006,
            max_steps=90,
            description="push the box along the slot until it is clear of the walls",
        ),
        MoveTo(
            "retreat",
            lambda e: e.tcp_pos - s * 0.012 * np.r_[axis, 0.0] + np.array([0, 0, 0.0]),
            R,
            grip=grip,
            speed=0.01,
            tol=0.004,
            max_steps=20,
            description="back off from the box's end face",
        ),
        MoveTo(
            "retreat",
            lambda e: np.r_[e.tcp_pos[:2], _z(e, SAFE_HEIGHT)],
            R,
            grip=-1.0,
            speed=0.03,
            tol=0.01,
            max_steps=40,
            description="rise clear of the box and the walls, open the gripper",
        ),
    ]
    phases += _pick_box_in_open(ex, "object", lift=0.16, labels={"approach": "pregrasp"})
    return phases


# --- NarrowBin --------------------------------------------------------------------------------
@register_strategy(
    "NarrowBin",
    "suction_from_above",
    ("suction",),
    "seal the cup on the box's top face inside the bin and lift it straight out",
)
def narrowbin_suction(ex: Expert):
    return _pick_box_in_open(ex, "object", lift=0.17, labels={"approach": "approach_above", "grasp": "seal"})


@register_strategy(
    "NarrowBin",
    "rotate_into_end_gaps",
    FINGERS_2,
    "turn the closing axis along the bin, pre-shape to the box and reach down into the end gaps",
)
def narrowbin_fingers(ex: Expert):
    t = ex.task
    p = ex.obj_pos("object")
    half = t.box_half
    prof = ex.profile
    yaw = yaw_near(ex, t.bin_yaw + math.pi / 2, math.pi)  # closing axis along the long axis
    R = down_mat(yaw)
    pre = command_for_half_gap(prof, half[1] + 0.012)
    gap = prof.body_gap
    z_center = p[2] - ex.table_top_z
    z = max(z_center, t.wall_height - gap + 0.008, prof.tip_depth + 0.004)
    z = min(z, 2 * half[2] - 0.012)  # keep the pads on the box
    if prof.gripper_type == "soft":  # fingertips down to the floor: the curl wraps the lower edges
        z = max(prof.tip_depth - SOFT_TIP_PRESS, t.wall_height - gap + 0.008)
    # a gripper with one fixed jaw: its fixed pad onto the box's end face (0 for the others)
    grasp = np.array([p[0], p[1], _z(ex, z)]) + fixed_jaw_shift(prof, float(half[1])) * R[:, 0]
    above = grasp.copy()
    above[2] = _z(ex, t.wall_height + prof.tip_depth + 0.05)
    return [
        MoveTo(
            "approach_above",
            above,
            R,
            grip=pre,
            free=True,
            jitter=0.003,
            tol=0.005,
            max_steps=120,
            description="move above the bin with the closing axis along its long axis, fingers pre-shaped",
        ),
        MoveTo(
            "descend_into_gaps",
            grasp,
            R,
            grip=pre,
            speed=0.012,
            tol=0.003,
            settle=2,
            max_steps=80,
            role="reach",
            description="lower the fingers into the gaps at the box's ends",
        ),
        Actuate("grasp", prof.close_cmd, description="close on the box's end faces"),
        MoveTo(
            "lift",
            grasp + np.array([0, 0, 0.17]),
            R,
            grip=prof.close_cmd,
            speed=prof.lift_speed
            if prof.grasp.fixed_pad_offset is None
            else min(prof.lift_speed, BIN_LIFT_SPEED),
            tol=0.005,
            max_steps=80,
            role="lift",
            description="lift the box straight up out of the bin",
        ),
        Hold("hold", 14, grip=prof.close_cmd, description="hold the box above the bin"),
    ]


# --- LowShelf ---------------------------------------------------------------------------------
def _shelf_side_plan(ex: Expert, suction: bool):
    t = ex.task
    prof = ex.profile
    p = ex.obj_pos("object")
    Rb = ex.obj_mat("object")
    half = t.box_half
    # the box face that looks out of the shelf's opening
    axes = [Rb[:, 0], -Rb[:, 0], Rb[:, 1], -Rb[:, 1]]
    halves = [half[0], half[0], half[1], half[1]]
    k = int(np.argmin([np.dot(a[:2], t.shelf_axis) for a in axes]))
    normal, depth_half = axes[k][:2] / np.linalg.norm(axes[k][:2]), halves[k]
    across_half = halves[(k + 2) % 4] if k < 2 else halves[k - 2]
    approach = -normal
    R, R_down = side_orientations(ex, approach)
    keep_low = max(prof.half_y, 0.02) + 0.003  # lowest gripper point below the tcp (horizontal)
    z = max(p[2] - ex.table_top_z, keep_low)
    if suction:
        # press a few millimetres past the face: the box slides a little and stays on the lip
        target_xy = p[:2] + normal * depth_half + approach * SIDE_SUCTION_PRESS
    else:
        target_xy = p[:2] - approach * min(0.004, depth_half * 0.2)
    grasp = np.array([target_xy[0], target_xy[1], _z(ex, z)])
    # stand off in front of the board's front edge: the fingertips (or cup) clear of it by 2.5 cm
    inside = float(np.dot(grasp[:2] - t.front_point, t.shelf_axis))
    standoff = max(0.06, inside + tip_reach(ex) + 0.025)
    front = grasp - np.r_[approach * standoff, 0.0]
    # draw out until the box's far side is 3 cm in front of the board's front edge
    far = float(np.dot(p[:2] - t.front_point, t.shelf_axis)) + depth_half
    draw = max(0.0, far) + 0.035
    return R, R_down, grasp, front, approach, draw, across_half


#: what the LowShelf side grasps do after the grasp (fingers and cup alike)
SHELF_EXTRACTION = {
    "extract": "draw the box out from under the shelf",
    "lift": "lift the box clear of the table",
    "hold": "hold the box in front of the shelf",
}


@register_strategy(
    "LowShelf",
    "side_grasp_draw_out",
    FINGERS_2,
    "come in from the side with the tcp horizontal, grasp across the box, draw it out, lift",
)
def lowshelf_fingers(ex: Expert):
    prof = ex.profile
    R, R_down, grasp, front, approach, draw, across_half = _shelf_side_plan(ex, suction=False)
    pre = command_for_half_gap(prof, across_half + 0.015)
    high_front = front + np.array([0, 0, 0.08])
    pulled = grasp - np.r_[approach * draw, 0.0]
    return side_pick_phases(
        ex,
        R,
        R_down,
        grasp,
        front,
        high_front,
        pulled + np.array([0, 0, 0.15]),
        open_cmd=pre,
        insert_cmd=pre,
        close_cmd=prof.close_cmd,
        lift_speed=prof.lift_speed,
        turn_rise=0.04,
        turn_max_steps=140,
        extract_to=pulled + np.array([0, 0, 0.004]),
        descriptions={
            "orient": "turn the tcp horizontal in front of the shelf, fingers pre-shaped",
            "approach_side": "lower to the box's height in front of the shelf",
            "insert": "slide in under the board around the box",
            "grasp": "close across the box",
            **SHELF_EXTRACTION,
        },
    )


@register_strategy(
    "LowShelf",
    "side_suction_draw_out",
    ("suction",),
    "seal the cup on the box's front face with the tcp horizontal, draw it out, lift",
)
def lowshelf_suction(ex: Expert):
    prof = ex.profile
    R, R_down, grasp, front, approach, draw, _ = _shelf_side_plan(ex, suction=True)
    high_front = front + np.array([0, 0, 0.08])
    pulled = grasp - np.r_[approach * draw, 0.0]
    return side_pick_phases(
        ex,
        R,
        R_down,
        grasp,
        front,
        high_front,
        pulled + np.array([0, 0, 0.18]),
        open_cmd=-1.0,
        insert_cmd=prof.close_cmd,
        close_cmd=prof.close_cmd,
        lift_speed=prof.lift_speed,
        turn_rise=0.04,
        turn_max_steps=140,
        insert_speed=0.004,
        insert_tol=0.002,
        insert_settle=3,
        extract_to=pulled + np.array([0, 0, 0.004]),
        labels={"insert": "press_on_face", "grasp": "seal"},
        descriptions={
            "turn": "turn the wrist so the cup can pitch up towards the shelf",
            "orient": "turn the cup horizontal in front of the shelf",
            "approach_side": "lower to the box's height in front of the shelf",
            "insert": "vacuum on, press the cup onto the box's front face",
            "grasp": "wait for the seal",
            **SHELF_EXTRACTION,
        },
    )


# --- naive baselines (default=False): the obvious top-down pick, which the constraint defeats ----------
@register_strategy(
    "WallSlot",
    "naive_top_pinch",
    ("parallel_jaw", "three_finger"),
    "baseline: pinch the box from above inside the slot (the walls leave no room for the fingers)",
    default=False,
)
def wallslot_naive(ex: Expert):
    return _pick_box_in_open(ex, "object", lift=0.16)


@register_strategy(
    "NarrowBin",
    "naive_top_pinch",
    FINGERS_2,
    "baseline: pinch the box from above across its narrower side (the tight axis: fingers hit the walls)",
    default=False,
)
def narrowbin_naive(ex: Expert):
    return _pick_box_in_open(ex, "object", lift=0.17)


@register_strategy(
    "LowShelf",
    "naive_top_pick",
    ("parallel_jaw", "soft", "suction"),
    "baseline: pick the box from above (the shelf board is in the way)",
    default=False,
)
def lowshelf_naive(ex: Expert):
    return _pick_box_in_open(ex, "object", lift=0.15)
