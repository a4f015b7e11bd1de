"""``miga/CupHolder-v0``: take a can out of a tight cup holder: the task and its expert strategies."""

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
    yaw_of_mat,
)
from miga_envs.registration import register_task
from miga_envs.tasks.base import LiftHoldTask, SceneLayout, set_box_half_size
from miga_envs.tasks.constrained.shared import FINGERS, HOLDER_RGBA, MIN_PAD_DEPTH, RIM_CLEARANCE, UP
from miga_envs.tasks.helpers import add_free_geom, add_static_box, rot2, set_cylinder, yaw_quat


@register_task
class CupHolder(LiftHoldTask):
    """Take a can out of a tight cup holder (``miga/CupHolder-v0``).

    **Scene.** A static ring (a 12-sided wall, 5.5-7 cm high, like a car's cup holder) stands on
    the table; an upright can (6-6.6 cm across, 11-12.4 cm tall) stands in it with only 4-6 mm
    between its side and the ring. The lower half of the can is out of every gripper's reach:
    fingers closed around the can's middle (where a top-down pinch of a free can goes) land on
    the ring's rim.

    **Strategies.** A suction cup seals on the can's flat lid and draws it straight up; finger
    grippers (parallel jaws, the three-finger gripper, the soft fingers) close across the
    exposed upper part with the fingertips held above the rim. (Dexterous hands are not
    supported: the Shadow hand's power synergy cages an object by tilting it against the palm,
    which an upright can held by the ring does not allow; it lifts no can, held or free.)

    **Randomization.** Holder centre x in 0.47-0.53 m, y in -0.05..0.05 m, yaw free; can radius
    3.0-3.3 cm, half height 5.5-6.2 cm, mass 0.15-0.35 kg; clearance 4-6 mm; ring height 5.5-7 cm.

    **Success rule** (reported in ``info``): ``lifted`` (can centre 0.10 m above its rest height)
    and ``held`` for ``hold_steps`` = 10 consecutive control steps; ``in_holder`` reports whether
    the can's bottom is still below the ring's rim.
    """

    name = "CupHolder"
    fixture_body = "holder"
    category = "constrained"
    gripper_types = ("parallel_jaw", "three_finger", "soft", "suction")
    success_height = 0.10
    max_episode_steps = 250
    target = "can"
    instruction_templates = (
        "take the can out of its holder",
        "lift the can up and out of the holder",
    )
    gripper_instructions = {
        **dict.fromkeys(
            ("parallel_jaw", "three_finger", "soft"),
            "close across the can's exposed top part with the fingertips above the holder's rim and lift it out",
        ),
        "suction": "seal on the can's lid and draw it straight up out of the holder",
    }

    SEGMENTS = 12
    #: ring height range (m)
    RING_HEIGHT = (0.055, 0.070)
    WALL_HALF_THICK = 0.005
    #: object parameters (the ``novel`` variant overrides them): can radius and half-height
    #: ranges, mass range, colour, friction
    RADIUS = (0.030, 0.033)
    HALF_HEIGHT = (0.055, 0.062)
    MASS = (0.15, 0.35)
    CAN_RGBA = (0.75, 0.1, 0.1, 1.0)
    CAN_FRICTION = (1.0, 0.005, 0.0001)
    variants = {
        "novel": {
            "RADIUS": (0.027, 0.030),
            "HALF_HEIGHT": (0.060, 0.066),
            "MASS": (0.25, 0.40),
            "CAN_RGBA": (0.15, 0.55, 0.3, 1.0),
            "CAN_FRICTION": (0.8, 0.005, 0.0001),
        }
    }
    variant_descriptions = {
        "train": "a red can: 6-6.6 cm across, 11-12.4 cm tall, 0.15-0.35 kg, friction 1.0",
        "novel": "a slimmer, taller green bottle-like can: 5.4-6 cm across, 12-13.2 cm tall, 0.25-0.40 kg, "
        "friction 0.8",
    }

    def build(self, spec: mujoco.MjSpec, layout: SceneLayout) -> None:
        self.top_z = layout.table_top_z
        c = layout.workspace_center
        self.fixture = spec.worldbody.add_body(name="holder", pos=[c[0], c[1], self.top_z])
        for i in range(self.SEGMENTS):
            add_static_box(
                self.fixture, f"holder_wall{i}", (0.01, 0.01, 0.01), (0.0, 0.0, 0.01), rgba=HOLDER_RGBA
            )
        add_free_geom(
            self,
            spec,
            "can",
            mujoco.mjtGeom.mjGEOM_CYLINDER,
            (0.031, 0.058, 0.0),
            0.25,
            (c[0], c[1], self.top_z + 0.06),
            rgba=self.CAN_RGBA,
            friction=self.CAN_FRICTION,
        )

    def bind(self, model: mujoco.MjModel, scene) -> None:
        super().bind(model, scene)
        self.fixture_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "holder")
        self.wall_ids = [
            mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"holder_wall{i}")
            for i in range(self.SEGMENTS)
        ]

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        center = np.array([0.5 + rng.uniform(-0.03, 0.03), rng.uniform(-0.05, 0.05)])
        yaw = rng.uniform(-math.pi, math.pi)
        radius = float(rng.uniform(*self.RADIUS))
        half_h = float(rng.uniform(*self.HALF_HEIGHT))
        mass = float(rng.uniform(*self.MASS))
        clearance = float(rng.uniform(0.004, 0.006))
        ring_h = float(rng.uniform(*self.RING_HEIGHT))
        inner = radius + clearance
        t = self.WALL_HALF_THICK
        # segments of a regular polygon whose inscribed circle is `inner` (a little longer: no gaps)
        half_len = (inner + 2 * t) * math.tan(math.pi / self.SEGMENTS) + 0.001
        self.holder_center, self.radius, self.half_height = center, radius, half_h
        self.inner_radius, self.ring_height = inner, ring_h
        model.body_pos[self.fixture_id] = (*center, self.top_z)
        model.body_quat[self.fixture_id] = yaw_quat(yaw)
        for i, g in enumerate(self.wall_ids):
            a = 2 * math.pi * i / self.SEGMENTS
            model.geom_pos[g] = ((inner + t) * math.cos(a), (inner + t) * math.sin(a), ring_h / 2)
            model.geom_quat[g] = yaw_quat(a)
            set_box_half_size(model, g, (t, half_len, ring_h / 2))
        can = self.objects["can"]
        set_cylinder(model, can, radius, half_h, mass)
        self.commit_model_edits(model)
        offset = rot2(rng.uniform(-math.pi, math.pi)) @ np.array([rng.uniform(0.0, clearance * 0.5), 0.0])
        can.set_pose(data, (*(center + offset), self.top_z + half_h + 0.0005), (1.0, 0.0, 0.0, 0.0))

    @property
    def rim_z(self) -> float:
        """World height of the ring's rim."""
        return self.top_z + self.ring_height

    def report_parts(self, model, data) -> dict:
        p = self.objects["can"].pos(data)
        inside = float(np.linalg.norm(p[:2] - self.holder_center)) < self.inner_radius + 0.01
        return {"in_holder": bool(inside and p[2] - self.half_height < self.rim_z)}


def _reachable_down(ex: Expert, pos, yaws) -> np.ndarray:
    """Of the top-down orientations with these yaws, the one the arm reaches best at ``pos``."""
    cands = [down_mat(y) for y in yaws]
    return cands[most_reachable(ex.env, pos, cands)]


@register_strategy(
    "CupHolder", "seal_on_lid", ("suction",), "seal the cup on the can's lid and draw it straight up"
)
def cupholder_suction(ex: Expert):
    t = ex.task
    p = ex.obj_pos("can")
    z = top_grasp_height(ex.profile, p[2], p[2] + t.half_height, ex.table_top_z)
    R = down_mat(yaw_of_mat(ex.tcp_mat))
    return top_pick_phases(ex, np.array([p[0], p[1], z]), R, lift=0.16, labels={"grasp": "seal"})


def _above_rim_z(ex: Expert) -> float:
    """tcp height of a top-down pinch whose fingertips (at any point of the stroke) stay above the
    holder's rim, and whose pads still reach ``MIN_PAD_DEPTH`` down the can."""
    t = ex.task
    pr = ex.profile
    top = ex.obj_pos("can")[2] + t.half_height
    z = t.rim_z + pr.reach_depth + RIM_CLEARANCE
    return min(max(z, top - 0.03), top - MIN_PAD_DEPTH + pr.reach_depth)


@register_strategy(
    "CupHolder",
    "pinch_above_rim",
    FINGERS,
    "close across the can's exposed top part, fingertips held above the holder's rim",
)
def cupholder_pinch(ex: Expert):
    p = ex.obj_pos("can")
    g = np.array([p[0], p[1], _above_rim_z(ex)])
    y0 = yaw_of_mat(ex.tcp_mat)
    R = _reachable_down(ex, g + 0.1 * UP, [y0, y0 + math.pi / 2, y0 - math.pi / 2])
    g = g + fixed_jaw_shift(ex.profile, ex.task.radius) * R[:, 0]
    return top_pick_phases(ex, g, R, lift=0.16)


@register_strategy(
    "CupHolder",
    "pinch_can_middle",
    FINGERS,
    "baseline: pinch the can at its middle, as if it stood free (the fingers land on the rim)",
    default=False,
)
def cupholder_naive(ex: Expert):
    p = ex.obj_pos("can")
    z = top_grasp_height(ex.profile, p[2], p[2] + ex.task.half_height, ex.table_top_z)
    return top_pick_phases(ex, np.array([p[0], p[1], z]), down_mat(yaw_of_mat(ex.tcp_mat)), lift=0.16)
