"""What several ``constrained`` tasks share: scene parts, constants and expert phase recipes."""

from __future__ import annotations

import math

import numpy as np

from miga_envs.experts.base import Expert, resolve
from miga_envs.experts.primitives import (
    down_mat,
    fixed_jaw_shift,
    top_grasp_height,
    top_pick_phases,
    yaw_near,
    yaw_of_quat,
)

#: colour of the holders
HOLDER_RGBA = (0.3, 0.3, 0.35, 1.0)
#: the objects of the two ball holders (EggCup, BallChannel): a felt ball and a held-out fruit
HOLDER_BALL_VARIANTS = {
    "train": "a yellow felt ball (tennis ball): 6.2-6.8 cm across, 0.04-0.09 kg, friction 1.0",
    "novel": "a smaller, heavier orange ball (a fruit): 5.7-6.2 cm across, 0.08-0.13 kg, friction 0.8",
}
FINGERS_2 = ("parallel_jaw", "soft")
#: soft gripper: open fingertips this far below the table top for a top grasp (the table stops them)
SOFT_TIP_PRESS = 0.001
#: suction cup pressed this far past a vertical face it seals on (m)
SIDE_SUCTION_PRESS = 0.006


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


FINGERS = ("parallel_jaw", "three_finger", "soft")
#: world up
UP = np.array([0.0, 0.0, 1.0])
#: fingertips stay this far above a holder's rim (m)
RIM_CLEARANCE = 0.008
#: the pads' lowest contact this far below the top of the object at least (m)
MIN_PAD_DEPTH = 0.012
