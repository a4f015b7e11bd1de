"""Experts of the household ``semantic`` tasks (``HotPan``, ``RipeFruit``); loaded with
:mod:`miga_envs.experts.semantic`.

- ``HotPan``: ``pinch_handle_near_pan`` (parallel jaw, three fingers: across the handle, fingers
  clear of the pan's wall), ``suction_on_handle_top`` (the cup on the handle's top face, its rim
  clear of the pan), ``wrap_handle`` (dexterous: palm on the handle, fingers curled under it,
  the finger row further out along the handle);
- ``RipeFruit``: ``force_limited_close`` (three rigid fingers at the equator, by force feedback to a
  light grip), ``soft_full_close`` (compliant fingers at full pressure), ``hand_gentle_cage``
  (a hand curls its synergy by force feedback);
- ``WetPaintBox``: ``pinch_sides_below_paint`` (three fingers, soft: from above across the
  narrow sides, palm above the paint), ``side_pinch_below_paint`` (parallel jaw: tcp
  horizontal, across the box) and ``side_seal`` (suction: tcp horizontal, the cup on a side face);
- ``LooseLidJar``: ``straddle_below_lid`` (three fingers, soft: from above, closing on the body
  below the lid), ``side_pinch_body`` (parallel jaw: tcp horizontal, across the body),
  and ``side_seal`` (suction on the jar's side wall);
- ``PaintBucket``: ``pinch_bail`` (fingers across the bail's grip bar) and ``hook_bail``
  (dexterous: palm on the bar, fingers curled round it);
- ``KitchenKnife``: ``pinch_handle_off_blade`` (fingers across the handle towards its blade end)
  and ``suction_on_handle`` (the cup on the handle's top face, a cup radius off the blade).

Naive baselines (``default=False``): ``naive_pinch_at_centre`` (HotPan: the grasp centred on the
saucepan's centre of mass, which lies on the pan), ``naive_full_close`` (RipeFruit),
``naive_top_pick`` (WetPaintBox, LooseLidJar: the ordinary top-down pick / seal, on the paint or
the lid).
"""

from __future__ import annotations

import math

import numpy as np

from miga_envs.experts.base import Actuate, Expert, Hold, MoveTo, Phase, register_strategy
from miga_envs.experts.primitives import (
    command_for_half_gap,
    down_mat,
    most_reachable,
    pinch_mat,
    side_orientations,
    side_pick_phases,
    tip_reach,
    top_pick_phases,
    yaw_near,
    yaw_of_mat,
)
from miga_envs.experts.semantic import (
    HAND_GENTLE_FORCE,
    ForceLimitedClose,
    HandGentleClose,
    RampGrip,
    gentle_lift_phases,
)
from miga_envs.gripper_types import FINGERED_TYPES


def _approach_descend(
    ex: Expert, grasp: np.ndarray, R: np.ndarray, grip: float, what: str, speed: float = 0.012
):
    return [
        MoveTo(
            "approach",
            grasp + np.array([0, 0, 0.10]),
            R,
            grip=grip,
            free=True,
            jitter=0.003,
            tol=0.005,
            max_steps=120,
            description=f"move above the {what}",
        ),
        MoveTo(
            "descend",
            grasp,
            R,
            grip=grip,
            speed=speed,
            tol=0.003,
            settle=2,
            max_steps=80,
            role="reach",
            description=f"lower the gripper onto the {what}",
        ),
    ]


def _lift_hold(grasp: np.ndarray, R: np.ndarray, grip: float, speed: float, noun: str) -> list[Phase]:
    return [
        MoveTo(
            "lift",
            grasp + np.array([0, 0, 0.15]),
            R,
            grip=grip,
            speed=speed,
            tol=0.005,
            max_steps=80,
            role="lift",
            description=f"lift the {noun}",
        ),
        Hold("hold", 14, grip=grip, description=f"hold the {noun} still"),
    ]


# --- HotPan ---------------------------------------------------------------------------------------
def _pan_frame(ex: Expert):
    """Handle direction ``u`` (from the pan's centre out along the handle), its normal ``v``, the
    pan's centre, and the handle's centre height above the table."""
    t = ex.task
    R = ex.obj_mat("pan")
    u = R[:2, 0] / np.linalg.norm(R[:2, 0])
    v = np.array([-u[1], u[0]])
    p = ex.obj_pos("pan")
    return t, p, u, v, p[2] - ex.table_top_z + t.handle_pos[2]


@register_strategy(
    "HotPan",
    "pinch_handle_near_pan",
    ("parallel_jaw", "three_finger", "soft"),
    "close the fingers across the handle close to the pan, fingers clear of its wall, lift",
)
def pan_pinch(ex: Expert):
    prof = ex.profile
    t, p, u, v, h = _pan_frame(ex)
    s = t.radius + prof.finger_half_width + 0.015  # from the pan's centre out along the handle
    xy = p[:2] + s * u
    z = max(h, tip_reach(ex) + 0.004)
    R = down_mat(yaw_near(ex, math.atan2(v[1], v[0]), math.pi))
    grasp = np.array([xy[0], xy[1], ex.table_top_z + z])
    return [
        *_approach_descend(ex, grasp, R, prof.open_cmd, "handle, closing axis across it"),
        Actuate("grasp_handle", prof.close_cmd, description="close across the handle"),
        *_lift_hold(grasp, R, prof.close_cmd, 0.010, "saucepan by its handle"),
    ]


@register_strategy(
    "HotPan",
    "suction_on_handle_top",
    ("suction",),
    "seal the cup on the handle's flat top face, its rim clear of the pan, lift",
)
def pan_suction(ex: Expert):
    prof = ex.profile
    t, p, u, v, h = _pan_frame(ex)
    s = t.radius + prof.aperture / 2 + 0.02
    xy = p[:2] + s * u
    z = h + t.handle_half[2] + prof.grasp_z_offset
    R = down_mat(yaw_near(ex, math.atan2(v[1], v[0]), math.pi / 2))
    grasp = np.array([xy[0], xy[1], ex.table_top_z + z])
    return [
        *_approach_descend(ex, grasp, R, -1.0, "handle's top face", speed=0.010),
        Actuate("seal", prof.close_cmd, description="vacuum on"),
        *_lift_hold(grasp, R, prof.close_cmd, 0.010, "saucepan by its handle"),
    ]


#: the largest half extent (m) of a hand along a handle its hook grasp counts
HOOK_HALF_SPAN = 0.08


@register_strategy(
    "HotPan",
    "wrap_handle",
    ("dexterous",),
    "wrap the hand round the handle: palm on top, fingers curled under it, finger row clear of the pan",
)
def pan_wrap(ex: Expert):
    prof = ex.profile
    t, p, u, v, h = _pan_frame(ex)
    # a hook grasp: both hands curl their fingers in the tcp x-z plane, so tcp x goes across the
    # handle (for a hand whose thumb opposes along tcp y the thumb lies along the handle); the
    # hand's half extent along the handle (tcp y, at most 8 cm: a thumb lying along the handle
    # reaches further, but above it) plus a margin out from the pan's wall
    s = t.radius + min(prof.half_y, HOOK_HALF_SPAN) + 0.015
    R = down_mat(yaw_near(ex, math.atan2(v[1], v[0]), math.pi))
    # the palm rests on the handle's top: never above the hand's power-grasp height
    dz = min(prof.power_offset[1], 0.0)
    xy = p[:2] + s * u
    grasp = np.array([xy[0], xy[1], ex.table_top_z + h + dz])
    return [
        *_approach_descend(ex, grasp, R, prof.open_cmd, "handle, hand open"),
        Actuate("grasp_handle", prof.close_cmd, description="curl the fingers round the handle"),
        *_lift_hold(grasp, R, prof.close_cmd, prof.lift_speed, "saucepan by its handle"),
    ]


@register_strategy(
    "HotPan",
    "naive_pinch_at_centre",
    ("parallel_jaw", "three_finger", "suction", "dexterous"),
    "baseline: an ordinary top pick at the saucepan's centre of mass (on the pan)",
    default=False,
)
def pan_naive(ex: Expert):
    t, _, _, v, _ = _pan_frame(ex)
    com = ex.env.data.xipos[t.objects["pan"].body_id]
    top = ex.table_top_z + 2 * t.pan_half_height
    if ex.profile.is_suction:
        z = top + ex.profile.grasp_z_offset
    else:
        z = max(com[2], ex.table_top_z + tip_reach(ex) + 0.004)
    R = down_mat(yaw_near(ex, math.atan2(v[1], v[0]), math.pi))
    return top_pick_phases(ex, np.array([com[0], com[1], z]), R, 0.15)


# --- RipeFruit ------------------------------------------------------------------------------------
def _fruit_plan(ex: Expert, z_min: float):
    p = ex.obj_pos("fruit")
    R = pinch_mat(down_mat(yaw_near(ex, 0.0, math.pi)), ex.profile.opposition_axis)
    z = max(p[2] - ex.table_top_z, z_min)
    return R, np.array([p[0], p[1], ex.table_top_z + z])


@register_strategy(
    "RipeFruit",
    "force_limited_close",
    ("three_finger",),
    "close at the equator step by step until a light grip force is reached, hold that command, lift",
)
def fruit_gentle(ex: Expert):
    prof = ex.profile
    r = ex.task.radius
    R, grasp = _fruit_plan(ex, tip_reach(ex) + 0.004)
    pre = command_for_half_gap(prof, r + 0.006)
    close = ForceLimitedClose(
        "gentle_close",
        pre,
        prof.gentle_force,
        contact_cmd=command_for_half_gap(prof, r),
        description="close at the equator until a light grip force is reached",
    )
    return [
        *_approach_descend(ex, grasp, R, pre, "tomato, fingers pre-shaped just wider than it"),
        *gentle_lift_phases(ex, grasp, R, close, noun="tomato"),
    ]


@register_strategy(
    "RipeFruit",
    "soft_full_close",
    ("soft",),
    "close the compliant fingers round the equator at full pressure: they cannot squeeze hard enough to bruise",
)
def fruit_soft(ex: Expert):
    prof = ex.profile
    R, grasp = _fruit_plan(ex, prof.tip_depth + 0.002)
    return [
        *_approach_descend(ex, grasp, R, prof.open_cmd, "tomato, fingers vented"),
        RampGrip(
            "inflate", prof.open_cmd, prof.close_cmd, 10, description="raise the pressure over half a second"
        ),
        Actuate("grasp", prof.close_cmd, description="full pressure: the fingers wrap the tomato softly"),
        *_lift_hold(grasp, R, prof.close_cmd, prof.lift_speed, "tomato"),
    ]


@register_strategy(
    "RipeFruit",
    "hand_gentle_cage",
    ("dexterous",),
    "cup the tomato in the open hand, curl the fingers by force feedback to a light grip, lift",
)
def fruit_hand(ex: Expert):
    prof = ex.profile
    # the hand's power-grasp cup: its offset from the tomato's centre (never below the centre:
    # the fingers close under the equator), the fingertips allowed 1 cm below the table's
    # virtual floor (which clamps them)
    dx, dz = prof.power_offset
    p = ex.obj_pos("fruit")
    R = down_mat(yaw_near(ex, 0.0, math.pi))
    z = max(p[2] + max(dz, 0.0), ex.table_top_z + prof.reach_depth - 0.01)
    grasp = np.array([p[0], p[1], z]) + dx * R[:, 0]
    close = HandGentleClose("gentle_close", HAND_GENTLE_FORCE, description="curl the fingers to a light grip")
    return [
        *_approach_descend(ex, grasp, R, prof.open_cmd, "tomato, hand open"),
        *gentle_lift_phases(ex, grasp, R, close, noun="tomato"),
    ]


@register_strategy(
    "RipeFruit",
    "naive_full_close",
    ("three_finger", "dexterous"),
    "baseline: an ordinary top pinch at full grip force",
    default=False,
)
def fruit_naive(ex: Expert):
    R, grasp = _fruit_plan(ex, tip_reach(ex) + 0.004)
    return top_pick_phases(ex, grasp, R, 0.15)


# --- side seal (WetPaintBox, LooseLidJar) ---------------------------------------------------------
#: suction cup pressed this far past the vertical face it seals on (m)
SIDE_SEAL_PRESS = 0.006
#: how far (m) in front of the face the cup turns horizontal before moving in
SIDE_SEAL_STANDOFF = 0.05


def _toward_centre_line(ex: Expert, obj: str) -> np.ndarray:
    """Horizontal approach direction from the table's centre line (y = 0) towards the object."""
    return np.array([0.0, 1.0 if ex.obj_pos(obj)[1] >= 0 else -1.0])


def side_seal_phases(
    ex: Expert, centre, normal, face_dist: float, z: float, noun: str, lift: float = 0.15
) -> list[Phase]:
    """Seal a suction cup, tcp horizontal, on a vertical face: the face's outward ``normal`` (xy),
    ``face_dist`` from the object's ``centre`` (xy) along it, at height ``z`` above the table;
    vacuum on while pressing on, wait for the seal, lift."""
    prof = ex.profile
    n = np.asarray(normal, dtype=float)[:2]
    n = n / np.linalg.norm(n)
    approach = -n
    R, R_down = side_orientations(ex, approach)
    z = max(z, max(prof.half_y, 0.02) + 0.003)  # the cup's lowest point clear of the table
    xy = np.asarray(centre, dtype=float)[:2] + n * face_dist + approach * SIDE_SEAL_PRESS
    grasp = np.array([xy[0], xy[1], ex.table_top_z + z])
    # a short stand-off: from 7 cm the UR5's wrist stalls on the way in for some placements
    standoff = grasp - np.r_[approach * SIDE_SEAL_STANDOFF, 0.0]
    return side_pick_phases(
        ex,
        R,
        R_down,
        grasp,
        standoff,
        standoff + np.array([0, 0, 0.08]),
        grasp + np.array([0, 0, lift]),
        open_cmd=-1.0,
        insert_cmd=prof.close_cmd,
        close_cmd=prof.close_cmd,
        lift_speed=0.010,
        turn_rise=0.04,
        turn_max_steps=140,
        insert_speed=0.004,
        insert_tol=0.002,
        insert_settle=3,
        labels={"insert": "press_on_face", "grasp": "seal"},
        descriptions={
            "turn": "turn the wrist so the cup can pitch up towards the side face",
            "orient": f"turn the cup horizontal beside the {noun}",
            "approach_side": f"lower to the {noun}'s side face",
            "insert": f"vacuum on, press the cup onto the {noun}'s side face",
            "grasp": "wait for the seal",
            "lift": f"lift the {noun}",
            "hold": f"hold the {noun} still",
        },
    )


# --- WetPaintBox ----------------------------------------------------------------------------------
def _paint_box_axes(ex: Expert):
    t = ex.task
    Rb = ex.obj_mat("box")
    return t, ex.obj_pos("box"), Rb[:2, 0] / np.linalg.norm(Rb[:2, 0]), Rb[:2, 1] / np.linalg.norm(Rb[:2, 1])


def _paint_face_towards(ex: Expert, a0):
    """The side face to come in on: of the faces whose inward direction lies within 60 degrees
    of the approach ``a0``, the one whose horizontal tcp the arm reaches best at the box (wrist
    limits); its outward normal, distance from the centre, and the half width across it."""
    t, p, ax, ay = _paint_box_axes(ex)
    h = t.box_half
    faces = [(ax, h[0], h[1]), (-ax, h[0], h[1]), (ay, h[1], h[0]), (-ay, h[1], h[0])]
    faces.sort(key=lambda f: float(np.dot(f[0], a0)))
    cands = [f for f in faces if -float(np.dot(f[0], a0)) >= 0.5] or faces[:1]
    mats = [side_orientations(ex, -f[0])[0] for f in cands]
    return cands[most_reachable(ex.env, p, mats)]


@register_strategy(
    "WetPaintBox",
    "side_pinch_below_paint",
    ("parallel_jaw",),
    "come in from the side with the tcp horizontal, close across the box below the paint, lift",
)
def paint_side_pinch(ex: Expert):
    t = ex.task
    prof = ex.profile
    p = ex.obj_pos("box")
    n, depth, _ = _paint_face_towards(ex, _toward_centre_line(ex, "box"))
    approach = -n
    R, R_down = side_orientations(ex, approach)
    top_h = p[2] - ex.table_top_z + t.box_half[2]
    z = min(max(p[2] - ex.table_top_z, prof.half_y + 0.004), top_h - 0.02)
    grasp = np.array([p[0], p[1], ex.table_top_z + z])
    standoff = grasp - np.r_[approach * (depth + 0.06), 0.0]
    return side_pick_phases(
        ex,
        R,
        R_down,
        grasp,
        standoff,
        standoff + np.array([0, 0, 0.10]),
        grasp + np.array([0, 0, 0.15]),
        open_cmd=prof.open_cmd,
        insert_cmd=prof.open_cmd,
        close_cmd=prof.close_cmd,
        lift_speed=0.010,
        turn_rise=0.03,
        turn_max_steps=120,
        lift_max_steps=120,
        descriptions={
            "orient": "pitch the tcp horizontal beside the box",
            "approach_side": "lower to the box's middle beside it",
            "insert": "move in so the jaws straddle the box",
            "grasp": "close across the box's sides, below the paint",
            "lift": "lift the box",
            "hold": "hold the box still",
        },
    )


@register_strategy(
    "WetPaintBox",
    "pinch_sides_below_paint",
    ("three_finger", "soft"),
    "close across the narrow sides from above, pads low on the sides, palm above the wet top, lift",
)
def paint_pinch(ex: Expert):
    prof = ex.profile
    t, p, ax, ay = _paint_box_axes(ex)
    half = t.box_half
    across = ax if half[0] <= half[1] else ay
    top_h = p[2] - ex.table_top_z + half[2]
    low = prof.tip_depth + 0.002 if prof.gripper_type == "soft" else tip_reach(ex) + 0.004
    # the pads (and the finger parts above them) stay 1 cm below the top edge
    z = max(min(p[2] - ex.table_top_z, top_h - prof.pad_up - 0.010), low)
    R = down_mat(yaw_near(ex, math.atan2(across[1], across[0]), math.pi))
    grasp = np.array([p[0], p[1], ex.table_top_z + z])
    return [
        *_approach_descend(ex, grasp, R, prof.open_cmd, "box, fingers open beside its sides"),
        Actuate("grasp", prof.close_cmd, description="close across the box's sides, below the paint"),
        *_lift_hold(grasp, R, prof.close_cmd, prof.lift_speed, "box"),
    ]


@register_strategy(
    "WetPaintBox",
    "side_seal",
    ("suction",),
    "turn the cup horizontal and seal on the side face towards the table's centre line, lift",
)
def paint_side_seal(ex: Expert):
    p = ex.obj_pos("box")
    n, d, _ = _paint_face_towards(ex, _toward_centre_line(ex, "box"))
    # at the face's middle, but a wide cup's rim at least 1 cm below the painted top edge (the
    # box tilts a little on the cup as it lifts)
    top_h = p[2] - ex.table_top_z + ex.task.box_half[2]
    z = min(p[2] - ex.table_top_z, top_h - ex.profile.aperture / 2 - 0.010)
    return side_seal_phases(ex, p[:2], n, d, z, "box")


@register_strategy(
    "WetPaintBox",
    "naive_top_pick",
    ("parallel_jaw", "three_finger", "soft", "suction"),
    "baseline: the ordinary top-down pick (a cup seals on the top face)",
    default=False,
)
def paint_naive(ex: Expert):
    t, p, ax, ay = _paint_box_axes(ex)
    half = t.box_half
    across = ax if half[0] <= half[1] else ay
    if ex.profile.is_suction:
        z = p[2] + half[2] + 2 * t.PAINT_HALF_THICKNESS + ex.profile.grasp_z_offset
    else:
        z = max(p[2], ex.table_top_z + tip_reach(ex) + 0.004)
    R = down_mat(yaw_near(ex, math.atan2(across[1], across[0]), math.pi))
    return top_pick_phases(ex, np.array([p[0], p[1], z]), R, 0.15)


# --- LooseLidJar ----------------------------------------------------------------------------------
@register_strategy(
    "LooseLidJar",
    "straddle_below_lid",
    ("three_finger", "soft"),
    "straddle the jar from above, close the long fingers on its body below the lid, lift",
)
def jar_straddle(ex: Expert):
    t = ex.task
    prof = ex.profile
    p = ex.obj_pos("jar")
    top_h = 2 * t.half_height
    z_hi = top_h - prof.pad_up - 0.008  # the pads (and the finger bodies above them) below the lid
    low = prof.tip_depth + 0.002 if prof.gripper_type == "soft" else tip_reach(ex) + 0.004
    z = max(min(p[2] - ex.table_top_z, z_hi), low)
    R = down_mat(yaw_near(ex, yaw_of_mat(ex.tcp_mat), math.pi))
    grasp = np.array([p[0], p[1], ex.table_top_z + z])
    return [
        *_approach_descend(ex, grasp, R, prof.open_cmd, "jar, fingers open round the lid"),
        Actuate("grasp_body", prof.close_cmd, description="close on the jar's body, below the lid"),
        *_lift_hold(grasp, R, prof.close_cmd, 0.010, "jar"),
    ]


@register_strategy(
    "LooseLidJar",
    "side_pinch_body",
    ("parallel_jaw",),
    "come in from the side with the tcp horizontal, close across the body below the lid, lift",
)
def jar_side_pinch(ex: Expert):
    t = ex.task
    prof = ex.profile
    p = ex.obj_pos("jar")
    approach = _toward_centre_line(ex, "jar")
    R, R_down = side_orientations(ex, approach)
    z = min(max(p[2] - ex.table_top_z, prof.half_y + 0.004), 2 * t.half_height - 0.02)
    grasp = np.array([p[0], p[1], ex.table_top_z + z])
    standoff = grasp - np.r_[approach * (t.radius + 0.06), 0.0]
    return side_pick_phases(
        ex,
        R,
        R_down,
        grasp,
        standoff,
        standoff + np.array([0, 0, 0.10]),
        grasp + np.array([0, 0, 0.15]),
        open_cmd=prof.open_cmd,
        insert_cmd=prof.open_cmd,
        close_cmd=prof.close_cmd,
        lift_speed=0.010,
        turn_rise=0.03,
        turn_max_steps=120,
        lift_max_steps=120,
        labels={"grasp": "grasp_body"},
        descriptions={
            "orient": "pitch the tcp horizontal beside the jar",
            "approach_side": "lower to the jar's middle beside it",
            "insert": "move in so the fingers straddle the body",
            "grasp": "close across the body, below the lid",
            "lift": "lift the jar",
            "hold": "hold the jar still",
        },
    )


@register_strategy(
    "LooseLidJar",
    "side_seal",
    ("suction",),
    "turn the cup horizontal and seal on the jar's side wall, lift",
)
def jar_side_seal(ex: Expert):
    t = ex.task
    p = ex.obj_pos("jar")
    a0 = _toward_centre_line(ex, "jar")
    return side_seal_phases(ex, p[:2], -a0, t.radius, p[2] - ex.table_top_z, "jar")


@register_strategy(
    "LooseLidJar",
    "naive_top_pick",
    ("parallel_jaw", "three_finger", "soft", "suction"),
    "baseline: the ordinary top-down pick at the top (a cup seals on the lid)",
    default=False,
)
def jar_naive(ex: Expert):
    t = ex.task
    p = ex.obj_pos("lid")
    if ex.profile.is_suction:
        z = p[2] + t.lid_half_height + ex.profile.grasp_z_offset
    else:
        z = p[2]
    return top_pick_phases(
        ex, np.array([p[0], p[1], z]), down_mat(yaw_near(ex, yaw_of_mat(ex.tcp_mat), math.pi)), 0.15
    )


# --- PaintBucket ----------------------------------------------------------------------------------
def _bar_plan(ex: Expert):
    t = ex.task
    Rb = ex.obj_mat("bucket")
    bar = Rb[:2, 1] / np.linalg.norm(Rb[:2, 1])  # the grip bar lies along the body's y axis
    p = ex.obj_pos("bucket")
    return t, p, math.atan2(-bar[0], bar[1])  # yaw of the closing axis, across the bar


@register_strategy(
    "PaintBucket",
    "pinch_bail",
    ("parallel_jaw", "three_finger", "soft"),
    "close the fingers across the bail's grip bar from above (soft: tips under it), well above the rim, lift",
)
def bucket_pinch(ex: Expert):
    prof = ex.profile
    t, p, yaw = _bar_plan(ex)
    R = down_mat(yaw_near(ex, yaw, math.pi))
    # soft fingers hold with their curled tips: the tcp goes below the bar so the tips close
    # under it (rigid pads: the tcp on the bar's axis)
    dz = -(t.bar_radius + 0.005) if prof.gripper_type == "soft" else 0.0
    grasp = np.array([p[0], p[1], p[2] + t.bar_z + dz])
    return [
        *_approach_descend(ex, grasp, R, prof.open_cmd, "grip bar, closing axis across it"),
        Actuate("grasp_handle", prof.close_cmd, description="close across the grip bar"),
        *_lift_hold(grasp, R, prof.close_cmd, 0.010, "bucket by its handle"),
    ]


@register_strategy(
    "PaintBucket",
    "hook_bail",
    ("dexterous",),
    "hook the fingers round the bail's grip bar, palm on top, the bucket hanging below, lift",
)
def bucket_hook(ex: Expert):
    prof = ex.profile
    t, p, yaw = _bar_plan(ex)
    # a hook grasp (see wrap_handle): tcp x across the bar, the palm no higher than its
    # power-grasp height above the bar
    R = down_mat(yaw_near(ex, yaw, math.pi))
    dz = min(prof.power_offset[1], 0.0)
    grasp = np.array([p[0], p[1], p[2] + t.bar_z + dz])
    return [
        *_approach_descend(ex, grasp, R, prof.open_cmd, "grip bar, hand open"),
        Actuate("grasp_handle", prof.close_cmd, description="curl the fingers round the grip bar"),
        *_lift_hold(grasp, R, prof.close_cmd, prof.lift_speed, "bucket by its handle"),
    ]


@register_strategy(
    "PaintBucket",
    "naive_top_pick",
    FINGERED_TYPES,
    "baseline: the ordinary top-down pick across the bucket's body",
    default=False,
)
def bucket_naive(ex: Expert):
    t, p, yaw = _bar_plan(ex)
    z = max(p[2] + t.half_height, ex.table_top_z + tip_reach(ex) + 0.004)
    return top_pick_phases(
        ex, np.array([p[0], p[1], z]), down_mat(yaw_near(ex, yaw + math.pi / 2, math.pi)), 0.15
    )


# --- KitchenKnife ---------------------------------------------------------------------------------
def _knife_frame(ex: Expert):
    R = ex.obj_mat("knife")
    u = R[:2, 0] / np.linalg.norm(R[:2, 0])  # along the handle, towards the blade
    v = np.array([-u[1], u[0]])
    return ex.task, ex.obj_pos("knife"), u, v


#: lift speed (m per control step) of a finger grasp on the knife's handle: small jaws hold the
#: handle low down by its upper edge, and a faster lift (0.012) jerks it out of them
KNIFE_LIFT_SPEED = 0.006
#: gap (m) the fingers keep from the blade's root
KNIFE_BLADE_MARGIN = 0.006


@register_strategy(
    "KitchenKnife",
    "pinch_handle_off_blade",
    ("parallel_jaw", "three_finger", "soft"),
    "close the fingers across the handle towards its blade end, a finger's width off the blade, lift",
)
def knife_pinch(ex: Expert):
    prof = ex.profile
    t, p, u, v = _knife_frame(ex)
    com = ex.env.data.xipos[t.objects["knife"].body_id]
    s_com = float(np.dot(com[:2] - p[:2], u))
    s = min(s_com, t.handle_half[0] - prof.finger_half_width - KNIFE_BLADE_MARGIN)
    xy = p[:2] + s * u
    low = prof.tip_depth + 0.002 if prof.gripper_type == "soft" else tip_reach(ex) + 0.004
    z = max(p[2] - ex.table_top_z, low)
    R = down_mat(yaw_near(ex, math.atan2(v[1], v[0]), math.pi))
    grasp = np.array([xy[0], xy[1], ex.table_top_z + z])
    return [
        *_approach_descend(ex, grasp, R, prof.open_cmd, "handle, closing axis across it"),
        Actuate("grasp_handle", prof.close_cmd, description="close across the handle"),
        *_lift_hold(grasp, R, prof.close_cmd, KNIFE_LIFT_SPEED, "knife by its handle"),
    ]


@register_strategy(
    "KitchenKnife",
    "suction_on_handle",
    ("suction",),
    "seal the cup on the handle's top face, a cup radius plus a margin off the blade, lift",
)
def knife_suction(ex: Expert):
    prof = ex.profile
    t, p, u, v = _knife_frame(ex)
    s = min(0.0, t.handle_half[0] - prof.aperture / 2 - 0.012)
    xy = p[:2] + s * u
    z = p[2] - ex.table_top_z + t.handle_half[2] + prof.grasp_z_offset
    R = down_mat(yaw_near(ex, math.atan2(v[1], v[0]), math.pi / 2))
    grasp = np.array([xy[0], xy[1], ex.table_top_z + z])
    return [
        *_approach_descend(ex, grasp, R, -1.0, "handle's top face", speed=0.010),
        Actuate("seal", prof.close_cmd, description="vacuum on"),
        *_lift_hold(grasp, R, prof.close_cmd, 0.012, "knife by its handle"),
    ]


@register_strategy(
    "KitchenKnife",
    "naive_balance_pick",
    ("parallel_jaw", "three_finger", "soft", "suction"),
    "baseline: pick the knife at its balance point (its centre of mass, over the heavy blade)",
    default=False,
)
def knife_naive(ex: Expert):
    t, p, _u, v = _knife_frame(ex)
    xy = ex.env.data.xipos[t.objects["knife"].body_id][:2]
    if ex.profile.is_suction:  # on the blade's top face
        z = p[2] + t.blade_pos[2] + t.blade_half[2] + ex.profile.grasp_z_offset
    else:
        z = max(p[2], ex.table_top_z + tip_reach(ex) + 0.004)
    R = down_mat(yaw_near(ex, math.atan2(v[1], v[0]), math.pi))
    return top_pick_phases(ex, np.array([xy[0], xy[1], z]), R, 0.15)
