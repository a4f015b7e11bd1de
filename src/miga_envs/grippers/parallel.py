"""Parallel-jaw grippers: the Franka Hand and the Robotiq 2F-85."""

from __future__ import annotations

import mujoco
import numpy as np

from miga_envs.grippers._servo import ServoGripper
from miga_envs.grippers.base import FRANKA_HAND_PUSH, GraspParams, PushConfig


class FrankaHand(ServoGripper):
    """Franka Hand: two fingers on a rack and pinion (one motor), 2 x 40 mm stroke, 70 N.

    One position servo on the mean-opening tendon; an equality keeps the fingers symmetric.
    ``ctrl`` is the target closure per finger (m): 0 open (command -1), 0.04 closed (+1).
    """

    name = "franka_hand"
    actuation_time = 0.6
    grasp = GraspParams(
        lift_speed=0.02,
        aperture_half_gaps=tuple(float(v) for v in np.linspace(0.040, 0.0, 11)),
        tip_reach=0.011,
        body_gap=0.040,
        pad_up=0.011,
        finger_half_width=0.0105,
        grip_stiffness=260.0,
        gentle_force=8.0,
        push=FRANKA_HAND_PUSH,
        power_offset=(0.0, 0.0),
    )
    ctrl_open, ctrl_closed = (0.0,), (0.04,)
    opening_joints = (("finger_left", 0.0, 0.04), ("finger_right", 0.0, 0.04))

    def build_spec(self) -> mujoco.MjSpec:
        return self._load("franka_hand.xml")

    def contact_geom_names(self):
        return ("pad_left", "pad_right", "finger_left_body", "finger_right_body")


class Robotiq2F85(ServoGripper):
    """Robotiq 2F-85: per side a parallelogram linkage (pads stay parallel), 85 mm, 235 N.

    One position servo on the mean driver angle; ``ctrl`` is the driver angle (rad): 0 open
    (command -1), 0.829 closed (+1).
    """

    name = "robotiq_2f85"
    actuation_time = 0.6
    grasp = GraspParams(
        lift_speed=0.02,
        aperture_half_gaps=(0.043, 0.039, 0.035, 0.031, 0.027, 0.023, 0.018, 0.014, 0.009, 0.005, 0.0),
        tip_reach=0.021,
        body_gap=0.080,
        pad_up=0.020,
        finger_half_width=0.011,
        grip_stiffness=2500.0,
        # the stiff linkage chatters at a lighter grip
        gentle_force=15.0,
        push=PushConfig(yaw=0.0, grip=1.0, lead=0.027, tip=0.021, dip=None, body_gap=0.080),
        power_offset=(0.0, 0.0),
    )
    ctrl_open, ctrl_closed = (0.0,), (0.829,)
    opening_joints = (("right_driver", 0.0, 0.829), ("left_driver", 0.0, 0.829))

    def build_spec(self) -> mujoco.MjSpec:
        return self._load("robotiq_2f85.xml")

    def contact_geom_names(self):
        return ("right_pad", "left_pad", "right_finger", "left_finger")
