"""``miga/PotLid-v0``: take the lid off a pot without moving the pot: the task and its expert strategies."""

from __future__ import annotations

import math

import mujoco
import numpy as np

from miga_envs.experts.base import Expert, register_strategy
from miga_envs.experts.primitives import (
    CASE_LIFT_STEP,
    down_mat,
    nearest_equivalent_yaw,
    pinch_mat,
    top_grasp_height,
    top_pick_phases,
    yaw_of_mat,
)
from miga_envs.gripper_types import ALL_TYPES, FINGERED_TYPES
from miga_envs.registration import register_task
from miga_envs.tasks.base import LiftHoldTask, SceneLayout, refuse_cells
from miga_envs.tasks.helpers import (
    add_free_body,
    add_free_geom,
    add_object_geom,
    cylinder_inertia,
    find_geom,
    set_body_inertia,
    set_cylinder_size,
    yaw_quat,
)
from miga_envs.tasks.stacked.shared import _StaysPut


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


def _knob_center(ex: Expert) -> np.ndarray:
    t = ex.task
    return ex.obj_pos("lid") + ex.obj_mat("lid")[:, 2] * (t.lid_half + t.knob_half)


def _lid_top_z(ex: Expert) -> float:
    return float(ex.obj_pos("lid")[2] + ex.task.lid_half)


@register_strategy(
    "PotLid",
    "pinch_knob",
    ("parallel_jaw", "three_finger", "soft"),
    "close on the lid's knob from above, the fingertips stopping above the lid's face",
)
def lid_pinch_knob(ex: Expert):
    k = _knob_center(ex)
    z = max(float(k[2]), _lid_top_z(ex) + ex.profile.reach_depth + 0.004)
    yaw = nearest_equivalent_yaw(0.0, yaw_of_mat(ex.tcp_mat), ex.profile.yaw_period)
    return top_pick_phases(ex, np.array([k[0], k[1], z]), down_mat(yaw), lift=0.14, approach_height=0.08)


@register_strategy(
    "PotLid",
    "hand_on_knob",
    ("dexterous",),
    "close the hand on the lid's knob from above, at its grasp-centre offset, above the lid's face",
)
def lid_hand_knob(ex: Expert):
    pr = ex.profile
    # the power grasp's height offset, but not its offset along the fingers: that centres a
    # 5 cm object under the curling fingers, and a 4 cm knob placed there is missed by the
    # fingers (the Shadow hand: 0/20); on the palm's centre line the fingers close round it
    _, dz = pr.power_offset
    k = _knob_center(ex)
    z = max(float(k[2]) + dz, _lid_top_z(ex) + pr.reach_depth + 0.004)
    R = pinch_mat(down_mat(yaw_of_mat(ex.tcp_mat)), pr.opposition_axis)
    return top_pick_phases(ex, np.array([k[0], k[1], z]), R, lift=0.14, approach_height=0.08)


@register_strategy(
    "PotLid",
    "seal_beside_knob",
    ("suction",),
    "seal on the lid's flat face beside the knob (the knob is narrower than the lip) and lift slowly",
)
def lid_seal_beside(ex: Expert):
    t = ex.task
    pr = ex.profile
    lid = ex.obj_pos("lid")
    # beside the knob, towards the robot: the cup's housing (wider than its lip) clears the
    # knob by 8 mm
    d = t.knob_radius + max(pr.half_x, pr.half_y, 0.5 * pr.aperture) + 0.008
    toward = -lid[:2] / np.linalg.norm(lid[:2])
    top = _lid_top_z(ex)
    z = top_grasp_height(pr, top - t.lid_half, top, t.rim_z)
    g = np.array([lid[0] + d * toward[0], lid[1] + d * toward[1], z])
    return top_pick_phases(
        ex,
        g,
        down_mat(yaw_of_mat(ex.tcp_mat)),
        lift=0.14,
        approach_height=0.08,
        labels={"grasp": "seal"},
        lift_speed=CASE_LIFT_STEP,
    )
