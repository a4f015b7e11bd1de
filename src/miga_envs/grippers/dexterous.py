"""Dexterous hands driven by a one-dimensional grasp synergy."""

from __future__ import annotations

import mujoco

from miga_envs.grippers._servo import ServoGripper
from miga_envs.grippers.base import PROVISIONAL_GRASP


class InspireHand(ServoGripper):
    """Inspire RH56 hand, mounted palm down: 6 position servos, 12 joints.

    Synergy (a straight line in actuator space): command -1 is the grasp-ready open hand (all
    actuators 0: fingers straight, thumb opposed below the wrist end of the palm and tilted back);
    +1 curls the four fingers fully and swings/bends the thumb forward against them.
    Actuators (rad): thumb_yaw, thumb_pitch, index, middle, ring, little.
    """

    name = "inspire_hand"
    actuation_time = 0.8
    #: power grasp 1 cm below the object's centre; finger values provisional (not measured)
    grasp = PROVISIONAL_GRASP.replace(lift_speed=0.005, power_offset=(0.0, -0.01))
    ctrl_open = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    ctrl_closed = (0.05, 0.6, 1.54, 1.54, 1.54, 1.54)
    opening_joints = (
        ("thumb_pitch", 0.0, 0.6),
        *((f"{f}_proximal", 0.0, 1.54) for f in ("index", "middle", "ring", "little")),
    )
    effort_actuators = (1, 2, 3, 4, 5)
    #: wrist camera (base frame) for miga_envs.scene: beside the palm, looking past the fingers
    wrist_camera_pos = (-0.01, 0.075, 0.03)
    wrist_camera_target = (0.022, 0.0, 0.2)

    def build_spec(self) -> mujoco.MjSpec:
        return self._load("inspire_hand.xml")

    def contact_geom_names(self):
        fingers = ("index", "middle", "ring", "little")
        parts = (f"{f}_{p}" for f in fingers for p in ("tip", "distal", "proximal"))
        return (*parts, "thumb_tip", "thumb_distal", "thumb_middle", "palm")
