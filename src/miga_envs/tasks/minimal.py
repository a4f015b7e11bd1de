"""``miga/Minimal-v0``: a table and one free 200 g box (a 5 cm cube every gripper can grasp), and
its expert strategies."""

from __future__ import annotations

import math

import mujoco
import numpy as np

from miga_envs.experts.base import Expert, register_strategy
from miga_envs.experts.primitives import (
    closing_yaw_for_box,
    down_mat,
    pinch_mat,
    top_grasp_height,
    top_pick_phases,
    yaw_of_mat,
    yaw_of_quat,
)
from miga_envs.gripper_types import FINGERED_TYPES
from miga_envs.registration import register_task
from miga_envs.tasks.base import SceneLayout, Task

BOX_HALF = 0.025
BOX_MASS = 0.2


@register_task
class Minimal(Task):
    """Lift a 5 cm, 200 g cube 0.15 m above its rest height while holding it.

    The cube starts on the table within +-5 cm (x, y) of the workspace centre, with a random yaw.
    A development / smoke-test scene: not part of the benchmark categories' task lists.
    """

    name = "Minimal"
    category = "flat"
    benchmark = False
    tabletop_platforms = ("so101",)
    success_height = 0.15
    max_episode_steps = 200
    instruction_templates = (
        "pick up the box",
        "lift the box",
    )
    gripper_instructions = {
        "suction": "seal on the cube's top face and lift it",
        **dict.fromkeys(
            FINGERED_TYPES,
            "close across the cube from above and lift it",
        ),
    }

    def build(self, spec: mujoco.MjSpec, layout: SceneLayout) -> None:
        self.center = layout.workspace_center
        self.add_free_box(
            spec,
            "box",
            half_size=(BOX_HALF,) * 3,
            mass=BOX_MASS,
            pos=self.center + np.array([0.0, 0.0, BOX_HALF]),
            rgba=(0.85, 0.2, 0.15, 1.0),
        )

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        xy = self.center[:2] + rng.uniform(-0.05, 0.05, size=2)
        yaw = rng.uniform(-np.pi / 4, np.pi / 4)
        quat = (np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2))
        self.objects["box"].set_pose(data, (*xy, self.center[2] + BOX_HALF + 0.001), quat)

    def evaluate(self, model: mujoco.MjModel, data: mujoco.MjData) -> dict:
        parts = self.lift_parts(data, self.objects["box"])
        return {"is_success": bool(parts["lifted"] and parts["held"]), **parts}


def _minimal_half(ex: Expert) -> np.ndarray:
    g = ex.task.objects["box"].geom_ids[0]
    return ex.env.model.geom_size[g].copy()


@register_strategy("Minimal", "suction_top", ("suction",), "seal the cup on the cube's top face and lift")
def minimal_suction(ex: Expert):
    half = _minimal_half(ex)
    p = ex.obj_pos("box")
    yaw = yaw_of_mat(ex.tcp_mat)
    z = top_grasp_height(ex.profile, p[2], p[2] + half[2], ex.table_top_z)
    return top_pick_phases(ex, np.array([p[0], p[1], z]), down_mat(yaw), lift=0.2)


@register_strategy(
    "Minimal", "pinch_top", FINGERED_TYPES, "close the fingers across the cube from above and lift"
)
def minimal_pinch(ex: Expert):
    half = _minimal_half(ex)
    p = ex.obj_pos("box")
    # a cube fits the fingers across any of its sides: the quarter turn closest to the wrist's yaw
    yaw, _ = closing_yaw_for_box(yaw_of_quat(ex.obj_quat("box")), half, yaw_of_mat(ex.tcp_mat), math.pi / 2)
    z = top_grasp_height(ex.profile, p[2], p[2] + half[2], ex.table_top_z)
    if ex.profile.gripper_type == "dexterous":  # the hand's power grasp (see flatball_power)
        dx, dz = ex.profile.power_offset
        R = pinch_mat(down_mat(yaw), ex.profile.opposition_axis)
        g = (
            np.array([p[0], p[1], max(p[2] + dz, ex.table_top_z + ex.profile.tip_depth - 0.01)])
            + dx * R[:, 0]
        )
        return top_pick_phases(ex, g, R, lift=0.2)
    return top_pick_phases(ex, np.array([p[0], p[1], z]), down_mat(yaw), lift=0.2)
