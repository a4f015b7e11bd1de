"""Gripper models: one :class:`Gripper` class per taxonomy instance (see docs/grippers.md).

>>> from miga_envs.grippers import make_gripper
>>> make_gripper("franka_hand").dof
1
"""

from __future__ import annotations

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
from miga_envs.grippers.shadow import ShadowHand
from miga_envs.grippers.soft import Soft2F
from miga_envs.grippers.suction import CobotPump, SuctionCup, UR10SuctionCup
from miga_envs.grippers.three_finger import Robotiq3F
from miga_taxonomy import TaxonomyError, default_taxonomy

#: instance name -> class
GRIPPERS: dict[str, type[Gripper]] = {
    cls.name: cls
    for cls in (
        FrankaHand,
        Robotiq2F85,
        Robotiq3F,
        Soft2F,
        UR10SuctionCup,
        CobotPump,
        InspireHand,
        ShadowHand,
        SO101Jaw,
        KochJaw,
        OpenArmGripper,
        SO101SuctionCup,
        SO101SoftFingers,
    )
}


def make_gripper(name: str) -> Gripper:
    """A fresh gripper for taxonomy instance ``name``; an unknown name lists the valid ones."""
    if name not in GRIPPERS:
        known = set(GRIPPERS)
        if name in default_taxonomy().instance_names:
            raise TaxonomyError(
                f"gripper instance {name!r} is in the taxonomy but has no gripper model; "
                f"gripper instances with a model: {', '.join(sorted(known))}"
            )
        raise TaxonomyError(
            f"unknown gripper instance {name!r}; known gripper instances: {', '.join(sorted(known))}"
        )
    return GRIPPERS[name]()


__all__ = [
    "ALLOWED_COLLISION_BITS",
    "ASSET_DIR",
    "FRANKA_HAND_PUSH",
    "GRIPPERS",
    "GRIPPER_CONAFFINITY",
    "GRIPPER_CONTYPE",
    "PROVISIONAL_GRASP",
    "FrankaHand",
    "GraspParams",
    "Gripper",
    "GripperError",
    "PushConfig",
    "SuctionCup",
    "check_collision_bits",
    "make_gripper",
]
