"""Three-finger grippers: the Robotiq 3-Finger Adaptive Gripper."""

from __future__ import annotations

import math

import mujoco

from miga_envs.grippers._servo import ServoGripper
from miga_envs.grippers.base import GraspParams, PushConfig


class Robotiq3F(ServoGripper):
    """Robotiq 3F in basic mode: finger A against fingers B and C, one closing command.

    One position servo on the mean proximal angle (the three proximal joints are equal through
    equalities, medial and distal phalanges are coupled so the pads stay vertical). ``ctrl`` is the
    proximal angle (rad): 0 open (155 mm, command -1), 0.785 closed (+1).
    """

    name = "robotiq_3f"
    actuation_time = 0.8
    grasp = GraspParams(
        lift_speed=0.015,
        aperture_half_gaps=(0.077, 0.068, 0.060, 0.051, 0.042, 0.034, 0.026, 0.018, 0.010, 0.003, -0.004),
        tip_reach=0.018,
        body_gap=0.110,
        pad_up=0.020,
        finger_half_width=0.036,
        grip_stiffness=550.0,
        gentle_force=8.0,
        push=PushConfig(yaw=math.pi / 2, grip=1.0, lead=0.036, tip=0.002, dip=0.022, body_gap=0.110),
        power_offset=(0.0, 0.0),
    )
    ctrl_open, ctrl_closed = (0.0,), (0.785,)
    opening_joints = tuple((f"{f}_proximal", 0.0, 0.785) for f in "abc")

    def build_spec(self) -> mujoco.MjSpec:
        return self._load("robotiq_3f.xml")

    def contact_geom_names(self):
        return tuple(f"{f}_{part}" for f in "abc" for part in ("pad", "distal", "medial"))
