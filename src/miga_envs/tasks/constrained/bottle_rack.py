"""``miga/BottleRack-v0``: lift a bottle lying in the two cradles of a rack: the task and its expert
strategies.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from miga_envs.experts.base import Expert, register_strategy
from miga_envs.experts.primitives import (
    down_mat,
    fixed_jaw_shift,
    most_reachable,
    top_grasp_height,
    top_pick_phases,
)
from miga_envs.gripper_types import ALL_TYPES
from miga_envs.registration import register_task
from miga_envs.tasks.base import LiftHoldTask, SceneLayout, set_box_half_size
from miga_envs.tasks.constrained.shared import FINGERS, UP
from miga_envs.tasks.helpers import add_free_geom, add_static_box, quat_mul, set_cylinder, yaw_quat


@register_task
class BottleRack(LiftHoldTask):
    """Lift a bottle lying in the two cradles of a rack (``miga/BottleRack-v0``).

    **Scene.** A static rack (two cradles 15-17 cm apart, each a pair of blocks 4-5 cm high that
    the bottle rests between, like a wine rack) holds a long cylinder (a wine bottle or rolling
    pin: 6-6.8 cm across, 24-26 cm long) lying on its side; its ends lie in the cradles and its
    middle hangs free 3-4 cm above the table. The cylinder is longer than any gripper's aperture
    and its ends are boxed in by the cradles, so every grasp goes across its middle, between the
    cradles, and must fit there.

    **Strategies.** A suction cup seals on the top line of the cylinder's middle; finger grippers
    close across the diameter there, the closing axis perpendicular to the axis; a dexterous hand
    turns its fingers across the cylinder, palm on top, and curls them under it into the free
    space below (the cradles leave room for the palm between them).

    **Randomization.** Rack centre x in 0.47-0.53 m, y in -0.05..0.05 m, yaw +-0.5 rad about the
    y axis; bottle radius 3.0-3.4 cm, half length 12-13 cm, mass 0.2-0.4 kg; cradle spacing
    (centre to centre) 15-17 cm; cradle height 4-5 cm.

    **Success rule** (reported in ``info``): ``lifted`` (bottle centre 0.10 m above its rest height)
    and ``held`` for ``hold_steps`` = 10 consecutive control steps; constraint ``stays_level``:
    the bottle's axis stays within 30 deg of horizontal (tipping one end out of its cradle first
    breaks it).
    """

    name = "BottleRack"
    fixture_body = "rack"
    category = "constrained"
    gripper_types = ALL_TYPES
    success_height = 0.10
    max_episode_steps = 250
    target = "bottle"
    instruction_templates = (
        "lift the bottle out of the rack",
        "take the bottle lying in the rack and raise it",
    )
    gripper_instructions = {
        **dict.fromkeys(
            ("parallel_jaw", "three_finger", "soft"),
            "close across the bottle's middle between the cradles, closing axis across its axis, and lift it",
        ),
        "suction": "seal on the top line of the bottle's middle and lift it level out of the cradles",
        "dexterous": "lay the palm on the bottle's middle, curl the fingers under it and lift it level",
    }

    BLOCK_HALF = (0.008, 0.008)
    #: the blocks' inner edges lie this many radii off the bottle's axis
    CRADLE_REACH = 0.7
    #: object parameters (the ``novel`` variant overrides them): radius, half-length and mass
    #: ranges, colour, friction
    RADIUS = (0.030, 0.034)
    HALF_LENGTH = (0.12, 0.13)
    MASS = (0.20, 0.40)
    BOTTLE_RGBA = (0.15, 0.4, 0.2, 1.0)
    BOTTLE_FRICTION = (1.0, 0.005, 0.002)
    variants = {
        "novel": {
            "RADIUS": (0.027, 0.030),
            "HALF_LENGTH": (0.125, 0.135),
            "MASS": (0.30, 0.45),
            "BOTTLE_RGBA": (0.55, 0.35, 0.2, 1.0),
            "BOTTLE_FRICTION": (0.8, 0.005, 0.0001),
        }
    }
    variant_descriptions = {
        "train": "a green bottle: 6-6.8 cm across, 24-26 cm long, 0.20-0.40 kg, friction 1.0",
        "novel": "a slimmer, longer wooden rolling pin: 5.4-6 cm across, 25-27 cm long, 0.30-0.45 kg, friction 0.8",
    }

    BLOCKS = ("rack_a_pos", "rack_a_neg", "rack_b_pos", "rack_b_neg")

    def build(self, spec: mujoco.MjSpec, layout: SceneLayout) -> None:
        self.top_z = layout.table_top_z
        c = layout.workspace_center
        self.fixture = spec.worldbody.add_body(name="rack", pos=[c[0], c[1], self.top_z])
        for n in self.BLOCKS:
            add_static_box(self.fixture, n, (0.01, 0.01, 0.01), (0.0, 0.0, 0.01), rgba=(0.55, 0.4, 0.25, 1.0))
        add_free_geom(
            self,
            spec,
            "bottle",
            mujoco.mjtGeom.mjGEOM_CYLINDER,
            (0.032, 0.125, 0.0),
            0.3,
            (c[0], c[1], self.top_z + 0.08),
            rgba=self.BOTTLE_RGBA,
            friction=self.BOTTLE_FRICTION,
        )

    def bind(self, model: mujoco.MjModel, scene) -> None:
        super().bind(model, scene)
        self.fixture_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "rack")
        self.block_ids = {n: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, n) for n in self.BLOCKS}
        # rolling friction: a nudged bottle does not roll out of its cradles
        model.geom_condim[int(self.objects["bottle"].geom_ids[0])] = 6

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        center = np.array([0.5 + rng.uniform(-0.03, 0.03), rng.uniform(-0.05, 0.05)])
        yaw = float(rng.uniform(-0.5, 0.5))  # rack frame: y along the bottle
        r = float(rng.uniform(*self.RADIUS))
        hl = float(rng.uniform(*self.HALF_LENGTH))
        mass = float(rng.uniform(*self.MASS))
        spacing = float(rng.uniform(0.15, 0.17))
        block_h = float(rng.uniform(0.04, 0.05))
        rho = self.CRADLE_REACH * r  # the bottle rests on the blocks' inner top edges, this far off its axis
        bx, by = self.BLOCK_HALF
        self.rack_center, self.rack_yaw, self.radius, self.half_length = center, yaw, r, hl
        self.cradle_spacing, self.block_height = spacing, block_h
        model.body_pos[self.fixture_id] = (*center, self.top_z)
        model.body_quat[self.fixture_id] = yaw_quat(yaw)
        for n, g in self.block_ids.items():
            along = (spacing / 2) * (1.0 if n.startswith("rack_a") else -1.0)
            across = (rho + bx) * (1.0 if n.endswith("pos") else -1.0)
            model.geom_pos[g] = (across, along, block_h / 2)
            set_box_half_size(model, g, (bx, by, block_h / 2))
        bottle = self.objects["bottle"]
        set_cylinder(model, bottle, r, hl, mass)
        self.commit_model_edits(model)
        z = self.top_z + block_h + math.sqrt(r * r - rho * rho)
        # body z (the cylinder axis) along the rack's y: a quarter turn about x, then the yaw
        q_lie = np.array([math.cos(math.pi / 4), math.sin(math.pi / 4), 0.0, 0.0])
        bottle.set_pose(data, (*center, z + 0.0005), quat_mul(yaw_quat(yaw), q_lie))

    def axis(self, data: mujoco.MjData) -> np.ndarray:
        """The bottle's axis (unit, world frame)."""
        m = np.zeros(9)
        mujoco.mju_quat2Mat(m, self.objects["bottle"].quat(data))
        return m.reshape(3, 3)[:, 2]

    def constraint_parts(self, model, data) -> dict[str, bool]:
        tilt = math.degrees(math.asin(min(1.0, abs(float(self.axis(data)[2])))))
        return {"stays_level": tilt <= 30.0}


#: lift speed (m per control step) at most, for the long bottle
BOTTLE_LIFT_SPEED = 0.01
#: a hand's grasp centre moves this much further along its fingers for a raised cylinder (m)
UNDERCURL_SHIFT = 0.025


def _bottle_grasp(ex: Expert, above_center: float, along: float = 0.0) -> list:
    """Top-down grasp of the bottle's middle, the tcp x axis (a gripper's closing axis, a hand's
    finger direction) across the bottle's axis."""
    t = ex.task
    p = ex.obj_pos("bottle")
    along = along + fixed_jaw_shift(ex.profile, t.radius)
    a = t.axis(ex.env.data)
    yaw = math.atan2(a[1], a[0]) + math.pi / 2
    cands = [down_mat(yaw + k * math.pi) for k in (0, 1, -1)]
    gs = [np.array([p[0], p[1], p[2] + above_center]) + along * R[:, 0] for R in cands]
    k = most_reachable(ex.env, gs[0] + 0.08 * UP, cands)
    # lifted slowly: the long bottle's inertia otherwise twists it out of small jaws (the SO-101
    # jaw at its own 2 cm per step: 9/20)
    speed = min(ex.profile.lift_speed, BOTTLE_LIFT_SPEED)
    return top_pick_phases(ex, gs[k], cands[k], lift=0.15, approach_height=0.08, lift_speed=speed)


@register_strategy(
    "BottleRack",
    "seal_top_line",
    ("suction",),
    "seal the cup on the top line of the bottle's middle and lift it level",
)
def rack_suction(ex: Expert):
    t = ex.task
    z = top_grasp_height(ex.profile, 0.0, t.radius, 0.0)
    return _bottle_grasp(ex, z)


@register_strategy(
    "BottleRack",
    "pinch_across_middle",
    FINGERS,
    "close across the bottle's diameter at its middle, between the cradles",
)
def rack_pinch(ex: Expert):
    return _bottle_grasp(ex, 0.0)


@register_strategy(
    "BottleRack",
    "palm_on_top_curl_under",
    ("dexterous",),
    "palm on the bottle's middle, fingers across it curling under into the free space",
)
def rack_hand(ex: Expert):
    # the hand's power-grasp offset, shifted further towards the fingertips: the fingers curling
    # under a raised cylinder draw it back towards the thumb (centred on the offset alone, the
    # Shadow hand pushes the bottle out of the cradles in 3 of 8 episodes)
    dx, dz = ex.profile.power_offset
    return _bottle_grasp(ex, dz, along=dx + UNDERCURL_SHIFT)


@register_strategy(
    "BottleRack",
    "pinch_along_axis",
    FINGERS,
    "baseline: close along the bottle's axis, as on a short object (longer than the aperture)",
    default=False,
)
def rack_naive(ex: Expert):
    p = ex.obj_pos("bottle")
    a = ex.task.axis(ex.env.data)
    R = down_mat(math.atan2(a[1], a[0]))
    return top_pick_phases(ex, np.array(p), R, lift=0.15, approach_height=0.08)
