"""What every category's scripted experts build on: geometry, gripper profiles and phase recipes.

- geometry and gripper profiles (defined in :mod:`miga_envs.experts.geometry`, importable from
  here): rotations (:func:`down_mat`, :func:`side_mat`, :func:`pinch_mat`, ...), the P-control
  helpers, :class:`GripperProfile` / :func:`gripper_profile` (the gripper measured in the scene
  plus its class's grasp parameters), :func:`command_for_half_gap`, :func:`top_grasp_height`,
  :func:`closing_yaw_for_box`, :func:`ik_check` / :func:`most_reachable`;
- expert-level helpers: :func:`yaw_near` (an equivalent yaw the arm's last joint can reach),
  :func:`tip_reach`, :func:`horizontal_mat` / :func:`side_orientations` (the two-stage wrist turn
  of a horizontal approach);
- phase recipes: :func:`top_pick_phases` (approach, descend, grasp, lift, hold),
  :func:`side_pick_phases` (turn the tcp horizontal, come in from the side, grasp, optionally
  extract, lift, hold), :func:`push_to_edge_side_grasp_phases` (slide a plate over its support's
  edge and pinch the overhang from the side) with :func:`plate_overhang`, and
  :func:`suction_plate_phases` (seal on a plate's top face and lift it slowly).
"""

from __future__ import annotations

import math

import numpy as np

from miga_envs.experts.base import Actuate, Call, Expert, Hold, MoveTo, Phase, resolve
from miga_envs.experts.geometry import (
    APERTURE_COMMANDS,
    DOWN,
    GripperProfile,
    clip_norm,
    closed_extents,
    closing_yaw_for_box,
    command_for_half_gap,
    delta_action,
    down_mat,
    gripper_profile,
    ik_check,
    most_reachable,
    nearest_equivalent_yaw,
    pinch_mat,
    quat_to_mat,
    rot_z,
    rotation_error,
    side_mat,
    tilt_about,
    top_grasp_height,
    wrap_angle,
    yaw_of_mat,
    yaw_of_quat,
)


# --- expert-level helpers ---------------------------------------------------------------------
def yaw_near(ex: Expert, yaw: float, period: float | None = None, margin: float = 0.25) -> float:
    """Among the yaws equivalent to ``yaw`` (``+ k * period``) the one closest to the current tcp
    yaw that the arm's last joint can reach with ``margin`` (rad) to its limits (the tcp points
    down, so a tcp yaw change is a turn of the last joint)."""
    period = ex.profile.yaw_period if period is None else period
    u = ex.env
    now = yaw_of_mat(ex.tcp_mat)
    base = nearest_equivalent_yaw(yaw, now, period)
    arm = u.arm
    axis_z = float(u.data.xaxis[arm.joint_ids[-1]][2])
    if abs(axis_z) < 0.7:
        return base
    q = float(u.data.qpos[arm.qpos_adr[-1]])
    lo, hi = float(arm.joint_range[-1, 0]) + margin, float(arm.joint_range[-1, 1]) - margin
    best, best_key = base, None
    for k in range(-4, 5):
        c = base + k * period
        qn = q + (c - now) / axis_z
        violation = max(0.0, lo - qn, qn - hi)
        key = (violation, abs(c - now))
        if best_key is None or key < best_key:
            best, best_key = c, key
    return best


def tip_reach(ex: Expert) -> float:
    """How far (m) the fingertips reach past the tcp at any point of their closing stroke: the
    gripper's :attr:`~miga_envs.grippers.base.GraspParams.tip_reach` or its open tip depth."""
    return max(ex.profile.tip_reach, ex.profile.tip_depth)


def horizontal_mat(approach_xy, closing_xy) -> np.ndarray:
    """tcp approach axis horizontal along ``approach_xy``, closing axis horizontal too."""
    a = np.array([approach_xy[0], approach_xy[1], 0.0], dtype=float)
    a /= np.linalg.norm(a)
    x = np.array([closing_xy[0], closing_xy[1], 0.0], dtype=float)
    x -= a * np.dot(x, a)
    x /= np.linalg.norm(x)
    y = np.cross(a, x)
    return np.stack([x, y, a], axis=1)


def side_orientations(ex: Expert, approach_xy) -> tuple[np.ndarray, np.ndarray]:
    """tcp orientations for a horizontal approach along ``approach_xy``: the final one (approach
    horizontal, closing axis horizontal across it) and the intermediate one the wrist passes
    through (pointing down with the closing axis already there; the tcp then pitches up about
    it). Of the closing axis' two directions, the one the last joint reaches with less travel."""
    a = np.asarray(approach_xy, dtype=float)[:2]
    a = a / np.linalg.norm(a)
    yaw_c = yaw_near(ex, math.atan2(a[0], -a[1]), math.pi)
    closing = np.array([math.cos(yaw_c), math.sin(yaw_c)])
    return horizontal_mat(a, closing), down_mat(yaw_c)


# --- recipes: phase lists that many strategies share ----------------------------------------------
def approach_descend_phases(
    above,
    grasp,
    mat,
    grip: float,
    *,
    approach_description: str,
    descend_description: str,
    jitter: float = 0.003,
    approach_tol: float = 0.005,
    approach_steps: int = 120,
    descend_speed: float = 0.012,
    descend_tol: float = 0.003,
    settle: int = 2,
) -> list[Phase]:
    """approach (a free move to ``above``) -> descend (onto ``grasp``, the ``reach`` move that
    ``missed_grasp`` stops short), the gripper held at ``grip`` (pre-shaped or open) throughout.
    Positions may be arrays or callables of the expert."""
    return [
        MoveTo(
            "approach",
            above,
            mat,
            grip=grip,
            free=True,
            jitter=jitter,
            tol=approach_tol,
            max_steps=approach_steps,
            description=approach_description,
        ),
        MoveTo(
            "descend",
            grasp,
            mat,
            grip=grip,
            speed=descend_speed,
            tol=descend_tol,
            settle=settle,
            max_steps=80,
            role="reach",
            description=descend_description,
        ),
    ]


def lift_hold_phases(
    lift_to,
    mat,
    grip: float,
    speed: float,
    *,
    lift_description: str,
    hold_description: str,
    label: str = "lift",
    max_steps: int = 80,
) -> list[Phase]:
    """lift (to ``lift_to``, the ``lift`` move where ``early_release`` acts) -> hold (14 steps at
    the same grip): how every grasp ends."""
    return [
        MoveTo(
            label,
            lift_to,
            mat,
            grip=grip,
            speed=speed,
            tol=0.005,
            max_steps=max_steps,
            role="lift",
            description=lift_description,
        ),
        Hold("hold", 14, grip=grip, description=hold_description),
    ]


def top_pick_phases(
    ex: Expert,
    grasp_pos,
    mat: np.ndarray,
    lift: float,
    *,
    hold_steps: int = 12,
    approach_height: float = 0.10,
    descend_speed: float = 0.015,
    lift_speed: float | None = None,
    jitter: float = 0.004,
    labels: dict[str, str] | None = None,
    close_cmd: float | None = None,
    stall: int = 3,
) -> list[Phase]:
    """approach (above the grasp pose) -> descend -> grasp (close / vacuum on) -> lift -> hold.

    ``grasp_pos`` is the tcp grasp position (array or callable), ``mat`` the tcp orientation,
    ``lift`` how far to rise (m) above the grasp pose. ``labels`` renames sub-steps.
    """
    lab = {"approach": "approach", "descend": "descend", "grasp": "grasp", "lift": "lift", "hold": "hold"}
    lab.update(labels or {})
    close = ex.profile.close_cmd if close_cmd is None else close_cmd
    opened = ex.profile.open_cmd

    def above(e: Expert):
        return resolve(grasp_pos, e) + np.array([0.0, 0.0, approach_height])

    def lifted(e: Expert):
        g = e.memory.get("grasp_tcp", e.tcp_pos)
        return g + np.array([0.0, 0.0, lift])

    return [
        MoveTo(
            lab["approach"],
            above,
            mat,
            grip=opened,
            free=True,
            jitter=jitter,
            tol=0.006,
            max_steps=120,
            description="move above the grasp pose, gripper open",
        ),
        MoveTo(
            lab["descend"],
            grasp_pos,
            mat,
            grip=opened,
            speed=descend_speed,
            tol=0.003,
            settle=2,
            max_steps=80,
            role="reach",
            stall=stall,
            description="lower the gripper onto the grasp pose",
        ),
        Call("remember_grasp", lambda e: e.memory.__setitem__("grasp_tcp", e.tcp_pos)),
        Actuate(lab["grasp"], close, description="close the gripper (suction: vacuum on) and wait"),
        MoveTo(
            lab["lift"],
            lifted,
            mat,
            grip=close,
            speed=lift_speed or ex.profile.lift_speed,
            tol=0.005,
            max_steps=80,
            role="lift",
            description="lift the object straight up",
        ),
        Hold(lab["hold"], hold_steps, grip=close, description="hold the object still above the table"),
    ]


def side_pick_phases(
    ex: Expert,
    R: np.ndarray,
    R_down: np.ndarray,
    grasp: np.ndarray,
    standoff: np.ndarray,
    high: np.ndarray,
    lift_to: np.ndarray,
    *,
    open_cmd: float,
    insert_cmd: float,
    close_cmd: float,
    lift_speed: float,
    turn_rise: float,
    turn_max_steps: int,
    insert_speed: float = 0.01,
    insert_tol: float = 0.003,
    insert_settle: int = 2,
    extract_to: np.ndarray | None = None,
    lift_max_steps: int = 80,
    hold_steps: int = 14,
    labels: dict[str, str] | None = None,
    descriptions: dict[str, str] | None = None,
) -> list[Phase]:
    """A horizontal grasp from the side: turn the wrist (``R_down``: pointing down with the
    closing axis already horizontal, ``turn_rise`` above ``high``), pitch the tcp horizontal
    (``R``) at ``high``, lower to ``standoff``, move in to ``grasp`` (gripper at ``insert_cmd``:
    open, pre-shaped, or a cup's vacuum already on), close (or wait for the seal), optionally
    extract (draw the object straight out to ``extract_to``), lift to ``lift_to`` and hold.

    :func:`side_orientations` gives ``R`` and ``R_down``. ``labels`` renames the sub-steps
    (``orient``, ``approach_side``, ``insert``, ``grasp``, ``extract``, ``lift``, ``hold``) and
    ``descriptions`` replaces their descriptions (the same keys; ``turn`` for the first
    ``orient``).
    """
    lab = {
        "orient": "orient",
        "approach_side": "approach_side",
        "insert": "insert",
        "grasp": "grasp",
        "extract": "draw_out",
        "lift": "lift",
        "hold": "hold",
    }
    lab.update(labels or {})
    desc = {
        "turn": "turn the closing axis horizontal, across the approach",
        "orient": "turn the tcp horizontal beside the object",
        "approach_side": "lower to the grasp height beside the object",
        "insert": "move in so the fingers straddle the object",
        "grasp": "close across the object",
        "extract": "draw the object straight out",
        "lift": "lift the object clear of the table",
        "hold": "hold the object still",
    }
    desc.update(descriptions or {})
    phases: list[Phase] = [
        MoveTo(
            lab["orient"],
            high + np.array([0, 0, turn_rise]),
            R_down,
            grip=open_cmd,
            free=True,
            tol=0.01,
            rot_tol=0.06,
            max_steps=60,
            description=desc["turn"],
        ),
        MoveTo(
            lab["orient"],
            high,
            R,
            grip=open_cmd,
            free=True,
            jitter=0.002,
            tol=0.008,
            rot_tol=0.05,
            max_steps=turn_max_steps,
            description=desc["orient"],
        ),
        MoveTo(
            lab["approach_side"],
            standoff,
            R,
            grip=open_cmd,
            speed=0.02,
            tol=0.004,
            max_steps=60,
            description=desc["approach_side"],
        ),
        MoveTo(
            lab["insert"],
            grasp,
            R,
            grip=insert_cmd,
            speed=insert_speed,
            tol=insert_tol,
            settle=insert_settle,
            max_steps=80,
            role="reach",
            description=desc["insert"],
        ),
        Actuate(lab["grasp"], close_cmd, description=desc["grasp"]),
    ]
    if extract_to is not None:
        phases.append(
            MoveTo(
                lab["extract"],
                extract_to,
                R,
                grip=close_cmd,
                speed=0.01,
                tol=0.005,
                max_steps=80,
                description=desc["extract"],
            )
        )
    phases += [
        MoveTo(
            lab["lift"],
            lift_to,
            R,
            grip=close_cmd,
            speed=lift_speed,
            tol=0.005,
            max_steps=lift_max_steps,
            role="lift",
            description=desc["lift"],
        ),
        Hold(lab["hold"], hold_steps, grip=close_cmd, description=desc["hold"]),
    ]
    return phases


# --- push to the edge, then a side grasp (thin plates) --------------------------------------------
#: overhang (m) the push leaves for the side grasp
CASE_OVERHANG = 0.045
#: push advance per control step (m): slow, so the light plate is never kicked
PUSH_STEP = 0.004
#: lift speed (m per control step) for the edge-held plate
CASE_LIFT_STEP = 0.008
#: fingertips stop this far (m) outside the support's edge, open or closed (the 2F-85 pads
#: sweep forward as they close)
SIDE_CLEARANCE = 0.006


def plate_overhang(ex: Expert, obj: str) -> float:
    """How far a plate's near edge reaches past the support's edge (m), at its centre line.

    The task provides ``half_size``, ``edge_side`` (+1 / -1: which long edge, along y) and
    ``stand_edge_y()``.
    """
    t = ex.task
    p = ex.obj_pos(obj)
    yaw = yaw_of_quat(ex.obj_quat(obj))
    s = t.edge_side
    reach = abs(float(t.half_size[1]) / max(math.cos(yaw), 0.5))
    return float(s * (p[1] + s * reach - t.stand_edge_y()))


def push_to_edge_side_grasp_phases(
    ex: Expert,
    obj: str,
    surface_z: float,
    lift: float = 0.14,
    overhang: float = CASE_OVERHANG,
    push_label: str = "push_to_edge",
    noun: str = "plate",
    push: bool = True,
    hold: bool = True,
) -> list:
    """Slide a flat plate lying on a surface over the surface's edge (along y, toward the task's
    ``edge_side``) with the closed gripper, then pinch the overhang from the side with the
    closing axis vertical and lift it. The task provides ``half_size``, ``edge_side`` and
    ``stand_edge_y()`` (the edge the fingers must stay outside of); ``surface_z`` is the height
    of the surface the plate lies on. ``push=False``: the plate already overhangs (no push);
    ``hold=False``: end after the lift (the caller continues)."""
    t = ex.task
    p = ex.obj_pos(obj)
    yaw = yaw_of_quat(ex.obj_quat(obj))
    half = np.asarray(t.half_size, dtype=float)
    pr = ex.profile
    s = t.edge_side
    top = surface_z
    edge = t.stand_edge_y()
    ext_y = abs(half[0] * math.sin(yaw)) + abs(half[1] * math.cos(yaw))
    R_push = down_mat(0.0)
    # push with the closed gripper (a compact block; a hand in PUSH_OPEN: open), its lowest
    # point just above the surface
    push_grip = pr.open_cmd if pr.push_open else pr.close_cmd
    low = pr.open_low if pr.push_open else pr.closed_tip_depth
    z_push = top + low + 0.004
    y_start = p[1] - s * (ext_y + (pr.half_y if pr.push_open else pr.closed_half_y) + 0.012)
    gx = float(p[0])
    z_grasp = top + half[2]
    y_grasp = edge + s * (pr.reach_depth + SIDE_CLEARANCE)
    cands = [pinch_mat(side_mat((0.0, -s), closing_up=up), pr.opposition_axis) for up in (True, False)]
    R_side = cands[most_reachable(ex.env, (gx, y_grasp, z_grasp), cands)]
    y_out = pr.reach_depth + 0.06
    clear_z = top + 0.13

    def push_target(e: Expert) -> np.ndarray:
        # P-control on the plate: the pusher advances by what the overhang still lacks
        need = max(overhang - plate_overhang(e, obj), 0.0)
        return np.array([gx, e.tcp_pos[1] + s * min(need + 0.002, PUSH_STEP), z_push])

    def gx_now(e: Expert) -> float:
        return float(e.obj_pos(obj)[0])

    pushing = [
        MoveTo(
            "approach",
            (gx, y_start, top + 0.08),
            R_push,
            grip=push_grip,
            free=True,
            jitter=0.004,
            tol=0.006,
            description=f"move above the far side of the {noun}, closing the gripper into a pusher",
        ),
        Actuate(
            "close_pusher",
            push_grip,
            steps=pr.close_steps,
            description="finish closing the gripper into a compact pusher",
        ),
        MoveTo(
            "lower",
            (gx, y_start, z_push),
            R_push,
            grip=push_grip,
            speed=0.015,
            tol=0.003,
            stall=3,
            description=f"lower the closed fingers beside the {noun}'s far edge, just above its support",
        ),
        MoveTo(
            push_label,
            push_target,
            R_push,
            grip=push_grip,
            speed=PUSH_STEP,
            tol=0.002,
            track=True,
            max_steps=90,
            until=lambda e: plate_overhang(e, obj) >= overhang - 0.002,
            description=f"slide the {noun} over the edge until it overhangs",
        ),
        MoveTo(
            "back_off",
            lambda e: e.tcp_pos - [0, s * 0.012, 0],
            R_push,
            grip=push_grip,
            speed=0.004,
            tol=0.002,
            max_steps=10,
            description=f"back the fingers off the {noun}'s edge",
        ),
        MoveTo(
            "retreat",
            lambda e: (*e.tcp_pos[:2], clear_z),
            R_push,
            grip=push_grip,
            speed=0.02,
            tol=0.006,
            description=f"lift the gripper clear of the {noun}",
        ),
    ]
    grasping = [
        MoveTo(
            "reorient",
            lambda e: (gx_now(e), edge + s * y_out, clear_z),
            R_side,
            grip=pr.open_cmd,
            free=True,
            tol=0.008,
            rot_tol=0.05,
            max_steps=50,
            jitter=0.0 if push else 0.004,
            description="move out past the edge and turn the closing axis vertical, opening",
        ),
        MoveTo(
            "pregrasp",
            lambda e: (gx_now(e), edge + s * y_out, z_grasp),
            R_side,
            grip=pr.open_cmd,
            speed=0.02,
            tol=0.004,
            max_steps=40,
            description="lower the open fingers to the height of the overhang",
        ),
        MoveTo(
            "approach_side",
            lambda e: (gx_now(e), y_grasp, z_grasp),
            R_side,
            grip=pr.open_cmd,
            speed=0.01,
            tol=0.003,
            settle=2,
            role="reach",
            description="slide the fingers over and under the overhang",
        ),
        Call("remember_grasp", lambda e: e.memory.__setitem__("grasp_tcp", e.tcp_pos)),
        Actuate("grasp", pr.close_cmd, description="pinch the overhang between the fingers"),
        MoveTo(
            "lift",
            lambda e: e.memory["grasp_tcp"] + [0, 0, lift],
            R_side,
            grip=pr.close_cmd,
            speed=min(pr.lift_speed, CASE_LIFT_STEP),
            tol=0.005,
            role="lift",
            description=f"lift the {noun} straight up",
        ),
    ]
    if hold:
        grasping.append(Hold("hold", 14, grip=pr.close_cmd, description=f"hold the {noun} still"))
    return [*(pushing if push else []), *grasping]


def suction_plate_phases(ex: Expert, obj: str, support_z: float, lift: float = 0.14) -> list:
    """Seal on the top face of a box-shaped object at its centre and lift it (slowly)."""
    p = ex.obj_pos(obj)
    half = np.asarray(ex.task.half_size, dtype=float)
    z = top_grasp_height(ex.profile, p[2], p[2] + half[2], support_z)
    return top_pick_phases(
        ex,
        np.array([p[0], p[1], z]),
        down_mat(yaw_of_mat(ex.tcp_mat)),
        lift=lift,
        approach_height=0.08,
        labels={"grasp": "seal"},
        lift_speed=CASE_LIFT_STEP,
    )


def fixed_jaw_shift(profile: GripperProfile, half_width: float, margin: float = 0.003) -> float:
    """How far (m, along tcp x) to move a top-down grasp's tcp off the object's centre so that a
    gripper with one fixed jaw (:attr:`~miga_envs.grippers.base.GraspParams.fixed_pad_offset`)
    lands its fixed pad ``margin`` outside the object's face, ``half_width`` from the centre: the
    rotating jaw then closes the object onto the fixed pad without shoving it sideways. 0 for a
    gripper whose fingers close symmetrically on the tcp."""
    f = profile.grasp.fixed_pad_offset
    if f is None:
        return 0.0
    return math.copysign(half_width + margin, f) - f


__all__ = [
    "APERTURE_COMMANDS",
    "CASE_LIFT_STEP",
    "CASE_OVERHANG",
    "DOWN",
    "PUSH_STEP",
    "SIDE_CLEARANCE",
    "GripperProfile",
    "clip_norm",
    "closed_extents",
    "closing_yaw_for_box",
    "command_for_half_gap",
    "delta_action",
    "down_mat",
    "fixed_jaw_shift",
    "gripper_profile",
    "horizontal_mat",
    "ik_check",
    "most_reachable",
    "nearest_equivalent_yaw",
    "pinch_mat",
    "plate_overhang",
    "push_to_edge_side_grasp_phases",
    "quat_to_mat",
    "rot_z",
    "rotation_error",
    "side_mat",
    "side_orientations",
    "side_pick_phases",
    "suction_plate_phases",
    "tilt_about",
    "tip_reach",
    "top_grasp_height",
    "top_pick_phases",
    "wrap_angle",
    "yaw_near",
    "yaw_of_mat",
    "yaw_of_quat",
]
