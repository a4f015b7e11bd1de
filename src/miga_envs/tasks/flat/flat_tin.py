"""``miga/FlatTin-v0``: lift a round biscuit tin from the table: the task and its expert strategies."""

from __future__ import annotations

import math

import mujoco
import numpy as np

from miga_envs.experts.base import Expert, register_strategy
from miga_envs.experts.primitives import down_mat, nearest_equivalent_yaw, top_pick_phases, yaw_of_mat
from miga_envs.registration import register_task
from miga_envs.tasks.base import LiftHoldTask, SceneLayout
from miga_envs.tasks.helpers import add_free_geom, set_cylinder, tilt_deg, yaw_quat


@register_task
class FlatTin(LiftHoldTask):
    """Lift a round biscuit tin from the table.

    **Scene.** A flat round tin (a short cylinder, lid up) stands on the table near the
    workspace centre.

    **Randomization.** Radius 4.4-4.6 cm, half height 1.6-2.0 cm, mass 0.15-0.30 kg, yaw (a
    round tin: irrelevant), position +-4 cm (x, y) around (0.5, 0).

    **Success rule.** The tin's centre rises ``success_height`` = 0.12 m above its rest height
    while a gripper geom touches it, for ``hold_steps`` = 10 consecutive control steps;
    constraint ``stays_level``: its lid never tilts more than 30 deg (the biscuits slide).
    ``info``: ``is_success``, ``lift``, ``lifted``, ``held``, ``held_steps``, ``constraint_ok``,
    ``stays_level``.

    **Gripper strategies.** suction: seal on the middle of the lid (``suction_lid``); three
    finger, soft: spread the fingers around the rim and close from just above the tin's middle
    (``envelop_rim``): the Robotiq 3F opens 15.5 cm, the soft gripper 10 cm. Not supported:
    parallel jaw: at 8.8-9.2 cm across, the tin is wider than a Franka Hand's 8 cm or a
    2F-85's 8.6 cm opening (``tests/tasks/test_flat_household.py`` closes a Franka Hand on
    it: no lift); dexterous: the Shadow hand's power synergy does not cage a 3-4 cm high disc
    this wide (0/3 at each of 9 grasp offsets tried, on a first 9.2-9.8 cm tin).
    """

    name = "FlatTin"
    category = "flat"
    gripper_types = ("three_finger", "soft", "suction")
    instruction_templates = (
        "pick up the biscuit tin",
        "lift the round tin off the table",
    )
    gripper_instructions = {
        "suction": "seal on the middle of the tin's lid and lift it",
        "three_finger": "spread the fingers around the tin's rim, close them and lift it level",
        "dexterous": "span the lid with the hand, curl the fingers under the rim and lift it level",
    }
    success_height = 0.12
    max_episode_steps = 160
    target = "tin"
    RADIUS = (0.044, 0.046)
    HALF_HEIGHT = (0.016, 0.020)
    MASS = (0.15, 0.30)
    RGBA = (0.2, 0.35, 0.65, 1.0)
    FRICTION = (0.8, 0.005, 0.0001)
    variants = {
        "novel": {
            "RADIUS": (0.0435, 0.0455),
            "HALF_HEIGHT": (0.022, 0.026),
            "MASS": (0.20, 0.35),
            "RGBA": (0.75, 0.15, 0.15, 1.0),
            "FRICTION": (0.7, 0.005, 0.0001),
        }
    }
    variant_descriptions = {
        "train": "a blue biscuit tin: 8.8-9.2 cm across, 3.2-4.0 cm high, 0.15-0.30 kg, friction 0.8",
        "novel": "a red sweets tin: 8.7-9.1 cm across, 4.4-5.2 cm high, 0.20-0.35 kg, friction 0.7",
    }

    def build(self, spec: mujoco.MjSpec, layout: SceneLayout) -> None:
        self.center = layout.workspace_center
        self.table_z = layout.table_top_z
        self.radius, self.half_height = self.RADIUS[1], self.HALF_HEIGHT[1]
        add_free_geom(
            self,
            spec,
            "tin",
            mujoco.mjtGeom.mjGEOM_CYLINDER,
            (self.radius, self.half_height, 0),
            0.2,
            self.center + np.array([0, 0, self.half_height]),
            rgba=self.RGBA,
            friction=self.FRICTION,
        )

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        r = float(rng.uniform(*self.RADIUS))
        hh = float(rng.uniform(*self.HALF_HEIGHT))
        mass = float(rng.uniform(*self.MASS))
        xy = self.center[:2] + rng.uniform(-0.04, 0.04, 2)
        tin = self.objects["tin"]
        set_cylinder(model, tin, r, hh, mass)
        self.commit_model_edits(model)
        self.radius, self.half_height = r, hh
        tin.set_pose(data, (*xy, self.table_z + hh + 0.0005), yaw_quat(float(rng.uniform(-math.pi, math.pi))))

    def constraint_parts(self, model: mujoco.MjModel, data: mujoco.MjData) -> dict[str, bool]:
        return {"stays_level": tilt_deg(self.objects["tin"].quat(data)) <= 30.0}

    def environment_state(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        """Tin pose (7), radius, half height."""
        o = self.objects["tin"]
        return np.concatenate([o.pos(data), o.quat(data), [self.radius, self.half_height]]).astype(np.float32)


def _tin_pick(ex: Expert, lid: bool) -> list:
    """Top-down grasp of the tin: a cup on the middle of the lid (``lid``), or fingers spread
    round the rim closing from just above the tin's middle."""
    t = ex.task
    p = ex.obj_pos("tin")
    pr = ex.profile
    R = down_mat(nearest_equivalent_yaw(0.0, yaw_of_mat(ex.tcp_mat), pr.yaw_period))
    if lid:
        z = p[2] + t.half_height + pr.grasp_z_offset
    else:
        z = max(p[2] + 0.004, t.table_z + pr.reach_depth + 0.004)
    return top_pick_phases(ex, np.array([p[0], p[1], z]), R, lift=0.16, approach_height=0.08)


@register_strategy("FlatTin", "suction_lid", ("suction",), "seal the cup on the middle of the tin's lid")
def flattin_suction(ex: Expert):
    return _tin_pick(ex, lid=True)


@register_strategy(
    "FlatTin",
    "envelop_rim",
    ("three_finger", "soft"),
    "spread the fingers around the tin's rim and close from above its middle",
)
def flattin_envelop(ex: Expert):
    return _tin_pick(ex, lid=False)
