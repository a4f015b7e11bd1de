"""``miga/FlatCan-v0``: lift a can (a cylinder) lying on its side: the task and its expert strategies."""

from __future__ import annotations

import math

import mujoco
import numpy as np

from miga_envs.experts.base import Expert, register_strategy
from miga_envs.experts.primitives import (
    down_mat,
    nearest_equivalent_yaw,
    top_grasp_height,
    top_pick_phases,
    yaw_of_mat,
)
from miga_envs.gripper_types import ALL_TYPES
from miga_envs.registration import register_task
from miga_envs.tasks.base import FULL_SIZE_ARMS, LiftHoldTask, SceneLayout, refuse_cells
from miga_envs.tasks.helpers import add_free_geom, quat_mul, set_cylinder, yaw_quat


@register_task
class FlatCan(LiftHoldTask):
    """Lift a can (a cylinder) lying on its side.

    **Scene.** The can lies on the table near the workspace centre, its axis horizontal at a
    random yaw; rolling friction keeps it from rolling away on a nudge.

    **Randomization.** Radius 3.0-3.4 cm, length 12-15 cm, mass 0.15-0.35 kg, yaw +-60 deg,
    position +-4 cm (x, y) around (0.5, 0).

    **Success rule.** The can's centre rises ``success_height`` = 0.12 m above its rest height
    while a gripper geom touches it, for ``hold_steps`` = 10 consecutive steps; constraint
    ``stays_level``: the can's axis stays within 35 deg of horizontal (held by one end it would
    swing down and slip). ``info``: ``is_success``, ``lift``, ``lifted``, ``held``, ``held_steps``,
    ``constraint_ok``, ``stays_level``.

    **Gripper strategies.** parallel jaw, three finger, soft: close across the diameter at the
    can's middle, closing axis perpendicular to the can's axis (``pinch_across``): along the axis
    it is longer than any aperture; dexterous: a power grasp across the middle
    (``power_grasp``); suction: seal on the top line of the curved side at the middle
    (``suction_top_line``): only the lip pads along the axis touch.
    """

    name = "FlatCan"
    # tabletop arms: the SO-101 (its jaw, the Koch jaw, its soft fingers, its suction cup)
    # lifts the can: 20/20 each (`bench/bench_expert_success.py --tasks FlatCan --platforms
    # so101 --episodes 20`, tasks opened to so101 for the measurement)
    tabletop_platforms = ("so101",)
    category = "flat"
    gripper_types = ALL_TYPES
    instruction_templates = (
        "pick up the can lying on its side",
        "lift the fallen can",
    )
    gripper_instructions = {
        **dict.fromkeys(
            ("parallel_jaw", "three_finger", "soft"),
            "close across the can's diameter at its middle, the closing axis perpendicular to the can's axis, and lift it",
        ),
        "suction": "seal on the top line of the can's side and lift it",
        "dexterous": "wrap the hand around the can's middle and lift it",
    }
    success_height = 0.12
    max_episode_steps = 160
    target = "can"
    # the one-fixed-jaw tabletop jaws on the full-size arms (they hold it on the SO-101: 20/20):
    # the can slips out in the lift, franka_panda 7/20 (so101_jaw) and 9/20 (koch_jaw), xArm7 9/20
    # each (bench_expert_success.py --tasks FlatCan --episodes 20)
    unsupported_cells = refuse_cells(
        ("so101_jaw", "koch_jaw"),
        FULL_SIZE_ARMS,
        "on a full-size arm the can slips out of the one-fixed-jaw pinch in the lift (7-9/20)",
    )
    #: object parameters (the ``novel`` variant overrides them): radius, half length and mass
    #: ranges, colour, friction
    RADIUS = (0.030, 0.034)
    HALF_LENGTH = (0.06, 0.075)
    MASS = (0.15, 0.35)
    CAN_RGBA = (0.75, 0.1, 0.12, 1.0)
    CAN_FRICTION = (1.0, 0.005, 0.002)
    variants = {
        "novel": {
            "RADIUS": (0.028, 0.0305),
            "HALF_LENGTH": (0.078, 0.085),
            "MASS": (0.25, 0.40),
            "CAN_RGBA": (0.75, 0.78, 0.82, 1.0),
            "CAN_FRICTION": (0.8, 0.005, 0.002),
        }
    }
    variant_descriptions = {
        "train": "a red can: radius 3.0-3.4 cm, 12-15 cm long, 0.15-0.35 kg, friction 1.0",
        "novel": "a slim silver energy-drink can: radius 2.8-3.05 cm, 15.6-17 cm long, 0.25-0.40 kg, friction 0.8",
    }

    def build(self, spec: mujoco.MjSpec, layout: SceneLayout) -> None:
        self.center = layout.workspace_center
        self.table_z = layout.table_top_z
        self.radius, self.half_length = 0.032, 0.07
        # cylinder axis is the body z axis; lying: body turned by 90 deg about its x axis
        add_free_geom(
            self,
            spec,
            "can",
            mujoco.mjtGeom.mjGEOM_CYLINDER,
            (self.radius, self.half_length, 0),
            0.25,
            self.center + np.array([0, 0, self.radius]),
            rgba=self.CAN_RGBA,
        )

    def bind(self, model: mujoco.MjModel, scene) -> None:
        super().bind(model, scene)
        g = int(self.objects["can"].geom_ids[0])
        model.geom_condim[g] = 6  # rolling friction: a lying can does not roll away on a nudge
        model.geom_friction[g] = self.CAN_FRICTION

    def axis(self, data: mujoco.MjData) -> np.ndarray:
        """The can's axis (unit, world frame)."""
        q = self.objects["can"].quat(data)
        m = np.zeros(9)
        mujoco.mju_quat2Mat(m, q)
        return m.reshape(3, 3)[:, 2]

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        r = float(rng.uniform(*self.RADIUS))
        hl = float(rng.uniform(*self.HALF_LENGTH))
        mass = float(rng.uniform(*self.MASS))
        yaw = float(rng.uniform(-1, 1) * math.radians(60))
        xy = self.center[:2] + rng.uniform(-0.04, 0.04, 2)
        can = self.objects["can"]
        set_cylinder(model, can, r, hl, mass)
        self.radius, self.half_length = r, hl
        # body z (the axis) horizontal along yaw: turn z onto x (about y), then yaw about z
        q_lie = np.array([math.cos(math.pi / 4), 0.0, math.sin(math.pi / 4), 0.0])
        can.set_pose(data, (*xy, self.table_z + r + 0.0005), quat_mul(yaw_quat(yaw), q_lie))
        self.commit_model_edits(model)

    def constraint_parts(self, model: mujoco.MjModel, data: mujoco.MjData) -> dict[str, bool]:
        tilt = math.degrees(math.asin(min(1.0, abs(float(self.axis(data)[2])))))
        return {"stays_level": tilt <= 35.0}

    def environment_state(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        """Can pose (7), radius, half length."""
        o = self.objects["can"]
        return np.concatenate([o.pos(data), o.quat(data), [self.radius, self.half_length]]).astype(np.float32)


def _can_axis_yaw(ex: Expert) -> float:
    a = ex.task.axis(ex.env.data)
    return math.atan2(a[1], a[0])


def _can_pick(ex: Expert, above_center: float, clearance: float = 0.004, along: float = 0.0) -> list:
    t = ex.task
    p = ex.obj_pos("can")
    r = float(t.radius)
    yaw = nearest_equivalent_yaw(_can_axis_yaw(ex) + math.pi / 2, yaw_of_mat(ex.tcp_mat), math.pi)
    R = down_mat(yaw)
    z = top_grasp_height(ex.profile, p[2] + above_center, p[2] + r, t.table_z, clearance=clearance)
    if ex.profile.fingered:
        z = max(z, t.table_z + ex.profile.reach_depth + clearance)
    g = np.array([p[0], p[1], z]) + along * R[:, 0]
    return top_pick_phases(ex, g, R, lift=0.16, approach_height=0.08)


@register_strategy(
    "FlatCan",
    "pinch_across",
    ("parallel_jaw", "three_finger", "soft"),
    "close across the can's diameter at its middle, closing axis perpendicular to its axis",
)
def flatcan_pinch(ex: Expert):
    return _can_pick(ex, 0.0)


@register_strategy("FlatCan", "power_grasp", ("dexterous",), "wrap the hand around the can's middle")
def flatcan_power(ex: Expert):
    # the hand's power-grasp offset (see flatball_power)
    dx, dz = ex.profile.power_offset
    return _can_pick(ex, dz, clearance=-0.01, along=dx)


@register_strategy(
    "FlatCan", "suction_top_line", ("suction",), "seal the cup on the top line of the can's side"
)
def flatcan_suction(ex: Expert):
    return _can_pick(ex, 0.0)
