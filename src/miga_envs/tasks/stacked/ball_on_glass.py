"""``miga/BallOnGlass-v0``: take a ball resting in the mouth of a glass without knocking the glass
over: the task and its expert strategies.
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
    top_pick_phases,
    yaw_of_mat,
)
from miga_envs.gripper_types import ALL_TYPES
from miga_envs.registration import register_task
from miga_envs.tasks.base import LiftHoldTask, SceneLayout
from miga_envs.tasks.helpers import (
    SOFT_SOLREF,
    add_free_body,
    add_free_geom,
    add_object_geom,
    set_sphere,
    yaw_quat,
)
from miga_envs.tasks.stacked.shared import _StaysPut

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


def _ball_pick(ex: Expert, above_center: float, clearance: float = 0.004, along: float = 0.0) -> list:
    """A top-down grasp of the ball ``above_center`` over its centre, the fingertips kept
    ``clearance`` above the glass's rim (whatever the gripper's reach)."""
    t = ex.task
    p = ex.obj_pos("ball")
    yaw = nearest_equivalent_yaw(0.0, yaw_of_mat(ex.tcp_mat), ex.profile.yaw_period)
    R = down_mat(yaw)
    z = max(p[2] + above_center, t.rim_z + ex.profile.reach_depth + clearance)
    along += fixed_jaw_shift(ex.profile, t.radius)
    g = np.array([p[0], p[1], z]) + along * R[:, 0]
    return top_pick_phases(ex, g, R, lift=0.16, approach_height=0.08)


@register_strategy(
    "BallOnGlass",
    "pinch_equator",
    ("parallel_jaw",),
    "close the jaws across the ball at its equator, fingertips above the rim",
)
def ball_cup_pinch(ex: Expert):
    return _ball_pick(ex, 0.0)


@register_strategy(
    "BallOnGlass",
    "envelop_above_rim",
    ("three_finger", "soft"),
    "close the fingers round the ball from just above its equator, fingertips above the rim",
)
def ball_cup_envelop(ex: Expert):
    return _ball_pick(ex, 0.004)


@register_strategy(
    "BallOnGlass",
    "cup_from_above",
    ("dexterous",),
    "cup the ball from above with the palm, the fingers curling round it above the rim",
)
def ball_cup_hand(ex: Expert):
    dx, dz = ex.profile.power_offset
    # the hand's fingertips curl inwards below its tcp: keep them 1.2 cm above the rim
    return _ball_pick(ex, dz, clearance=0.012, along=dx)


def crown_press(radius: float, lip_radius: float) -> float:
    """How far (m) to press a cup's bellows onto a sphere's crown: the sphere falls away under
    the lip's edge by ``r - sqrt(r^2 - lip^2)``; less the lip's 3 mm sealing gap, at most 8 mm."""
    sag = radius - math.sqrt(max(radius * radius - lip_radius * lip_radius, 0.0))
    return min(max(sag - 0.003, 0.0), 0.008)


@register_strategy(
    "BallOnGlass",
    "seal_crown_pressed",
    ("suction",),
    "seal on the ball's crown, the bellows pressed down until the lip follows the sphere",
)
def ball_cup_suction(ex: Expert):
    pr = ex.profile
    p = ex.obj_pos("ball")
    r = float(ex.task.radius)
    g = np.array([p[0], p[1], p[2] + r + pr.grasp_z_offset - crown_press(r, 0.5 * pr.aperture)])
    return top_pick_phases(
        ex, g, down_mat(yaw_of_mat(ex.tcp_mat)), lift=0.16, approach_height=0.08, labels={"grasp": "seal"}
    )
