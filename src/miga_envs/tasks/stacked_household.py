"""More ``stacked`` tasks, from household objects: the target rests on (or in) something that
must stay as it is.

- :class:`StackedCans` (``miga/StackedCans-v0``): one drink can standing on another; take the top
  can without toppling the narrow, tall one below. A cup seals on the flat lid; fingers close
  across the curved side high on the top can; a hand wraps it.
- :class:`BallOnGlass` (``miga/BallOnGlass-v0``): a ball rests in the mouth of a glass; take the
  ball without knocking the glass over. A suction cup presses its bellows onto the ball's
  crown until the lip follows the curvature; fingers close at the equator, which the rim leaves
  free; a hand cups the ball from above, its fingers stopping above the rim.
- :class:`PizzaBoxOnBox` (``miga/PizzaBoxOnBox-v0``): a flat pizza box lies on a smaller
  carton; take it off without dragging the carton. A cup seals on its lid; fingers cannot span
  it from above, so they pinch its overhanging edge from the side.

The rules follow :class:`miga_envs.tasks.base.LiftHoldTask` (lifted by the task's height, held,
for ``hold_steps`` steps, the constraint holding throughout).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from miga_envs.gripper_types import ALL_TYPES, FINGERED_TYPES
from miga_envs.registration import register_task
from miga_envs.tasks.base import LiftHoldTask, SceneLayout, refuse_cells
from miga_envs.tasks.flat import SOFT_SOLREF
from miga_envs.tasks.helpers import (
    STAND_RGBA,
    add_free_body,
    add_free_geom,
    add_object_geom,
    add_static_box,
    cylinder_inertia,
    find_geom,
    quat_mul,
    set_body_inertia,
    set_box,
    set_cylinder,
    set_cylinder_size,
    set_sphere,
    yaw_quat,
)
from miga_envs.tasks.stacked import _StaysPut


# --- StackedCans ----------------------------------------------------------------------------------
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
    hold_steps = 10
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


# --- BallOnGlass --------------------------------------------------------------------------------------
#: segments of the glass's wall (boxes round its axis)
GLASS_SEGMENTS = 12


@register_task
class BallOnGlass(_StaysPut, LiftHoldTask):
    """Take a ball resting in the mouth of a glass without knocking the glass over.

    **Scene.** On the table near (0.5, 0): a narrow glass tumbler (outer radius 2.2 cm, inner
    radius 1.6 cm, 8 cm high; a wall of 12 boxes round a base disc) standing upright; the
    target, a ball wider than the mouth, rests on its rim, its equator 2.0-2.4 cm above the rim.

    **Randomization.** Tumbler position +-3 cm, yaw free, mass 0.15-0.25 kg; ball radius
    2.6-2.9 cm, mass 0.04-0.10 kg.

    **Success rule.** The ball rises ``success_height`` = 0.12 m above its rest height while a
    gripper geom touches it, for ``hold_steps`` = 10 consecutive steps; constraint
    ``rest_stays_put``: the glass never moves more than 1.5 cm nor tilts more than 10 deg.
    ``info``: ``is_success``, ``lift``, ``lifted``, ``held``, ``held_steps``, ``constraint_ok``,
    ``rest_stays_put``.

    **Gripper strategies.** parallel jaw: close across the ball at its equator, fingertips above
    the rim (``pinch_equator``); three finger, soft: close round the ball just above its equator
    (``envelop_above_rim``); dexterous: cup the ball from above with the palm, the fingers
    curling round it down to the equator, never to the rim (``cup_from_above``); suction: seal on
    the ball's crown, pressing the bellows down by as much as the sphere falls away under the
    lip's edge (up to 8 mm: a wide cup's lip stands off a 5-6 cm sphere by more than its 3 mm
    sealing gap unless pressed; measured without the press, the UR10 cup: no seal, 0/4)
    (``seal_crown_pressed``).
    """

    name = "BallOnGlass"
    category = "stacked"
    gripper_types = ALL_TYPES
    instruction_templates = (
        "take the ball off the glass without knocking the glass over",
        "lift the ball resting on the glass and leave the glass standing",
    )
    gripper_instructions = {
        "parallel_jaw": "close the jaws across the ball at its equator, above the glass's rim, and lift it",
        **dict.fromkeys(
            ("three_finger", "soft"),
            "close the fingers round the ball just above its equator and lift it",
        ),
        "dexterous": "cup the ball from above, the fingers round it above the rim, and lift it",
        "suction": "press the cup onto the top of the ball until it seals, then lift it",
    }
    success_height = 0.12
    hold_steps = 10
    max_episode_steps = 180
    home_tcp = (0.5, 0.0, 0.33)
    target = "ball"
    GLASS_OUTER = 0.022
    GLASS_INNER = 0.016
    GLASS_HALF_HEIGHT = 0.04
    GLASS_MASS = (0.15, 0.25)
    #: object parameters (the ``novel`` variant overrides them): the ball's radius range, mass
    #: range, colour and friction
    BALL_RADIUS = (0.026, 0.029)
    BALL_MASS = (0.04, 0.10)
    BALL_RGBA = (0.95, 0.55, 0.1, 1.0)
    BALL_FRICTION = (1.0, 0.005, 0.0001)
    variants = {
        "novel": {
            "BALL_RADIUS": (0.024, 0.026),
            "BALL_MASS": (0.03, 0.06),
            "BALL_RGBA": (0.8, 0.9, 0.2, 1.0),
            "BALL_FRICTION": (0.9, 0.005, 0.0001),
        }
    }
    variant_descriptions = {
        "train": "an orange ball (a lime-sized fruit): diameter 5.2-5.8 cm, 0.04-0.10 kg, friction 1.0",
        "novel": "a smaller, lighter yellow-green ball: diameter 4.8-5.2 cm, 0.03-0.06 kg, friction 0.9",
    }

    def build(self, spec: mujoco.MjSpec, layout: SceneLayout) -> None:
        self.center = layout.workspace_center
        self.table_z = layout.table_top_z
        h = self.GLASS_HALF_HEIGHT
        glass = add_free_body(self, spec, "glass", self.center + np.array([0, 0, h]))
        rgba = (0.9, 0.9, 0.95, 1.0)
        add_object_geom(
            glass,
            "glass_base",
            mujoco.mjtGeom.mjGEOM_CYLINDER,
            (self.GLASS_OUTER, 0.004, 0),
            (0, 0, 0.004 - h),
            0.04,
            rgba,
        )
        r_mid = 0.5 * (self.GLASS_OUTER + self.GLASS_INNER)
        half_t = 0.5 * (self.GLASS_OUTER - self.GLASS_INNER)
        half_len = self.GLASS_OUTER * math.tan(math.pi / GLASS_SEGMENTS)
        for i in range(GLASS_SEGMENTS):
            a = 2 * math.pi * i / GLASS_SEGMENTS
            g = add_object_geom(
                glass,
                f"glass_wall{i}",
                mujoco.mjtGeom.mjGEOM_BOX,
                (half_t, half_len, h),
                (r_mid * math.cos(a), r_mid * math.sin(a), 0.0),
                0.06 / GLASS_SEGMENTS,
                rgba,
            )
            g.quat = list(yaw_quat(a))
        self.rim_z = self.table_z + 2 * h
        self.radius = float(np.mean(self.BALL_RADIUS))
        add_free_geom(
            self,
            spec,
            "ball",
            mujoco.mjtGeom.mjGEOM_SPHERE,
            (self.radius, 0, 0),
            0.08,
            (*self.center[:2], self.rim_z + self.seat_height(self.radius)),
            rgba=self.BALL_RGBA,
            friction=self.BALL_FRICTION,
            solref=SOFT_SOLREF,
        )

    def bind(self, model: mujoco.MjModel, scene) -> None:
        super().bind(model, scene)
        # the tumbler's compiled mass and inertia: each episode scales these (never the last
        # episode's values), so an episode does not depend on the ones before it
        glass = self.objects["glass"].body_id
        self._glass_mass = float(model.body_mass[glass])
        self._glass_inertia = model.body_inertia[glass].copy()

    def seat_height(self, radius: float) -> float:
        """Height (m) of the ball's centre above the rim when it rests in the mouth."""
        return math.sqrt(max(radius**2 - self.GLASS_INNER**2, 0.0))

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        xy = self.center[:2] + rng.uniform(-0.03, 0.03, 2)
        glass = self.objects["glass"]
        mass = float(rng.uniform(*self.GLASS_MASS))
        model.body_mass[glass.body_id] = mass
        model.body_inertia[glass.body_id] = self._glass_inertia * (mass / self._glass_mass)
        glass.set_pose(
            data,
            (*xy, self.table_z + self.GLASS_HALF_HEIGHT + 0.0005),
            yaw_quat(float(rng.uniform(0, 2 * math.pi))),
        )
        self.rim_z = self.table_z + 2 * self.GLASS_HALF_HEIGHT + 0.0005
        self.radius = float(rng.uniform(*self.BALL_RADIUS))
        ball = self.objects["ball"]
        set_sphere(model, ball, self.radius, float(rng.uniform(*self.BALL_MASS)))
        ball.set_pose(data, (*xy, self.rim_z + self.seat_height(self.radius) + 0.001))
        self.commit_model_edits(model)

    def constraint_parts(self, model: mujoco.MjModel, data: mujoco.MjData) -> dict[str, bool]:
        return {"rest_stays_put": self.stays_put(data, ("glass",))}

    def environment_state(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        """Pose (7) of the glass and of the ball, then the ball's radius."""
        return np.concatenate([super().environment_state(model, data), [self.radius]]).astype(np.float32)


# --- PizzaBoxOnBox ----------------------------------------------------------------------------------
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
    hold_steps = 10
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


# --- RodAcrossBlocks ----------------------------------------------------------------------------------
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
    hold_steps = 10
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


# --- PotLid -------------------------------------------------------------------------------------------
@register_task
class PotLid(_StaysPut, LiftHoldTask):
    """Take the lid off a pot without moving the pot.

    **Scene.** Near (0.5, 0): a pot (radius 9 cm, 12 cm high, 1.2 kg) standing on the table;
    its lid (a disc overhanging the rim by 1 cm, with a knob at its centre) lies on it.

    **Randomization.** Pot position +-3 cm; lid radius 9.8-10.4 cm, thickness 0.8-1.0 cm, mass
    0.25-0.45 kg, offset on the pot +-4 mm, yaw free; knob radius 1.8-2.1 cm, height 4.0-4.6 cm.

    **Success rule.** The lid rises ``success_height`` = 0.10 m above its rest height while a
    gripper geom touches it, for ``hold_steps`` = 10 consecutive steps; constraint
    ``rest_stays_put``: the pot never moves more than 1.5 cm nor tilts more than 10 deg.
    ``info``: ``is_success``, ``lift``, ``lifted``, ``held``, ``held_steps``, ``constraint_ok``,
    ``rest_stays_put``.

    **Gripper strategies.** suction: seal on the flat lid face beside the knob, the cup's
    housing clear of the knob, and lift slowly, the lid tilting a little about the seal
    (``seal_beside_knob``);
    parallel jaw, three finger, soft: the lid is far wider than any opening, so close on the
    knob from above, the fingertips stopping above the lid's face (``pinch_knob``); dexterous:
    the same on the knob, at the hand's power-grasp height, on its palm's centre line
    (``hand_on_knob``).
    """

    name = "PotLid"
    category = "stacked"
    gripper_types = ALL_TYPES
    instruction_templates = (
        "take the lid off the pot",
        "lift the lid from the pot and leave the pot where it stands",
    )
    gripper_instructions = {
        "suction": "seal on the lid's flat face beside the knob and lift it off",
        **dict.fromkeys(
            FINGERED_TYPES,
            "close on the lid's knob from above and lift the lid off",
        ),
    }
    success_height = 0.10
    hold_steps = 10
    max_episode_steps = 180
    home_tcp = (0.5, 0.0, 0.34)
    target = "lid"
    # measured with bench/bench_expert_success.py (20 episodes on franka_panda, 5 on the others);
    # the Inspire hand keeps the dexterous type here
    unsupported_cells = refuse_cells(
        ("shadow_hand",),
        ("*",),
        "its grasp on the knob is very sensitive to height: no height tried reached 90 % (17/20 on franka_panda, 14-15/20 on the other arms)",
    )
    POT_RADIUS = 0.09
    POT_HALF_HEIGHT = 0.06
    POT_MASS = 1.2
    #: object parameters (the ``novel`` variant overrides them): the lid's radius, half
    #: thickness and mass ranges, the knob's radius and half-height ranges, colours, friction
    LID_RADIUS = (0.098, 0.104)
    LID_HALF_THICK = (0.004, 0.005)
    LID_MASS = (0.25, 0.45)
    KNOB_RADIUS = (0.018, 0.021)
    KNOB_HALF_HEIGHT = (0.020, 0.023)
    LID_RGBA = (0.55, 0.6, 0.62, 1.0)
    KNOB_RGBA = (0.12, 0.12, 0.12, 1.0)
    LID_FRICTION = (0.9, 0.005, 0.0001)
    variants = {
        "novel": {
            "LID_RADIUS": (0.092, 0.096),
            "LID_HALF_THICK": (0.005, 0.006),
            "LID_MASS": (0.28, 0.38),
            "KNOB_RADIUS": (0.015, 0.017),
            "KNOB_HALF_HEIGHT": (0.022, 0.025),
            "LID_RGBA": (0.7, 0.35, 0.2, 1.0),
            "KNOB_RGBA": (0.85, 0.8, 0.7, 1.0),
            "LID_FRICTION": (0.8, 0.005, 0.0001),
        }
    }
    variant_descriptions = {
        "train": "a steel lid: diameter 19.6-20.8 cm, 0.8-1.0 cm thick, 0.25-0.45 kg, with a black "
        "knob 3.6-4.2 cm wide and 4.0-4.6 cm tall",
        "novel": "a smaller, thicker enamel lid: diameter 18.4-19.2 cm, 1.0-1.2 cm thick, 0.28-0.38 kg, "
        "with a slimmer, taller cream knob 3.0-3.4 cm wide and 4.4-5.0 cm tall",
    }

    def build(self, spec: mujoco.MjSpec, layout: SceneLayout) -> None:
        self.center = layout.workspace_center
        self.table_z = layout.table_top_z
        add_free_geom(
            self,
            spec,
            "pot",
            mujoco.mjtGeom.mjGEOM_CYLINDER,
            (self.POT_RADIUS, self.POT_HALF_HEIGHT, 0.0),
            self.POT_MASS,
            self.center + np.array([0, 0, self.POT_HALF_HEIGHT]),
            rgba=(0.35, 0.38, 0.42, 1.0),
        )
        self.rim_z = self.table_z + 2 * self.POT_HALF_HEIGHT
        self.lid_radius = float(np.mean(self.LID_RADIUS))
        self.lid_half = float(np.mean(self.LID_HALF_THICK))
        self.knob_radius = float(np.mean(self.KNOB_RADIUS))
        self.knob_half = float(np.mean(self.KNOB_HALF_HEIGHT))
        lid = add_free_body(self, spec, "lid", (*self.center[:2], self.rim_z + self.lid_half))
        add_object_geom(
            lid,
            "lid_disc",
            mujoco.mjtGeom.mjGEOM_CYLINDER,
            (self.lid_radius, self.lid_half, 0),
            (0, 0, 0),
            0.3,
            self.LID_RGBA,
            self.LID_FRICTION,
        )
        add_object_geom(
            lid,
            "lid_knob",
            mujoco.mjtGeom.mjGEOM_CYLINDER,
            (self.knob_radius, self.knob_half, 0),
            (0, 0, self.lid_half + self.knob_half),
            0.02,
            self.KNOB_RGBA,
            self.LID_FRICTION,
        )

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        xy = self.center[:2] + rng.uniform(-0.03, 0.03, 2)
        self.objects["pot"].set_pose(data, (*xy, self.table_z + self.POT_HALF_HEIGHT + 0.0005))
        self.rim_z = self.table_z + 2 * self.POT_HALF_HEIGHT + 0.0005
        lid = self.objects["lid"]
        self.lid_radius = float(rng.uniform(*self.LID_RADIUS))
        self.lid_half = float(rng.uniform(*self.LID_HALF_THICK))
        self.knob_radius = float(rng.uniform(*self.KNOB_RADIUS))
        self.knob_half = float(rng.uniform(*self.KNOB_HALF_HEIGHT))
        disc, knob = (find_geom(model, n) for n in ("lid_disc", "lid_knob"))
        set_cylinder_size(model, disc, self.lid_radius, self.lid_half)
        set_cylinder_size(model, knob, self.knob_radius, self.knob_half)
        knob_z = self.lid_half + self.knob_half
        model.geom_pos[knob] = (0.0, 0.0, knob_z)
        mass = float(rng.uniform(*self.LID_MASS))
        knob_mass = 0.04
        set_body_inertia(
            model,
            lid.body_id,
            [
                (
                    mass - knob_mass,
                    (0, 0, 0),
                    cylinder_inertia(mass - knob_mass, self.lid_radius, self.lid_half),
                ),
                (knob_mass, (0, 0, knob_z), cylinder_inertia(knob_mass, self.knob_radius, self.knob_half)),
            ],
        )
        off = rng.uniform(-0.004, 0.004, 2)
        lid.set_pose(
            data,
            (*(xy + off), self.rim_z + self.lid_half + 0.0005),
            yaw_quat(float(rng.uniform(0, 2 * math.pi))),
        )
        self.commit_model_edits(model)

    @property
    def knob_top_offset(self) -> float:
        """Height (m) of the knob's top above the lid body's origin (the disc's centre)."""
        return self.lid_half + 2 * self.knob_half

    def constraint_parts(self, model: mujoco.MjModel, data: mujoco.MjData) -> dict[str, bool]:
        return {"rest_stays_put": self.stays_put(data, ("pot",))}

    def environment_state(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        """Pose (7) of the pot and of the lid, then the lid's radius and half thickness and the
        knob's radius and half height."""
        sizes = [self.lid_radius, self.lid_half, self.knob_radius, self.knob_half]
        return np.concatenate([super().environment_state(model, data), sizes]).astype(np.float32)


# --- StackedPlates ------------------------------------------------------------------------------------
@register_task
class StackedPlates(_StaysPut, LiftHoldTask):
    """Take the top plate off a stack of plates without dragging the plates below.

    **Scene.** A stand (a static block, 10 cm high, 24 x 12 cm top) at (0.46, 0); on it two
    plates (radius 11 cm, 1.6 cm thick, 0.45 kg) and the target, a thick melamine plate, flush
    on top: no edge of it sticks out to take hold of, and it is far wider than any opening.

    **Randomization.** Lower plates' offsets +-4 mm; target radius 10.2-10.8 cm, thickness
    2.0-2.4 cm, mass 0.15-0.3 kg, offset +-1 cm (x) and 0-1.5 cm (y) towards a random side.

    **Success rule.** The top plate rises ``success_height`` = 0.10 m above its rest height while
    a gripper geom touches it, for ``hold_steps`` = 10 consecutive steps; constraint
    ``rest_stays_put``: the two lower plates never move more than 1.5 cm nor tilt more than
    10 deg (a push that drags the stack fails). ``info``: ``is_success``, ``lift``, ``lifted``,
    ``held``, ``held_steps``, ``constraint_ok``, ``rest_stays_put``.

    **Gripper strategies.** suction: seal at the plate's centre and lift slowly
    (``suction_top``); parallel jaw, three finger, soft, dexterous: slide the plate along the
    stack until it overhangs the plates below by 4.5 cm, then pinch the overhang from the side,
    closing axis vertical (``slide_to_edge_side_grasp``).
    """

    name = "StackedPlates"
    category = "stacked"
    gripper_types = ALL_TYPES
    instruction_templates = (
        "take the top plate off the stack",
        "lift the uppermost plate from the pile, leaving the others",
    )
    gripper_instructions = {
        "suction": "seal on the top plate's centre and lift it",
        **dict.fromkeys(
            FINGERED_TYPES,
            "slide the top plate over the stack's edge, then pinch the overhang from the side and lift it",
        ),
    }
    success_height = 0.10
    hold_steps = 10
    max_episode_steps = 300
    home_tcp = (0.45, 0.0, 0.38)
    target = "plate"
    # measured with bench/bench_expert_success.py (20 episodes on franka_panda, 5 on the others);
    # the Inspire hand keeps the dexterous type here
    unsupported_cells = refuse_cells(
        ("shadow_hand",),
        ("*",),
        "its curling fingers push the plate back onto the stack; the hook's fingertips hit the plates below (0/20 on every arm, hook 0/10)",
    )
    STAND_CENTER = (0.46, 0.0)
    STAND_HALF = (0.12, 0.06)
    STAND_HEIGHT = 0.10
    LOWER_RADIUS = 0.11
    LOWER_HALF_THICK = 0.008
    #: object parameters (the ``novel`` variant overrides them): the top plate's radius, half
    #: thickness and mass ranges, colour, friction
    PLATE_RADIUS = (0.102, 0.108)
    PLATE_HALF_THICK = (0.010, 0.012)
    PLATE_MASS = (0.15, 0.3)
    PLATE_RGBA = (0.9, 0.85, 0.7, 1.0)
    PLATE_FRICTION = (0.5, 0.005, 0.0001)
    variants = {
        "novel": {
            "PLATE_RADIUS": (0.096, 0.100),
            "PLATE_HALF_THICK": (0.0115, 0.0135),
            "PLATE_MASS": (0.22, 0.32),
            "PLATE_RGBA": (0.3, 0.5, 0.75, 1.0),
            "PLATE_FRICTION": (0.45, 0.005, 0.0001),
        }
    }
    variant_descriptions = {
        "train": "a cream melamine plate: diameter 20.4-21.6 cm, 2.0-2.4 cm thick, 0.15-0.3 kg, friction 0.5",
        "novel": "a smaller, thicker, heavier blue bowl-plate: diameter 19.2-20 cm, 2.3-2.7 cm thick, "
        "0.22-0.32 kg, friction 0.45",
    }

    def build(self, spec: mujoco.MjSpec, layout: SceneLayout) -> None:
        top = layout.table_top_z + self.STAND_HEIGHT
        self.stand_top_z = top
        stand = spec.worldbody.add_body(name="stand", pos=[*self.STAND_CENTER, top - self.STAND_HEIGHT / 2])
        add_static_box(stand, "stand_geom", (*self.STAND_HALF, self.STAND_HEIGHT / 2), (0, 0, 0), STAND_RGBA)
        z = top
        for i in range(2):
            add_free_geom(
                self,
                spec,
                f"lower{i}",
                mujoco.mjtGeom.mjGEOM_CYLINDER,
                (self.LOWER_RADIUS, self.LOWER_HALF_THICK, 0.0),
                0.45,
                (*self.STAND_CENTER, z + self.LOWER_HALF_THICK),
                rgba=(0.92, 0.92, 0.9, 1.0),
                friction=(0.9, 0.005, 0.0001),
            )
            z += 2 * self.LOWER_HALF_THICK
        self.support_top_z = z
        r, h = float(np.mean(self.PLATE_RADIUS)), float(np.mean(self.PLATE_HALF_THICK))
        add_free_geom(
            self,
            spec,
            "plate",
            mujoco.mjtGeom.mjGEOM_CYLINDER,
            (r, h, 0.0),
            0.2,
            (*self.STAND_CENTER, z + h),
            rgba=self.PLATE_RGBA,
            friction=self.PLATE_FRICTION,
            solref=SOFT_SOLREF,
        )
        self.half_size = np.array([r, r, h])
        self.edge_side = 1.0
        self.support_edge = (
            self.STAND_CENTER[1] - self.LOWER_RADIUS,
            self.STAND_CENTER[1] + self.LOWER_RADIUS,
        )

    def stand_edge_y(self, side: float | None = None) -> float:
        """y of the lower plates' outer edge on ``side`` (on the plate's centre line), at the start."""
        s = self.edge_side if side is None else side
        return self.support_edge[1 if s > 0 else 0]

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        z = self.stand_top_z
        edges = []
        for i in range(2):
            off = rng.uniform(-0.004, 0.004, 2)
            c = np.array(self.STAND_CENTER) + off
            self.objects[f"lower{i}"].set_pose(data, (*c, z + self.LOWER_HALF_THICK + 0.0005))
            edges.append((c[1] - self.LOWER_RADIUS, c[1] + self.LOWER_RADIUS))
            z += 2 * self.LOWER_HALF_THICK + 0.0005
        self.support_edge = (min(e[0] for e in edges), max(e[1] for e in edges))
        self.support_top_z = z
        r = float(rng.uniform(*self.PLATE_RADIUS))
        h = float(rng.uniform(*self.PLATE_HALF_THICK))
        plate = self.objects["plate"]
        set_cylinder(model, plate, r, h, float(rng.uniform(*self.PLATE_MASS)))
        self.half_size = np.array([r, r, h])
        self.edge_side = side = 1.0 if rng.uniform() < 0.5 else -1.0
        p = (
            self.STAND_CENTER[0] + float(rng.uniform(-0.01, 0.01)),
            self.STAND_CENTER[1] + side * float(rng.uniform(0.0, 0.015)),
            z + h + 0.0005,
        )
        plate.set_pose(data, p)
        self.commit_model_edits(model)

    def constraint_parts(self, model: mujoco.MjModel, data: mujoco.MjData) -> dict[str, bool]:
        return {"rest_stays_put": self.stays_put(data, ("lower0", "lower1"))}

    def environment_state(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        """Pose (7) of the two lower plates and of the top plate, then its radius and half thickness."""
        return np.concatenate([super().environment_state(model, data), self.half_size[1:]]).astype(np.float32)
