"""``miga/StackedCans-v0``: take the top can off a stack of two drink cans without toppling the lower
one: the task and its expert strategies.
"""

from __future__ import annotations

import mujoco
import numpy as np

from miga_envs.experts.base import Expert, register_strategy
from miga_envs.experts.primitives import (
    down_mat,
    fixed_jaw_shift,
    nearest_equivalent_yaw,
    top_pick_phases,
    yaw_of_mat,
)
from miga_envs.gripper_types import ALL_TYPES
from miga_envs.registration import register_task
from miga_envs.tasks.base import LiftHoldTask, SceneLayout, refuse_cells
from miga_envs.tasks.helpers import add_free_geom, set_cylinder
from miga_envs.tasks.stacked.shared import _box_top_pick, _StaysPut


@register_task
class StackedCans(_StaysPut, LiftHoldTask):
    """Take the top can off a stack of two drink cans without toppling the lower one.

    **Scene.** On the table near (0.5, 0): a full slim drink can (radius 2.7 cm, 13.4 cm high,
    0.3 kg) standing upright, and the target, an empty slim can, standing on its lid.

    **Randomization.** Stack position +-3 cm; target radius 2.2-2.4 cm, half height 6.0-6.7 cm,
    mass 0.06-0.14 kg, offset on the lower can's lid +-5 mm.

    **Success rule.** The top can rises ``success_height`` = 0.12 m above its rest height while a
    gripper geom touches it, for ``hold_steps`` = 10 consecutive steps; constraint
    ``rest_stays_put``: the lower can never moves more than 1.5 cm nor tilts more than 10 deg (a
    13.4 cm can on a 5.4 cm base tips over from a small shove). ``info``: ``is_success``, ``lift``,
    ``lifted``, ``held``, ``held_steps``, ``constraint_ok``, ``rest_stays_put``.

    **Gripper strategies.** suction: seal on the flat lid at the axis (``suction_lid``); parallel
    jaw, three finger, soft: close across the diameter at the can's middle, fingertips well above
    the lower can (``pinch_across``; a gripper with one fixed and one rotating jaw closes on the
    can's upper end, its fixed pad at the can's side: its open jaw swings out and up and would
    strike the lid on the way down, and closing about the axis would shove the stack); dexterous: wrap the hand round the can from above, the
    palm's power-grasp offset applied (``wrap_can``).
    """

    name = "StackedCans"
    category = "stacked"
    gripper_types = ALL_TYPES
    instruction_templates = (
        "take the top can off the other one without knocking it over",
        "lift the upper can from the stack of two and leave the lower can standing",
    )
    gripper_instructions = {
        "suction": "seal on the top can's flat lid and lift it straight up",
        **dict.fromkeys(
            ("parallel_jaw", "three_finger", "soft"),
            "close across the top can's middle from above and lift it off",
        ),
        "dexterous": "wrap the hand round the top can from above and lift it off",
    }
    success_height = 0.12
    max_episode_steps = 180
    home_tcp = (0.5, 0.0, 0.40)
    target = "top"
    # measured with bench/bench_expert_success.py (20 episodes on franka_panda, 5 on the others);
    # the Inspire hand keeps the dexterous type here
    unsupported_cells = refuse_cells(
        ("shadow_hand",),
        ("*",),
        "the can tilts in its power grasp and drags the lower can over (0/20 on every arm)",
    )
    LOWER_RADIUS = 0.027
    LOWER_HALF_HEIGHT = 0.067
    LOWER_MASS = 0.3
    #: object parameters (the ``novel`` variant overrides them): the top can's radius range,
    #: half-height range, mass range, colour and friction
    TOP_RADIUS = (0.022, 0.024)
    TOP_HALF_HEIGHT = (0.060, 0.067)
    TOP_MASS = (0.06, 0.14)
    TOP_RGBA = (0.8, 0.1, 0.12, 1.0)
    TOP_FRICTION = (0.9, 0.005, 0.0001)
    variants = {
        "novel": {
            "TOP_RADIUS": (0.0195, 0.021),
            "TOP_HALF_HEIGHT": (0.070, 0.076),
            "TOP_MASS": (0.10, 0.20),
            "TOP_RGBA": (0.15, 0.55, 0.85, 1.0),
            "TOP_FRICTION": (0.75, 0.005, 0.0001),
        }
    }
    variant_descriptions = {
        "train": "an empty red slim can: diameter 4.4-4.8 cm, 12-13.4 cm high, 0.06-0.14 kg, friction 0.9",
        "novel": "a narrower, taller blue energy-drink can: diameter 3.9-4.2 cm, 14-15.2 cm high, "
        "0.10-0.20 kg, friction 0.75",
    }

    def build(self, spec: mujoco.MjSpec, layout: SceneLayout) -> None:
        self.center = layout.workspace_center
        self.table_z = layout.table_top_z
        lower_z = self.table_z + self.LOWER_HALF_HEIGHT
        add_free_geom(
            self,
            spec,
            "lower",
            mujoco.mjtGeom.mjGEOM_CYLINDER,
            (self.LOWER_RADIUS, self.LOWER_HALF_HEIGHT, 0.0),
            self.LOWER_MASS,
            self.center + np.array([0, 0, self.LOWER_HALF_HEIGHT]),
            rgba=(0.75, 0.75, 0.8, 1.0),
        )
        self.lower_top_z = lower_z + self.LOWER_HALF_HEIGHT
        self.radius = float(np.mean(self.TOP_RADIUS))
        self.half_height = float(np.mean(self.TOP_HALF_HEIGHT))
        add_free_geom(
            self,
            spec,
            "top",
            mujoco.mjtGeom.mjGEOM_CYLINDER,
            (self.radius, self.half_height, 0.0),
            0.12,
            (*self.center[:2], self.lower_top_z + self.half_height),
            rgba=self.TOP_RGBA,
            friction=self.TOP_FRICTION,
        )

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        xy = self.center[:2] + rng.uniform(-0.03, 0.03, 2)
        self.objects["lower"].set_pose(data, (*xy, self.table_z + self.LOWER_HALF_HEIGHT + 0.0005))
        self.lower_top_z = self.table_z + 2 * self.LOWER_HALF_HEIGHT + 0.0005
        top = self.objects["top"]
        self.radius = float(rng.uniform(*self.TOP_RADIUS))
        self.half_height = float(rng.uniform(*self.TOP_HALF_HEIGHT))
        set_cylinder(model, top, self.radius, self.half_height, float(rng.uniform(*self.TOP_MASS)))
        off = rng.uniform(-0.005, 0.005, 2)
        top.set_pose(data, (*(xy + off), self.lower_top_z + self.half_height + 0.0005))
        self.commit_model_edits(model)

    def constraint_parts(self, model: mujoco.MjModel, data: mujoco.MjData) -> dict[str, bool]:
        return {"rest_stays_put": self.stays_put(data, ("lower",))}

    def environment_state(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        """Pose (7) of the lower can and of the top can, then the top can's radius and half height."""
        return np.concatenate(
            [super().environment_state(model, data), [self.radius, self.half_height]]
        ).astype(np.float32)


def _can_half(ex: Expert) -> tuple[float, float, float]:
    t = ex.task
    return (t.radius, t.radius, t.half_height)


@register_strategy(
    "StackedCans", "suction_lid", ("suction",), "seal on the top can's flat lid at its axis and lift it"
)
def cans_suction(ex: Expert):
    return _box_top_pick(ex, "top", _can_half(ex), ex.task.lower_top_z, labels={"grasp": "seal"})


@register_strategy(
    "StackedCans",
    "pinch_across",
    ("parallel_jaw", "three_finger", "soft"),
    "close across the top can's diameter at its middle, fingertips above the lower can",
)
def cans_pinch(ex: Expert):
    t = ex.task
    pr = ex.profile
    if pr.grasp.fixed_pad_offset is None:
        return _box_top_pick(ex, "top", _can_half(ex), t.lower_top_z, clearance=0.01)
    # a fixed jaw and a rotating one (the SO-101's): the open jaw swings out and up, so its pad
    # cannot pass down beside the can to its middle without striking the lid's edge: close on
    # the can's upper end, the fixed pad placed at the can's side
    p = ex.obj_pos("top")
    R = down_mat(nearest_equivalent_yaw(0.0, yaw_of_mat(ex.tcp_mat), pr.yaw_period))
    g = np.array([p[0], p[1], p[2] + t.half_height - 0.018]) + fixed_jaw_shift(pr, t.radius) * R[:, 0]
    return top_pick_phases(ex, g, R, lift=0.16, approach_height=0.08)


@register_strategy(
    "StackedCans",
    "wrap_can",
    ("dexterous",),
    "wrap the hand round the top can from above, at its power-grasp offset",
)
def cans_wrap(ex: Expert):
    # the hand branch of the top pick: the grasp centre sits off the tcp (power_offset) and the
    # thumb opposes along the hand's opposition axis
    return _box_top_pick(ex, "top", _can_half(ex), ex.task.lower_top_z, clearance=0.01)
