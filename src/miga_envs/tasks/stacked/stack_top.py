"""``miga/StackTop-v0``: take the top box off a pyramid of three boxes without moving the other two:
the task and its expert strategies.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from miga_envs.experts.base import Expert, register_strategy
from miga_envs.gripper_types import ALL_TYPES, FINGERED_TYPES
from miga_envs.registration import register_task
from miga_envs.tasks.base import LiftHoldTask, SceneLayout
from miga_envs.tasks.helpers import add_free_geom, set_box, yaw_quat
from miga_envs.tasks.stacked.shared import _box_top_pick, _StaysPut


@register_task
class StackTop(_StaysPut, LiftHoldTask):
    """Take the top box off a pyramid of three boxes without moving the other two.

    **Scene.** On the table near (0.5, 0): a bottom box (14 x 14 x 5 cm), a middle box
    (10 x 10 x 5 cm) on it, and the target on top (a box 4.4-5.2 x 6.5-7.5 x 4.5-5.5 cm).

    **Randomization.** Target sizes as above, mass 0.08-0.2 kg, yaw +-45 deg; the stack's
    position +-4 cm; each lower box's yaw +-15 deg and offset +-1 cm on the one below.

    **Success rule.** The top box rises ``success_height`` = 0.12 m above its rest height while a
    gripper geom touches it, for ``hold_steps`` = 10 consecutive steps; constraint
    ``rest_stays_put``: the middle and bottom boxes never move more than 1.5 cm from their rest
    positions nor tilt more than 10 deg. ``info``: ``is_success``, ``lift``, ``lifted``, ``held``,
    ``held_steps``, ``constraint_ok``, ``rest_stays_put``.

    **Gripper strategies.** suction: seal on the top face (``suction_top``); parallel jaw, three
    finger, soft, dexterous: close across the target's narrow side high up, the fingertips
    stopping above the middle box's top face (``pinch_high``).
    """

    name = "StackTop"
    # tabletop arms: not the SO-101: its jaws succeed (20/20) but its soft fingers (the box
    # slips in the lift) and its cup (it does not finish the descent onto the pyramid) do not (0/20 each)
    # (`bench/bench_expert_success.py --tasks StackTop --platforms so101 --episodes 20`, tasks
    # opened to so101 for the measurement)
    category = "stacked"
    gripper_types = ALL_TYPES
    instruction_templates = (
        "take the top box off the stack without moving the others",
        "lift the top box from the pile and leave the rest in place",
    )
    gripper_instructions = {
        "suction": "seal on the top box's top face and lift it off the stack",
        **dict.fromkeys(
            FINGERED_TYPES,
            "close across the top box's narrow side, fingertips stopping above the middle box, and lift it off",
        ),
    }
    success_height = 0.12
    max_episode_steps = 160
    target = "top"
    BOTTOM = (0.07, 0.07, 0.025)
    MIDDLE = (0.05, 0.05, 0.025)
    #: object parameters (the ``novel`` variant overrides them): the top box's half-size ranges
    #: (narrow, long, height), mass range, colour, friction
    TOP_HALF = ((0.022, 0.026), (0.0325, 0.0375), (0.0225, 0.0275))
    TOP_MASS = (0.08, 0.2)
    TOP_RGBA = (0.85, 0.25, 0.15, 1.0)
    TOP_FRICTION = (1.0, 0.005, 0.0001)
    variants = {
        "novel": {
            "TOP_HALF": ((0.019, 0.0215), (0.028, 0.032), (0.028, 0.032)),
            "TOP_MASS": (0.05, 0.12),
            "TOP_RGBA": (0.2, 0.65, 0.35, 1.0),
            "TOP_FRICTION": (0.8, 0.005, 0.0001),
        }
    }
    variant_descriptions = {
        "train": "a red top box: 4.4-5.2 x 6.5-7.5 x 4.5-5.5 cm, 0.08-0.2 kg, friction 1.0",
        "novel": "a taller, narrower green top box: 3.8-4.3 x 5.6-6.4 x 5.6-6.4 cm, 0.05-0.12 kg, friction 0.8",
    }

    def build(self, spec: mujoco.MjSpec, layout: SceneLayout) -> None:
        self.center = layout.workspace_center
        self.table_z = layout.table_top_z
        z = self.table_z
        add_free_geom(
            self,
            spec,
            "bottom",
            mujoco.mjtGeom.mjGEOM_BOX,
            self.BOTTOM,
            0.6,
            self.center + np.array([0, 0, self.BOTTOM[2]]),
            rgba=(0.45, 0.35, 0.25, 1.0),
        )
        add_free_geom(
            self,
            spec,
            "middle",
            mujoco.mjtGeom.mjGEOM_BOX,
            self.MIDDLE,
            0.4,
            self.center + np.array([0, 0, 2 * self.BOTTOM[2] + self.MIDDLE[2]]),
            rgba=(0.55, 0.45, 0.3, 1.0),
        )
        self.top_half = np.array([0.024, 0.035, 0.025])
        add_free_geom(
            self,
            spec,
            "top",
            mujoco.mjtGeom.mjGEOM_BOX,
            self.top_half,
            0.15,
            self.center + np.array([0, 0, 0.1 + self.top_half[2]]),
            rgba=self.TOP_RGBA,
            friction=self.TOP_FRICTION,
        )
        self.middle_top_z = z + 2 * self.BOTTOM[2] + 2 * self.MIDDLE[2]

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        xy = self.center[:2] + rng.uniform(-0.04, 0.04, 2)
        z = self.table_z
        yb = float(rng.uniform(-1, 1) * math.radians(15))
        self.objects["bottom"].set_pose(data, (*xy, z + self.BOTTOM[2] + 0.0005), yaw_quat(yb))
        z += 2 * self.BOTTOM[2]
        xy = xy + rng.uniform(-0.01, 0.01, 2)
        ym = float(rng.uniform(-1, 1) * math.radians(15))
        self.objects["middle"].set_pose(data, (*xy, z + self.MIDDLE[2] + 0.001), yaw_quat(ym))
        z += 2 * self.MIDDLE[2]
        self.middle_top_z = z
        half = np.array([rng.uniform(*r) for r in self.TOP_HALF])
        mass = float(rng.uniform(*self.TOP_MASS))
        top = self.objects["top"]
        set_box(model, top, half, mass)
        self.top_half = half
        xy = xy + rng.uniform(-0.008, 0.008, 2)
        yt = float(rng.uniform(-1, 1) * math.radians(45))
        top.set_pose(data, (*xy, z + half[2] + 0.0015), yaw_quat(yt))
        self.commit_model_edits(model)

    def constraint_parts(self, model: mujoco.MjModel, data: mujoco.MjData) -> dict[str, bool]:
        return {"rest_stays_put": self.stays_put(data, ("middle", "bottom"))}

    def environment_state(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        """Pose (7) of top, middle, bottom box, then the top box's half sizes (3)."""
        parts = []
        for n in ("top", "middle", "bottom"):
            o = self.objects[n]
            parts += [o.pos(data), o.quat(data)]
        return np.concatenate([*parts, self.top_half]).astype(np.float32)


@register_strategy("StackTop", "suction_top", ("suction",), "seal on the top box's top face and lift it off")
def stacktop_suction(ex: Expert):
    t = ex.task
    return _box_top_pick(ex, "top", t.top_half, t.middle_top_z, labels={"grasp": "seal"})


@register_strategy(
    "StackTop",
    "pinch_high",
    FINGERED_TYPES,
    "close across the top box's narrow side, fingertips stopping above the middle box",
)
def stacktop_pinch(ex: Expert):
    t = ex.task
    return _box_top_pick(ex, "top", t.top_half, t.middle_top_z, clearance=0.008)
