"""``miga/Minimal-v0``: a table and one free 200 g box (a 5 cm cube every gripper can grasp)."""

from __future__ import annotations

import mujoco
import numpy as np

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
