"""Shared helpers for the simulation-core tests (arms, scene, control, env API)."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

from miga_envs.robots import ARMS, arm_names, gripper_fits
from miga_taxonomy import default_taxonomy

#: every platform with an arm model (taxonomy platforms without one, e.g. so100, koch, openarm,
#: are refused by make_arm)
MODEL_PLATFORMS = arm_names()
#: the full-size arms (published DH tables, 6-D tcp tracking with every gripper); the tabletop
#: SO-101 has its own tests (tests/envs/test_so101.py)
PLATFORMS = tuple(n for n in MODEL_PLATFORMS if not ARMS[n].tabletop)
GRIPPERS = default_taxonomy().instance_names
#: (platform, gripper) pairs the arm carries (payload), and the pairs it refuses
PAIRS = tuple((p, g) for p in MODEL_PLATFORMS for g in GRIPPERS if gripper_fits(p, g))
UNFIT_PAIRS = tuple((p, g) for p in MODEL_PLATFORMS for g in GRIPPERS if not gripper_fits(p, g))


def gripper_or_skip(name: str):
    """The real gripper model ``name`` (every taxonomy instance has one; a missing model fails)."""
    from miga_envs.grippers import make_gripper

    return make_gripper(name)


def make_env(platform: str = "franka_panda", gripper: str = "franka_hand", **kwargs):
    from miga_envs.env import MigaEnv

    kwargs.setdefault("obs_type", "state")
    return MigaEnv(platform=platform, gripper=gripper_or_skip(gripper), **kwargs)
