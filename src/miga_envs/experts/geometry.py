"""Geometry and gripper profiles shared by every scripted expert (no phases: see
:mod:`miga_envs.experts.primitives` for the recipes built on them).

- rotations: :func:`down_mat` (tcp pointing down, closing axis at a yaw), :func:`side_mat`
  (tcp pointing horizontally, closing axis vertical), :func:`yaw_of_quat`,
  :func:`nearest_equivalent_yaw` (pick among symmetric yaws the one closest to the current one);
- :func:`clip_norm` and :func:`rotation_error` for the P-controller of :class:`~.base.MoveTo`;
- :class:`GripperProfile`: what a strategy needs to know about the gripper in the env, measured
  from the compiled scene (how far the fingers reach past the tcp, the gripper's extents around
  the tcp, how long closing takes, the close / open commands, the grasp aperture) plus the
  gripper class's grasp parameters (:class:`~miga_envs.grippers.base.GraspParams`: aperture
  table, pad offsets, finger widths, stiffness, ...; a missing one is a
  :class:`~miga_envs.grippers.base.GripperError` naming the gripper and the value), and
  :func:`gripper_profile` to build it; :func:`command_for_half_gap` (the pre-shape command for a
  pad half gap);
- grasp pose helpers: :func:`top_grasp_height` (tcp height for a top-down grasp of an object,
  kept above the support surface), :func:`closing_yaw_for_box` (closing axis across the box side
  that fits the aperture).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass, field

import mujoco
import numpy as np

from miga_envs.control import MAX_DPOS, MAX_DROT, mat_to_axis_angle
from miga_envs.grippers.base import GraspParams, GripperError, PushConfig
from miga_taxonomy import default_taxonomy

#: tcp orientation of the home posture: gripper x -> world +x, approach z -> world -z
DOWN = np.diag([1.0, -1.0, -1.0])


# --- rotations ----------------------------------------------------------------------------------
def rot_z(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def down_mat(yaw: float = 0.0) -> np.ndarray:
    """tcp approach axis pointing down (world -z), closing axis (tcp x) at ``yaw`` in the table plane."""
    return rot_z(yaw) @ DOWN


def side_mat(approach_xy, closing_up: bool = True) -> np.ndarray:
    """tcp approach axis horizontal along ``approach_xy`` (need not be unit), closing axis (tcp x)
    vertical (up when ``closing_up``): fingers above and below a thin plate, for a side grasp."""
    a = np.array([approach_xy[0], approach_xy[1], 0.0], dtype=float)
    a /= np.linalg.norm(a)
    x = np.array([0.0, 0.0, 1.0 if closing_up else -1.0])
    y = np.cross(a, x)
    return np.stack([x, y, a], axis=1)


def pinch_mat(mat: np.ndarray, opposition_axis: str = "x") -> np.ndarray:
    """``mat`` (whose x axis is the desired pinch direction) turned about its approach axis so
    that the gripper's opposition axis lies where x was (a no-op for ``"x"``)."""
    if opposition_axis == "x":
        return mat
    x, y, z = mat[:, 0], mat[:, 1], mat[:, 2]
    return np.stack([-y, x, z], axis=1)  # new y = old x


def tilt_about(mat: np.ndarray, axis_world, angle: float) -> np.ndarray:
    """``mat`` turned by ``angle`` (rad) about a world axis."""
    k = np.asarray(axis_world, dtype=float)
    k = k / np.linalg.norm(k)
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    R = np.eye(3) + math.sin(angle) * K + (1 - math.cos(angle)) * (K @ K)
    return R @ mat


def quat_to_mat(quat) -> np.ndarray:
    m = np.zeros(9)
    mujoco.mju_quat2Mat(m, np.asarray(quat, dtype=float))
    return m.reshape(3, 3)


def yaw_of_quat(quat) -> float:
    """Yaw (rad) of the body x axis projected on the table plane."""
    R = quat_to_mat(quat)
    return math.atan2(R[1, 0], R[0, 0])


def yaw_of_mat(mat: np.ndarray) -> float:
    return math.atan2(mat[1, 0], mat[0, 0])


def wrap_angle(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


def nearest_equivalent_yaw(yaw: float, reference: float, period: float = math.pi) -> float:
    """Among ``yaw + k * period`` the one closest to ``reference`` (a gripper symmetric under a
    turn by ``period`` reaches the closest one with the least wrist motion)."""
    k = round((reference - yaw) / period)
    return yaw + k * period


# --- P-control helpers --------------------------------------------------------------------------
def clip_norm(v: np.ndarray, limit: float) -> np.ndarray:
    """``v`` scaled down to norm ``limit`` (keeps its direction: straight-line motion)."""
    n = float(np.linalg.norm(v))
    return v if n <= limit or n == 0.0 else v * (limit / n)


def rotation_error(target: np.ndarray, current: np.ndarray) -> np.ndarray:
    """World-frame axis-angle that turns ``current`` into ``target``."""
    return mat_to_axis_angle(target @ current.T)


def delta_action(
    pos_err: np.ndarray,
    rot_err: np.ndarray,
    grip: float,
    speed: float = MAX_DPOS,
    rot_speed: float = MAX_DROT,
) -> np.ndarray:
    """A 7-D action within the env's bounds: clipped position / rotation deltas and the grip."""
    dp = clip_norm(np.asarray(pos_err, dtype=float), min(speed, MAX_DPOS))
    dr = clip_norm(np.asarray(rot_err, dtype=float), min(rot_speed, MAX_DROT))
    a = np.concatenate([dp, dr, [float(np.clip(grip, -1.0, 1.0))]])
    return np.clip(
        a, -np.r_[[MAX_DPOS] * 3, [MAX_DROT] * 3, 1.0], np.r_[[MAX_DPOS] * 3, [MAX_DROT] * 3, 1.0]
    ).astype(np.float32)


#: gripper commands of the aperture tables (:attr:`GraspParams.aperture_half_gaps`)
APERTURE_COMMANDS = np.linspace(-1.0, 1.0, 11)


# --- gripper profiles ---------------------------------------------------------------------------
@dataclass(frozen=True)
class GripperProfile:
    """What a strategy needs to know about the env's gripper (measured in the compiled scene).

    Lengths in metres, in the tcp frame (z = approach axis, x = closing axis).
    """

    instance: str
    gripper_type: str
    #: suction cup (tcp at the cup face, "close" = vacuum on)
    is_suction: bool
    #: gripper commands for open / release and close / vacuum on
    open_cmd: float
    close_cmd: float
    #: control steps to wait after switching the command (closing, sealing, opening)
    close_steps: int
    open_steps: int
    #: how far the gripper geometry reaches past the tcp along the approach axis (fingertips)
    tip_depth: float
    #: how far it reaches behind the tcp (towards the flange)
    back_extent: float
    #: half extents of the gripper across the approach axis (x: closing axis, y: the other)
    half_x: float
    half_y: float
    #: largest opening of the fingers (suction: cup diameter), from the taxonomy
    aperture: float
    #: tcp offset (world up) from the grasp target for a top-down grasp (suction presses in)
    grasp_z_offset: float
    #: symmetry of the gripper about its approach axis (rad): pi for two fingers, 2 pi otherwise
    yaw_period: float
    #: lift speed (m per control step) the grasp holds through (compliant / weak grippers: slower)
    lift_speed: float = 0.02
    #: the gripper class's grasp parameters; read them with :meth:`need` or the properties below
    grasp: GraspParams = field(default_factory=GraspParams)
    #: the same extents with the gripper fully closed in free air (fingers sweep: the 2F-85's
    #: pads move forward as they close, the 3F's and the soft fingers' tips pull back)
    closed_tip_depth: float = 0.0
    closed_half_x: float = 0.0
    closed_half_y: float = 0.0
    #: the tcp axis ("x" or "y") along which the gripper pinches (:attr:`GraspParams.opposition_axis`)
    opposition_axis: str = "x"
    #: push with the open gripper (:attr:`GraspParams.push_open`)
    push_open: bool = False
    #: the lowest point of the open gripper along the approach axis, past the tcp (may be < 0:
    #: all of the Shadow hand is behind its tcp)
    open_low: float = 0.0

    @property
    def reach_depth(self) -> float:
        """How far past the tcp the gripper reaches, open or closed (the worst case)."""
        return max(self.tip_depth, self.closed_tip_depth)

    @property
    def fingered(self) -> bool:
        return not self.is_suction

    def need(self, name: str):
        """Grasp parameter ``name`` of the gripper (:class:`GraspParams`); a gripper that does not
        set it is a :class:`GripperError` naming the gripper and the value."""
        if name not in GraspParams.__dataclass_fields__:
            raise AttributeError(
                f"no grasp parameter {name!r}; known: {', '.join(GraspParams.__dataclass_fields__)}"
            )
        value = getattr(self.grasp, name)
        if value is None:
            raise GripperError(
                f"gripper {self.instance!r} has no grasp parameter {name!r}, which the expert needs: "
                f"set `grasp = GraspParams(..., {name}=...)` on its gripper class"
            )
        return value

    @property
    def aperture_half_gaps(self) -> tuple[float, ...]:
        return self.need("aperture_half_gaps")

    @property
    def tip_reach(self) -> float:
        return self.need("tip_reach")

    @property
    def body_gap(self) -> float:
        return self.need("body_gap")

    @property
    def pad_up(self) -> float:
        return self.need("pad_up")

    @property
    def finger_half_width(self) -> float:
        return self.need("finger_half_width")

    @property
    def grip_stiffness(self) -> float:
        return self.need("grip_stiffness")

    @property
    def gentle_force(self) -> float:
        return self.need("gentle_force")

    @property
    def push(self) -> PushConfig:
        return self.need("push")

    @property
    def power_offset(self) -> tuple[float, float]:
        """Offset of a power grasp from the object's centre (along tcp x, up)."""
        return self.need("power_offset")


def gripper_profile(env) -> GripperProfile:
    """The :class:`GripperProfile` of ``env``'s gripper (``env`` is a :class:`MigaEnv`)."""
    u = env.unwrapped
    g = u.gripper
    inst = default_taxonomy().instance(u.gripper_name)
    kp = np.asarray(u.scene.gripper_keypoints, dtype=float)
    if len(kp) == 0:
        kp = np.zeros((1, 3))
    dt = 1.0 / float(u.control_freq)
    act = float(g.actuation_time)
    is_suction = inst.type == "suction"
    close_steps = max(2, math.ceil(act / dt) + (1 if is_suction else 2))
    period = math.pi if inst.type in ("parallel_jaw", "soft", "suction") else 2 * math.pi
    grasp = g.grasp
    profile = GripperProfile(
        instance=inst.name,
        gripper_type=inst.type,
        is_suction=is_suction,
        open_cmd=-1.0,
        close_cmd=1.0,
        close_steps=close_steps,
        open_steps=max(2, math.ceil(0.5 * act / dt) + 1),
        tip_depth=float(max(kp[:, 2].max(), 0.0)),
        back_extent=float(max(-kp[:, 2].min(), 0.0)),
        half_x=float(np.abs(kp[:, 0]).max()),
        half_y=float(np.abs(kp[:, 1]).max()),
        aperture=float(inst.max_aperture_m),
        grasp_z_offset=float(g.grasp_z_offset),
        yaw_period=period,
        grasp=grasp,
        opposition_axis=grasp.opposition_axis,
        push_open=grasp.push_open,
        open_low=float(kp[:, 2].max()),
        **closed_extents(u.gripper_name),
    )
    # every strategy lifts: a gripper without a lift speed cannot run any
    return dataclasses.replace(profile, lift_speed=float(profile.need("lift_speed")))


@functools.cache
def closed_extents(instance: str) -> dict[str, float]:
    """Extents (tcp frame) of gripper ``instance`` closed in free air: the gripper model alone,
    no gravity, closed for 1.5 s (cached per instance; a few milliseconds)."""
    from miga_envs.grippers import make_gripper

    g = make_gripper(instance)
    spec = g.build_spec()
    spec.option.gravity = [0.0, 0.0, 0.0]
    m = spec.compile()
    g.bind(m, "")
    d = mujoco.MjData(m)
    d.ctrl[g.actuator_ids] = g.format_action(1.0)
    for _ in range(int(1.5 / m.opt.timestep)):
        mujoco.mj_step(m, d)
    mujoco.mj_kinematics(m, d)
    Rt, pt = d.site_xmat[g.tcp_site_id].reshape(3, 3), d.site_xpos[g.tcp_site_id]
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float)
    pts = []
    for gi in range(m.ngeom):
        if m.geom_contype[gi] == 0 and m.geom_conaffinity[gi] == 0:
            continue
        c, h = m.geom_aabb[gi, :3], m.geom_aabb[gi, 3:]
        w = (corners * h + c) @ d.geom_xmat[gi].reshape(3, 3).T + d.geom_xpos[gi]
        pts.append((w - pt) @ Rt)
    k = np.concatenate(pts) if pts else np.zeros((1, 3))
    return {
        "closed_tip_depth": float(max(k[:, 2].max(), 0.0)),
        "closed_half_x": float(np.abs(k[:, 0]).max()),
        "closed_half_y": float(np.abs(k[:, 1]).max()),
    }


def command_for_half_gap(profile: GripperProfile, half_gap: float) -> float:
    """Gripper command whose free-air pad half gap is ``half_gap`` (clipped to [-1, 1]), from the
    gripper's aperture table; a gripper without a measured table (``()``) opens fully (-1)."""
    table = np.asarray(profile.aperture_half_gaps, dtype=float)
    if len(table) == 0:
        return -1.0
    # the table decreases with the command: interpolate on the reversed arrays
    return float(np.clip(np.interp(half_gap, table[::-1], APERTURE_COMMANDS[::-1]), -1.0, 1.0))


# --- grasp pose helpers -------------------------------------------------------------------------
def top_grasp_height(
    profile: GripperProfile,
    center_z: float,
    top_z: float,
    support_z: float,
    depth: float | None = None,
    clearance: float = 0.004,
) -> float:
    """tcp height for a top-down grasp.

    Suction: the top face plus the gripper's press-in offset. Fingers: ``depth`` below the top face
    (default: the object's centre height), but never so low that the fingertips touch the support
    surface at ``support_z`` (they stay ``clearance`` above it).
    """
    if profile.is_suction:
        return top_z + profile.grasp_z_offset
    z = center_z if depth is None else top_z - depth
    return max(z, support_z + profile.tip_depth + clearance)


def closing_yaw_for_box(
    box_yaw: float, half_size, reference_yaw: float, period: float = math.pi
) -> tuple[float, float]:
    """Yaw of the closing axis for a top-down grasp of a box (body yaw ``box_yaw``, half sizes
    x, y): across the box's narrower horizontal side, the symmetric choice closest to
    ``reference_yaw``; returned with that side's full width."""
    hx, hy = float(half_size[0]), float(half_size[1])
    yaw, width = (box_yaw, 2 * hx) if hx <= hy else (box_yaw + math.pi / 2, 2 * hy)
    return nearest_equivalent_yaw(yaw, reference_yaw, period), width


# --- reachability -------------------------------------------------------------------------------
def ik_check(env, pos, mat, q_start=None, iterations: int = 60) -> tuple[float, float, float]:
    """Solve the arm's IK for a static tcp pose (scratch data: the simulation is untouched).

    Returns (position error m, rotation error rad, smallest distance of a joint to its limit,
    rad). A pose beyond the joint limits shows up as a rotation / position error.
    """
    u = env.unwrapped
    ctrl = u.controller
    q0 = u.data.qpos[u.arm.qpos_adr].copy() if q_start is None else np.asarray(q_start, dtype=float)
    # the controller drives its own site: the tcp, or the blind mode's flange-frame control point
    cpos, cmat = u.control_target(pos, mat)
    q, perr = ctrl.solve_home(u.data, cpos, cmat, q0, iterations=iterations)
    sd = ctrl.scratch
    R = sd.site_xmat[ctrl.site_id].reshape(3, 3)
    rerr = float(np.linalg.norm(rotation_error(cmat, R)))
    margin = float(np.min(np.minimum(q - ctrl.lo, ctrl.hi - q)))
    return float(perr), rerr, margin


def most_reachable(env, pos, mats, q_start=None) -> int:
    """Index of the orientation in ``mats`` the arm reaches best at ``pos`` (smallest IK error,
    then the largest joint-limit margin)."""
    scores = []
    for m in mats:
        perr, rerr, margin = ik_check(env, pos, m, q_start)
        scores.append((round(perr + 0.1 * rerr, 3), -margin))
    return int(min(range(len(mats)), key=lambda i: scores[i]))
