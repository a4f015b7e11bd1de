"""Gripper models: one :class:`Gripper` class per taxonomy instance (see docs/grippers.md).

Gripper classes register themselves (:mod:`miga_envs.grippers.registry`): importing this package
registers the built-in models; a user's gripper registers when its module is imported (name it in
``MIGA_GRIPPER_MODULES`` or import it first). :data:`GRIPPERS` is the read-only view of them all.

>>> from miga_envs.grippers import make_gripper
>>> make_gripper("franka_hand").dof
1
"""

from __future__ import annotations

# the built-in models register their classes when their modules are imported here (no list to keep)
from miga_envs.grippers._servo import ServoGripper
from miga_envs.grippers.base import (
    ALLOWED_COLLISION_BITS,
    ASSET_DIR,
    FRANKA_HAND_PUSH,
    GRIPPER_CONAFFINITY,
    GRIPPER_CONTYPE,
    PROVISIONAL_GRASP,
    GraspParams,
    Gripper,
    GripperError,
    PushConfig,
    check_collision_bits,
)
from miga_envs.grippers.dexterous import InspireHand
from miga_envs.grippers.lerobot_arms import (
    KochJaw,
    OpenArmGripper,
    SO101Jaw,
    SO101SoftFingers,
    SO101SuctionCup,
)
from miga_envs.grippers.parallel import FrankaHand, Robotiq2F85
from miga_envs.grippers.registry import GRIPPERS, MODULES_ENV_VAR, make_gripper
from miga_envs.grippers.shadow import ShadowHand
from miga_envs.grippers.soft import Soft2F
from miga_envs.grippers.suction import CobotPump, SuctionCup, UR10SuctionCup
from miga_envs.grippers.three_finger import Robotiq3F

__all__ = [
    "ALLOWED_COLLISION_BITS",
    "ASSET_DIR",
    "FRANKA_HAND_PUSH",
    "GRIPPERS",
    "GRIPPER_CONAFFINITY",
    "GRIPPER_CONTYPE",
    "MODULES_ENV_VAR",
    "PROVISIONAL_GRASP",
    "CobotPump",
    "FrankaHand",
    "GraspParams",
    "Gripper",
    "GripperError",
    "InspireHand",
    "KochJaw",
    "OpenArmGripper",
    "PushConfig",
    "Robotiq2F85",
    "Robotiq3F",
    "SO101Jaw",
    "SO101SoftFingers",
    "SO101SuctionCup",
    "ServoGripper",
    "ShadowHand",
    "Soft2F",
    "SuctionCup",
    "UR10SuctionCup",
    "check_collision_bits",
    "make_gripper",
]
