"""What several ``flat`` tasks share: scene parts, constants and expert phase recipes."""

from __future__ import annotations

import math

import mujoco
import numpy as np

from miga_envs.experts.base import Expert
from miga_envs.experts.primitives import (
    closing_yaw_for_box,
    down_mat,
    fixed_jaw_shift,
    top_pick_phases,
    yaw_near,
    yaw_of_mat,
    yaw_of_quat,
)
from miga_envs.tasks.base import LiftHoldTask, SceneLayout
from miga_envs.tasks.helpers import add_free_geom, set_box, yaw_quat


class _TableBoxTask(LiftHoldTask):
    """A box-shaped object alone on the table near the workspace centre (shared scene code).

    Subclasses set ``target`` and the object parameters ``HALF`` (mean half sizes), ``HALF_JITTER``
    (+- per axis), ``MASS`` (range), ``RGBA``, ``FRICTION``, ``YAW`` (+- range, rad).
    """

    category = "flat"
    success_height = 0.12
    max_episode_steps = 160
    HALF = (0.05, 0.03, 0.02)
    HALF_JITTER = (0.0, 0.0, 0.0)
    MASS = (0.05, 0.1)
    RGBA = (0.8, 0.2, 0.2, 1.0)
    FRICTION = (1.0, 0.005, 0.0001)
    YAW = math.pi / 2
    #: position range (+- m, x and y) around (0.5, 0)
    SHIFT = 0.04

    def build(self, spec: mujoco.MjSpec, layout: SceneLayout) -> None:
        self.center = layout.workspace_center
        self.table_z = layout.table_top_z
        self.half_size = np.array(self.HALF, dtype=float)
        add_free_geom(
            self,
            spec,
            self.target,
            mujoco.mjtGeom.mjGEOM_BOX,
            self.HALF,
            float(np.mean(self.MASS)),
            self.center + np.array([0, 0, self.HALF[2]]),
            rgba=self.RGBA,
            friction=self.FRICTION,
        )

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        half = np.array(self.HALF) + rng.uniform(-1, 1, 3) * np.array(self.HALF_JITTER)
        mass = float(rng.uniform(*self.MASS))
        yaw = float(rng.uniform(-1, 1) * self.YAW)
        xy = self.center[:2] + rng.uniform(-self.SHIFT, self.SHIFT, 2)
        obj = self.objects[self.target]
        set_box(model, obj, half, mass)
        self.commit_model_edits(model)
        self.half_size = half
        obj.set_pose(data, (*xy, self.table_z + half[2] + 0.0005), yaw_quat(yaw))

    def environment_state(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        """Object position (3), quaternion (4, wxyz), half sizes (3)."""
        o = self.objects[self.target]
        return np.concatenate([o.pos(data), o.quat(data), self.half_size]).astype(np.float32)


def _box_pick(
    ex: Expert, obj: str, above_center: float = 0.0, lift: float = 0.16, power: bool = False
) -> list:
    """Top-down grasp of a box lying on the table, the closing axis across its narrower side.

    Fingers (``power=False``): the tcp ``above_center`` over the centre, never so low that the
    fingertips reach the table. A hand's power grasp (``power=True``): the fingers (tcp x) curl
    over the far long edge, across the narrow side, whichever axis the thumb opposes along (the
    thumb closes under the palm, the object is caged between fingers, thumb and palm), at the
    gripper's power-grasp offset (:attr:`GripperProfile.power_offset`)."""
    t = ex.task
    p = ex.obj_pos(obj)
    pr = ex.profile
    half = np.asarray(t.half_size, dtype=float)
    yaw, width = closing_yaw_for_box(yaw_of_quat(ex.obj_quat(obj)), half, yaw_of_mat(ex.tcp_mat))
    yaw = yaw_near(ex, yaw, np.pi)
    R = down_mat(yaw)
    if power:
        dx, dz = pr.power_offset
        z = max(p[2] + dz, t.table_z + pr.tip_depth - 0.01)
        g = np.array([p[0], p[1], z]) + dx * R[:, 0]
    else:
        z = max(p[2] + above_center, t.table_z + pr.reach_depth + 0.004)
        # a gripper with one fixed jaw (the SO-101's) lands that jaw's pad beside the object
        g = np.array([p[0], p[1], z]) + fixed_jaw_shift(pr, width / 2) * R[:, 0]
    return top_pick_phases(ex, g, R, lift=lift, approach_height=0.08)
