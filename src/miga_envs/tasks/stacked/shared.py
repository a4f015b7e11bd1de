"""What several ``stacked`` tasks share: scene parts, constants and expert phase recipes."""

from __future__ import annotations

import math

import mujoco
import numpy as np

from miga_envs.experts.base import Expert
from miga_envs.experts.primitives import (
    closing_yaw_for_box,
    down_mat,
    fixed_jaw_shift,
    most_reachable,
    pinch_mat,
    top_grasp_height,
    top_pick_phases,
    yaw_of_mat,
    yaw_of_quat,
)
from miga_envs.tasks.base import LiftHoldTask, SceneLayout
from miga_envs.tasks.helpers import add_free_geom, add_stand, tilt_angle

#: a box below the target may drift this far (m) / tilt this much (deg) and still "stay put"
STAY_DIST = 0.015
STAY_TILT = 10.0


class _StaysPut:
    """Helper: the listed objects stay within :data:`STAY_DIST` / :data:`STAY_TILT` of their rest."""

    def stays_put(self, data: mujoco.MjData, names) -> bool:
        for n in names:
            o = self.objects[n]
            if np.linalg.norm(o.pos(data) - o.rest_pos) > STAY_DIST:
                return False
            if math.degrees(tilt_angle(o.quat(data))) > STAY_TILT:
                return False
        return True


class StackOnStand(_StaysPut, LiftHoldTask):
    """A target on two lower pieces (``lower0``, ``lower1``) on a low stand, slid over the stack's
    edge by fingers and sealed on by a cup (StackedBooks, StackedPlates). A subclass builds the
    pieces with :meth:`add_stand_and_lower` and sets :attr:`support_edge` (the stack's outer
    edges, y) at reset; the constraint ``rest_stays_put`` holds while neither lower piece moves."""

    success_height = 0.10
    max_episode_steps = 300
    home_tcp = (0.45, 0.0, 0.38)
    STAND_CENTER = (0.46, 0.0)
    #: narrower (y) than the pieces: the fingers reach below the stack's edge without meeting it
    STAND_HALF = (0.12, 0.06)
    STAND_HEIGHT = 0.10
    LOWER = ("lower0", "lower1")

    def add_stand_and_lower(
        self, spec: mujoco.MjSpec, layout: SceneLayout, geom_type, size, half_height: float, mass: float, rgba
    ) -> float:
        """The stand and the two lower pieces stacked on it (``rgba(i)`` colours piece i); sets
        and returns :attr:`support_top_z`, the top of the stack."""
        self.stand_top_z = add_stand(
            spec, layout.table_top_z, self.STAND_CENTER, self.STAND_HALF, self.STAND_HEIGHT
        )
        z = self.stand_top_z
        for i, name in enumerate(self.LOWER):
            add_free_geom(
                self,
                spec,
                name,
                geom_type,
                size,
                mass,
                (*self.STAND_CENTER, z + half_height),
                rgba=rgba(i),
                friction=(0.9, 0.005, 0.0001),
            )
            z += 2 * half_height
        self.support_top_z = z
        return z

    def stand_edge_y(self, side: float | None = None) -> float:
        """y of the lower pieces' outer edge on ``side`` (the edge the target is slid over), at the
        episode's start (see :attr:`support_edge`)."""
        s = self.edge_side if side is None else side
        return self.support_edge[1 if s > 0 else 0]

    def constraint_parts(self, model: mujoco.MjModel, data: mujoco.MjData) -> dict[str, bool]:
        return {"rest_stays_put": self.stays_put(data, self.LOWER)}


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
