"""``miga/RodAcrossBlocks-v0``: take a thin rod lying across two blocks without knocking either block:
the task and its expert strategies.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from miga_envs.experts.base import Expert, register_strategy
from miga_envs.experts.primitives import (
    down_mat,
    fixed_jaw_shift,
    nearest_equivalent_yaw,
    pinch_mat,
    top_pick_phases,
    yaw_of_mat,
)
from miga_envs.gripper_types import FINGERED_TYPES
from miga_envs.registration import register_task
from miga_envs.tasks.base import LiftHoldTask, SceneLayout
from miga_envs.tasks.helpers import add_free_geom, quat_mul, set_cylinder, yaw_quat
from miga_envs.tasks.stacked.shared import _StaysPut


@register_task
class RodAcrossBlocks(_StaysPut, LiftHoldTask):
    """Take a thin rod lying across two blocks without knocking either block.

    **Scene.** Near (0.5, 0): two wooden blocks (6 x 6 x 8 cm, 0.25 kg) standing 24 cm apart
    along y, and the target, a thin rod (a dowel, about 40 cm long, 2.2 cm thick) lying across
    them; the rod bridges the gap, with open space under its middle.

    **Randomization.** The pair's position +-3 cm, yaw +-15 deg (the rod stays across both);
    rod radius 1.0-1.2 cm, half length 19-21 cm, mass 0.08-0.16 kg, offset along itself +-1.5 cm.

    **Success rule.** The rod rises ``success_height`` = 0.12 m above its rest height while a
    gripper geom touches it, for ``hold_steps`` = 10 consecutive steps; constraint
    ``rest_stays_put``: neither block moves more than 1.5 cm nor tilts more than 10 deg.
    ``info``: ``is_success``, ``lift``, ``lifted``, ``held``, ``held_steps``, ``constraint_ok``,
    ``rest_stays_put``.

    **Gripper strategies.** parallel jaw: close across the rod at its middle, closing axis
    perpendicular to it, the fingertips dipping below it into the gap (``pinch_middle``; a
    gripper with one fixed jaw places that pad at the rod's side, else the rotating jaw sweeps
    the rod off the blocks); three
    finger, soft: close round the rod at its middle, the fingers curling under it
    (``wrap_middle``); dexterous: a power grasp, the hand's fingers closing under the rod from
    the far side, the thumb from the near side (``power_grasp_middle``). Suction is not
    supported: a 2-2.4 cm rod is narrower than every cup's lip, so no cup seals on it (measured
    on its top line: 25-38 % of the UR10 cup's lip pads and 50-62 % of the 3.2 cm cups'
    touch it); the simulated adhesion pulls on any touching pad and would lift it anyway, a
    grasp no real vacuum cup makes, so the task leaves suction out by design.
    """

    name = "RodAcrossBlocks"
    category = "stacked"
    gripper_types = FINGERED_TYPES
    instruction_templates = (
        "take the rod off the two blocks without knocking them",
        "lift the stick lying across the blocks and leave the blocks standing",
    )
    gripper_instructions = {
        "parallel_jaw": "close the jaws across the rod's middle, between the blocks, and lift it",
        **dict.fromkeys(
            ("three_finger", "soft"),
            "close the fingers round the rod's middle, between the blocks, and lift it",
        ),
        "dexterous": "close the hand round the rod's middle, fingers under it, and lift it",
    }
    success_height = 0.12
    max_episode_steps = 180
    home_tcp = (0.5, 0.0, 0.30)
    target = "rod"
    BLOCK_HALF = (0.03, 0.03, 0.04)
    BLOCK_MASS = 0.25
    #: centre distance of the blocks (m)
    BLOCK_GAP = 0.24
    #: object parameters (the ``novel`` variant overrides them): the rod's radius range, half
    #: length range, mass range, colour and friction
    ROD_RADIUS = (0.010, 0.012)
    ROD_HALF_LENGTH = (0.19, 0.21)
    ROD_MASS = (0.08, 0.16)
    ROD_RGBA = (0.75, 0.55, 0.3, 1.0)
    ROD_FRICTION = (0.8, 0.005, 0.0001)
    variants = {
        "novel": {
            "ROD_RADIUS": (0.008, 0.0095),
            "ROD_HALF_LENGTH": (0.21, 0.23),
            "ROD_MASS": (0.12, 0.2),
            "ROD_RGBA": (0.6, 0.62, 0.66, 1.0),
            "ROD_FRICTION": (0.6, 0.005, 0.0001),
        }
    }
    variant_descriptions = {
        "train": "a wooden dowel: 2.0-2.4 cm thick, 38-42 cm long, 0.08-0.16 kg, friction 0.8",
        "novel": "a thinner, longer, heavier metal curtain rod: 1.6-1.9 cm thick, 42-46 cm long, "
        "0.12-0.2 kg, friction 0.6",
    }

    def build(self, spec: mujoco.MjSpec, layout: SceneLayout) -> None:
        self.center = layout.workspace_center
        self.table_z = layout.table_top_z
        b = self.BLOCK_HALF
        for i, s in enumerate((-1.0, 1.0)):
            add_free_geom(
                self,
                spec,
                f"block{i}",
                mujoco.mjtGeom.mjGEOM_BOX,
                b,
                self.BLOCK_MASS,
                self.center + np.array([0, s * self.BLOCK_GAP / 2, b[2]]),
                rgba=(0.55, 0.45, 0.35, 1.0),
            )
        self.support_top_z = self.table_z + 2 * b[2]
        self.radius = float(np.mean(self.ROD_RADIUS))
        self.half_length = float(np.mean(self.ROD_HALF_LENGTH))
        # the rod's axis along the body's z (a cylinder), turned horizontal along y
        add_free_geom(
            self,
            spec,
            "rod",
            mujoco.mjtGeom.mjGEOM_CYLINDER,
            (self.radius, self.half_length, 0.0),
            0.12,
            (*self.center[:2], self.support_top_z + self.radius),
            rgba=self.ROD_RGBA,
            quat=self.rod_quat(0.0),
            friction=self.ROD_FRICTION,
        )
        self.yaw = 0.0

    @staticmethod
    def rod_quat(yaw: float) -> np.ndarray:
        """Orientation (wxyz) of the rod lying horizontal, its axis along (-sin yaw, cos yaw)."""
        return quat_mul(yaw_quat(yaw), (math.cos(-math.pi / 4), math.sin(-math.pi / 4), 0.0, 0.0))

    def axis(self, data: mujoco.MjData) -> np.ndarray:
        """The rod's axis (unit vector, world frame) now."""
        return data.xmat[self.objects["rod"].body_id].reshape(3, 3)[:, 2].copy()

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        b = self.BLOCK_HALF
        xy = self.center[:2] + rng.uniform(-0.03, 0.03, 2)
        self.yaw = yaw = float(rng.uniform(-1, 1) * math.radians(15))
        along = np.array([-math.sin(yaw), math.cos(yaw)])
        for i, s in enumerate((-1.0, 1.0)):
            p = xy + s * self.BLOCK_GAP / 2 * along
            self.objects[f"block{i}"].set_pose(data, (*p, self.table_z + b[2] + 0.0005), yaw_quat(yaw))
        self.support_top_z = self.table_z + 2 * b[2] + 0.0005
        rod = self.objects["rod"]
        self.radius = float(rng.uniform(*self.ROD_RADIUS))
        self.half_length = float(rng.uniform(*self.ROD_HALF_LENGTH))
        set_cylinder(model, rod, self.radius, self.half_length, float(rng.uniform(*self.ROD_MASS)))
        p = xy + float(rng.uniform(-0.015, 0.015)) * along
        rod.set_pose(data, (*p, self.support_top_z + self.radius + 0.0005), self.rod_quat(yaw))
        self.commit_model_edits(model)

    def constraint_parts(self, model: mujoco.MjModel, data: mujoco.MjData) -> dict[str, bool]:
        return {"rest_stays_put": self.stays_put(data, ("block0", "block1"))}

    def environment_state(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        """Pose (7) of each block and of the rod, then the rod's radius and half length."""
        return np.concatenate(
            [super().environment_state(model, data), [self.radius, self.half_length]]
        ).astype(np.float32)


def _rod_pick(ex: Expert, above_center: float = 0.0, along: float = 0.0, hand: bool = False) -> list:
    """A top-down grasp at the rod's middle, the closing axis across the rod (a hand: its
    opposition axis across it), the grasp centre ``above_center`` over the rod's axis."""
    t = ex.task
    p = ex.obj_pos("rod")
    a = t.axis(ex.env.data)
    yaw = nearest_equivalent_yaw(math.atan2(a[1], a[0]) + math.pi / 2, yaw_of_mat(ex.tcp_mat), math.pi)
    R = down_mat(yaw)
    if hand:
        R = pinch_mat(R, ex.profile.opposition_axis)
    along += fixed_jaw_shift(ex.profile, t.radius)
    g = np.array([p[0], p[1], p[2] + above_center]) + along * R[:, 0]
    return top_pick_phases(ex, g, R, lift=0.16, approach_height=0.08)


@register_strategy(
    "RodAcrossBlocks",
    "pinch_middle",
    ("parallel_jaw",),
    "close the jaws across the rod's middle, the fingertips dipping into the gap below it",
)
def rod_pinch(ex: Expert):
    return _rod_pick(ex)


@register_strategy(
    "RodAcrossBlocks",
    "wrap_middle",
    ("three_finger", "soft"),
    "close the fingers round the rod's middle from just above its axis, curling under it",
)
def rod_wrap(ex: Expert):
    return _rod_pick(ex, 0.003)


@register_strategy(
    "RodAcrossBlocks",
    "power_grasp_middle",
    ("dexterous",),
    "a power grasp round the rod's middle: fingers under it from the far side, thumb opposing",
)
def rod_power(ex: Expert):
    dx, dz = ex.profile.power_offset
    return _rod_pick(ex, dz, along=dx, hand=True)
