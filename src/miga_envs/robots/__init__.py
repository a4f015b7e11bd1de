"""Platform arms: ``make_arm(name)`` for every platform of the taxonomy that has a model."""

from __future__ import annotations

from miga_envs.robots.arms import UR5, UR10, XArm7
from miga_envs.robots.base import FLANGE_SITE, Arm, DHRow, MjcfArm, dh_forward
from miga_envs.robots.franka_panda import FrankaPanda
from miga_envs.robots.so101 import SO101
from miga_taxonomy import TaxonomyError, default_taxonomy

ARMS: dict[str, type[Arm]] = {cls.name: cls for cls in (FrankaPanda, UR10, UR5, XArm7, SO101)}


def arm_names() -> tuple[str, ...]:
    """Platforms with an arm model, in taxonomy order."""
    return tuple(n for n in default_taxonomy().platform_names if n in ARMS)


def make_arm(name: str, **kwargs) -> Arm:
    """A fresh :class:`Arm` for platform ``name`` (a clear error lists the valid names)."""
    default_taxonomy().platform(name)  # unknown names: TaxonomyError listing the known platforms
    if name not in ARMS:
        raise TaxonomyError(
            f"platform {name!r} has no arm model yet; platforms with a model: {', '.join(arm_names())}"
        )
    return ARMS[name](**kwargs)


def gripper_fits(platform: str, gripper: str) -> bool:
    """Whether platform ``platform`` (an arm with a model) carries gripper instance ``gripper``:
    the gripper's taxonomy mass is within the arm's :attr:`Arm.max_gripper_mass_kg`."""
    limit = ARMS[platform].max_gripper_mass_kg
    return limit is None or default_taxonomy().instance(gripper).mass_kg <= limit


def supported_grippers(platform: str) -> tuple[str, ...]:
    """Gripper instances (taxonomy order) that platform ``platform`` carries."""
    if platform not in ARMS:
        make_arm(platform)  # the clear error for unknown platforms / platforms without a model
    return tuple(n for n in default_taxonomy().instance_names if gripper_fits(platform, n))


def check_gripper_fit(platform: str, gripper: str) -> None:
    """:class:`TaxonomyError` when ``platform`` cannot carry ``gripper`` (mass over its payload)."""
    if gripper_fits(platform, gripper):
        return
    mass = default_taxonomy().instance(gripper).mass_kg
    raise TaxonomyError(
        f"platform {platform!r} cannot carry gripper {gripper!r}: it weighs {mass} kg, over the arm's "
        f"payload of {ARMS[platform].max_gripper_mass_kg} kg; grippers that fit {platform}: "
        f"{', '.join(supported_grippers(platform))}"
    )


__all__ = [
    "ARMS",
    "FLANGE_SITE",
    "Arm",
    "DHRow",
    "MjcfArm",
    "arm_names",
    "check_gripper_fit",
    "dh_forward",
    "gripper_fits",
    "make_arm",
    "supported_grippers",
]
