"""The SO-101 follower arm (LeRobot's ``so101_follower``), written from its published URDF."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from miga_envs.robots.base import MjcfArm

_PI, _PI2 = math.pi, math.pi / 2

#: published joint origins of the SO-ARM100 repository's ``so101_new_calib.urdf``, base to the
#: wrist-roll output: (joint, xyz (m), rpy (rad), limits (rad)); 1.5708 / 3.14159 read as pi/2 / pi
SO101_URDF_JOINTS: tuple[
    tuple[str, tuple[float, float, float], tuple[float, float, float], tuple[float, float]], ...
] = (
    ("shoulder_pan", (0.0207909, -0.0230745, 0.0948817), (-_PI, 0.0, _PI2), (-1.91986, 1.91986)),
    ("shoulder_lift", (-0.0303992, -0.0182778, -0.0542), (-_PI2, -_PI2, 0.0), (-1.74533, 1.74533)),
    ("elbow_flex", (-0.11257, -0.028, 0.0), (0.0, 0.0, _PI2), (-1.69, 1.69)),
    ("wrist_flex", (-0.1349, 0.0052, 0.0), (0.0, 0.0, -_PI2), (-1.65806, 1.65806)),
    ("wrist_roll", (0.0, -0.0611, 0.0181), (_PI2, 0.0, _PI), (-2.74385, 2.84121)),
)


def _rpy(r: float, p: float, y: float) -> np.ndarray:
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    return rz @ ry @ rx


def urdf_forward(joints: Sequence[tuple], q: Sequence[float]) -> np.ndarray:
    """Pose (4x4) of the last joint's child frame in the URDF base frame: per joint
    ``T = T(xyz) R(rpy) Rz(q)`` (every joint turns about its local z)."""
    T = np.eye(4)
    for (_, xyz, rpy, _), qi in zip(joints, q, strict=True):
        A = np.eye(4)
        A[:3, :3] = _rpy(*rpy) @ _rpy(0.0, 0.0, float(qi))
        A[:3, 3] = xyz
        T = T @ A
    return T


class SO101(MjcfArm):
    """SO-101 follower: 5 STS3215 servo joints (the jaw servo belongs to the ``so101_jaw`` gripper).

    Joint names are LeRobot's ``so101_follower`` motor names; the MJCF reproduces the URDF's joint
    frames. It sits on a 10 cm riser on the table (``mount_offset``) 0.30 m in front of the big arms'
    base, so that a top-down tool reaches from the table top to 0.22 m above it at 0.15 - 0.24 m
    from the pan axis (the tasks' objects around ``x = 0.5``); its home tcp point is at most
    ``max_home_height`` above the table. Five joints cannot follow every 6-D pose: the
    differential IK trades the orientation (weighted 0.5 m / rad) for the position; a top-down
    tool with any yaw is reachable (pan + lift + elbow + flex give position and pitch, the roll the
    yaw), a sideways tilt is not.
    """

    name = "so101"
    xml_file = "so101.xml"
    lerobot_robot = "so101_follower"
    joint_names = tuple(j[0] for j in SO101_URDF_JOINTS)
    nominal_home = (0.0, -0.45, 0.3, 1.55, 0.0)
    #: STS3215 at 12 V: 0.222 s / 60 deg no-load, ~4.7 rad/s; 4.0 kept as the bound
    max_joint_velocity = (4.0,) * 5
    mount_offset = (0.30, 0.0, 0.10)
    max_home_height = 0.2
    #: the stock jaw's and the suction cup's tcp (84 / 112 mm out of the flange) home at 0.20 m; the
    #: soft fingers' (115 mm) 3 mm lower: at 0.20 m the 5 joints cannot point them straight down
    home_tool_length = 0.112
    #: the taxonomy payload of ``so101`` (0.2 kg, gripper included)
    max_gripper_mass_kg = 0.2
    tabletop = True
    source = (
        "TheRobotStudio SO-ARM100 repository, Simulation/SO101/so101_new_calib.urdf (joint origins, "
        "limits, link masses); Feetech STS3215 datasheet (2.94 N m stall at 12 V)"
    )
    #: the base frame of the URDF in the arm's ``base`` body frame (turned pi/2 about z, pan axis
    #: at the origin)
    urdf_base = (
        (0.0, -1.0, 0.0, -0.0230745),
        (1.0, 0.0, 0.0, -0.0207909),
        (0.0, 0.0, 1.0, 0.0),
        (0.0, 0.0, 0.0, 1.0),
    )
    #: the flange site in the wrist-roll output frame: turned pi about x
    urdf_flange = ((1.0, 0.0, 0.0, 0.0), (0.0, -1.0, 0.0, 0.0), (0.0, 0.0, -1.0, 0.0), (0.0, 0.0, 0.0, 1.0))

    def dh_flange_pose(self, q: Sequence[float]) -> np.ndarray:
        """Flange pose (4x4) in the ``base`` body frame from the published URDF joint table."""
        return np.asarray(self.urdf_base) @ urdf_forward(SO101_URDF_JOINTS, q) @ np.asarray(self.urdf_flange)
