"""``miga/PizzaBoxOnBox-v0``: take a flat pizza box off the smaller carton it lies on, without dragging
the carton: the task and its expert strategies.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from miga_envs.experts.base import Expert, MoveTo, register_strategy
from miga_envs.experts.primitives import push_to_edge_side_grasp_phases, suction_plate_phases
from miga_envs.gripper_types import ALL_TYPES, FINGERED_TYPES
from miga_envs.registration import register_task
from miga_envs.tasks.base import LiftHoldTask, SceneLayout, refuse_cells
from miga_envs.tasks.helpers import SOFT_SOLREF, add_free_geom, set_box, yaw_quat
from miga_envs.tasks.stacked.shared import _StaysPut


@register_task
class PizzaBoxOnBox(_StaysPut, LiftHoldTask):
    """Take a flat pizza box off the smaller carton it lies on, without dragging the carton.

    **Scene.** On the table near (0.47, 0): a carton (16 x 16 x 12 cm, 0.4 kg) and, lying flat
    on it, the target: a pizza box (about 28 x 26 x 4 cm) overhanging the carton on every side,
    4-6.5 cm past its long sides.

    **Randomization.** Carton position +-2 cm (x), yaw +-5 deg; pizza box half sizes
    14 +-0.5 x 13 +-0.5 x 2 +-0.25 cm, mass 0.15-0.3 kg, yaw +-6 deg, offset +-1 cm (x) and
    0-1 cm towards a random long side (y).

    **Success rule.** The pizza box rises ``success_height`` = 0.10 m above its rest height while
    a gripper geom touches it, for ``hold_steps`` = 10 consecutive steps; constraint
    ``rest_stays_put``: the carton never moves more than 1.5 cm nor tilts more than 10 deg.
    ``info``: ``is_success``, ``lift``, ``lifted``, ``held``, ``held_steps``, ``constraint_ok``,
    ``rest_stays_put``.

    **Gripper strategies.** suction: seal on the lid at its centre and lift slowly
    (``suction_lid``); parallel jaw, three finger, soft, dexterous: a 26 cm box is wider than
    any opening, so turn the closing axis vertical and pinch its overhanging edge (on the side
    it overhangs most) from outside, above the carton's side (``side_pinch_overhang``).
    """

    name = "PizzaBoxOnBox"
    category = "stacked"
    gripper_types = ALL_TYPES
    instruction_templates = (
        "take the pizza box off the carton",
        "lift the flat box lying on the carton and leave the carton where it is",
    )
    gripper_instructions = {
        "suction": "seal on the pizza box's lid at its centre and lift it",
        **dict.fromkeys(
            FINGERED_TYPES,
            "pinch the pizza box's overhanging edge from the side, closing vertically, and lift it",
        ),
    }
    success_height = 0.10
    max_episode_steps = 220
    home_tcp = (0.45, 0.0, 0.36)
    target = "pizza"
    # measured with bench/bench_expert_success.py (20 episodes on franka_panda, 5 on the others);
    # the Inspire hand keeps the dexterous type here
    unsupported_cells = refuse_cells(
        ("shadow_hand",),
        ("*",),
        "its curling fingers push the box back instead of pinching the overhang; the hook variant's fingertips hit the carton below (0/20 on every arm, hook 0/10)",
    )
    CARTON_CENTER = (0.47, 0.0)
    CARTON_HALF = (0.08, 0.08, 0.06)
    CARTON_MASS = 0.4
    #: object parameters (the ``novel`` variant overrides them): the pizza box's mean half sizes,
    #: mass range, colour, friction
    PIZZA_HALF = (0.14, 0.13, 0.02)
    PIZZA_MASS = (0.15, 0.3)
    PIZZA_RGBA = (0.85, 0.75, 0.55, 1.0)
    PIZZA_FRICTION = (0.7, 0.005, 0.0001)
    variants = {
        "novel": {
            "PIZZA_HALF": (0.15, 0.125, 0.0175),
            "PIZZA_MASS": (0.18, 0.28),
            "PIZZA_RGBA": (0.95, 0.95, 0.92, 1.0),
            "PIZZA_FRICTION": (0.6, 0.005, 0.0001),
        }
    }
    variant_descriptions = {
        "train": "a brown cardboard pizza box: 27-29 x 25-27 x 3.5-4.5 cm, 0.15-0.3 kg, friction 0.7",
        "novel": "a white cake box, wider and thinner: 29-31 x 24-26 x 3.0-4.0 cm, 0.18-0.28 kg, friction 0.6",
    }

    def build(self, spec: mujoco.MjSpec, layout: SceneLayout) -> None:
        self.table_z = layout.table_top_z
        c = self.CARTON_HALF
        add_free_geom(
            self,
            spec,
            "carton",
            mujoco.mjtGeom.mjGEOM_BOX,
            c,
            self.CARTON_MASS,
            (*self.CARTON_CENTER, self.table_z + c[2]),
            rgba=(0.55, 0.4, 0.25, 1.0),
            friction=(0.8, 0.005, 0.0001),
        )
        self.support_top_z = self.table_z + 2 * c[2]
        add_free_geom(
            self,
            spec,
            "pizza",
            mujoco.mjtGeom.mjGEOM_BOX,
            self.PIZZA_HALF,
            0.2,
            (*self.CARTON_CENTER, self.support_top_z + self.PIZZA_HALF[2]),
            rgba=self.PIZZA_RGBA,
            friction=self.PIZZA_FRICTION,
            solref=SOFT_SOLREF,
        )
        self.half_size = np.array(self.PIZZA_HALF)
        self.edge_side = 1.0
        self.carton_edge = (-c[1], c[1])

    def stand_edge_y(self, side: float | None = None) -> float:
        """y of the carton's long side on ``side`` (the fingers stay outside it), at the start."""
        s = self.edge_side if side is None else side
        return self.carton_edge[1 if s > 0 else 0]

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        c = self.CARTON_HALF
        cx = self.CARTON_CENTER[0] + float(rng.uniform(-0.02, 0.02))
        cy = self.CARTON_CENTER[1]
        cyaw = float(rng.uniform(-1, 1) * math.radians(5))
        self.objects["carton"].set_pose(data, (cx, cy, self.table_z + c[2] + 0.0005), yaw_quat(cyaw))
        ext = abs(c[0] * math.sin(cyaw)) + abs(c[1] * math.cos(cyaw))
        self.carton_edge = (cy - ext, cy + ext)
        self.support_top_z = self.table_z + 2 * c[2] + 0.0005
        half = np.array(self.PIZZA_HALF) + rng.uniform(-1, 1, 3) * np.array([0.005, 0.005, 0.0025])
        pizza = self.objects["pizza"]
        set_box(model, pizza, half, float(rng.uniform(*self.PIZZA_MASS)))
        self.half_size = half
        self.edge_side = 1.0 if rng.uniform() < 0.5 else -1.0
        off = np.array([rng.uniform(-0.01, 0.01), self.edge_side * rng.uniform(0.0, 0.01)])
        yaw = float(rng.uniform(-1, 1) * math.radians(6))
        pizza.set_pose(data, (cx + off[0], cy + off[1], self.support_top_z + half[2] + 0.0005), yaw_quat(yaw))
        self.commit_model_edits(model)

    def constraint_parts(self, model: mujoco.MjModel, data: mujoco.MjData) -> dict[str, bool]:
        return {"rest_stays_put": self.stays_put(data, ("carton",))}

    def environment_state(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        """Pose (7) of the pizza box and of the carton, then the pizza box's half sizes (3)."""
        p, c = self.objects["pizza"], self.objects["carton"]
        return np.concatenate([p.pos(data), p.quat(data), c.pos(data), c.quat(data), self.half_size]).astype(
            np.float32
        )


@register_strategy(
    "PizzaBoxOnBox", "suction_lid", ("suction",), "seal on the pizza box's lid at its centre and lift it"
)
def pizza_suction(ex: Expert):
    return suction_plate_phases(ex, "pizza", ex.task.support_top_z, lift=0.14)


@register_strategy(
    "PizzaBoxOnBox",
    "side_pinch_overhang",
    FINGERED_TYPES,
    "pinch the pizza box's overhanging edge from the side, closing axis vertical, and lift it",
)
def pizza_side_pinch(ex: Expert):
    t = ex.task
    take = push_to_edge_side_grasp_phases(
        ex, "pizza", t.support_top_z, lift=0.20, noun="pizza box", push=False
    )
    # turn the wrist 22 cm above the carton, out past its edge, before the recipe lowers to the
    # overhang: a 4 cm box stands high, and a wide open hand (the 3-finger's 15 cm) swept into
    # it when the turn was done lower
    out = t.stand_edge_y() + t.edge_side * (ex.profile.reach_depth + 0.06)
    high = np.array([float(ex.obj_pos("pizza")[0]), out, t.support_top_z + 0.22])
    turn = MoveTo(
        "reorient",
        high,
        take[0].rot,
        grip=ex.profile.open_cmd,
        free=True,
        tol=0.01,
        rot_tol=0.06,
        max_steps=70,
        description="move out past the carton's edge, high, turning the closing axis vertical",
    )
    return [turn, *take]
