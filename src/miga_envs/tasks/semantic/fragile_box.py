"""``miga/FragileBox-v0``: lift a fragile box without crushing it: the task and its expert strategies."""

from __future__ import annotations

import math

import mujoco
import numpy as np

from miga_envs.experts.base import Actuate, Expert, Hold, MoveTo, register_strategy
from miga_envs.experts.primitives import (
    approach_descend_phases,
    command_for_half_gap,
    down_mat,
    lift_hold_phases,
    tip_reach,
    yaw_near,
)
from miga_envs.gripper_types import FINGERED_TYPES
from miga_envs.registration import register_task
from miga_envs.tasks.base import LiftHoldTask, SceneLayout, box_inertia, refuse_cells, set_box_half_size
from miga_envs.tasks.helpers import rot2, yaw_quat
from miga_envs.tasks.semantic.shared import (
    GENTLE_LIFT_SPEED,
    HAND_GENTLE_FORCE,
    ForceLimitedClose,
    HandGentleClose,
    RampGrip,
    _naive_top,
    _z,
    gentle_lift_phases,
)


@register_task
class FragileBox(LiftHoldTask):
    """Lift a fragile box without crushing it (``miga/FragileBox-v0``).

    **Scene.** A light, fragile box (an egg carton: 4-4.8 cm wide, 4.4-5.6 cm high, 40-100 g,
    pale yellow) and a sturdy distractor box (grey, 4.5 cm, 300 g) 11-14 cm to its side.

    **Strategies.** A soft gripper closes at full pressure: its compliant fingers saturate at
    about 20-30 N on this box, under the crush force. A rigid gripper (parallel jaw, three
    fingers) at full command squeezes with 140-470 N and crushes it, so it closes slowly, stops
    when its fingers touch and settles on a light grip force (a force-controlled gripper's
    gentle grasp), then lifts slowly. A dexterous hand at full command squeezes with 45-75 N;
    it has no aperture table or grip stiffness to plan a close with, so it cages the box and
    curls its synergy by force feedback alone until a light grip force is reached. Suction is not
    supported (the vacuum's 40-80 N holding force reaches or exceeds the crush force).

    **Randomization.** Position x in 0.46-0.54 m, y in -0.05..0.05 m, yaw -pi/4..pi/4; sizes and
    mass as above; crush force 35-40 N; the distractor on a random side.

    **Success rule** (reported in ``info``): ``lifted`` (box 0.10 m above its rest height) and
    ``held`` for ``hold_steps`` = 10 consecutive control steps, and the box is not crushed
    throughout the episode: ``max_grip_force`` (largest total normal force of the gripper's contacts
    on the box, sampled every control step since the reset) stays at or below ``crush_force``;
    ``grip_force`` is the current value, ``crushed`` whether the record went over the limit.
    """

    name = "FragileBox"
    # tabletop arms: not the SO-101: its soft fingers succeed (20/20) but its jaws do not keep
    # the gentle grip through the lift (0/20) (`bench/bench_expert_success.py --tasks
    # FragileBox --platforms so101 --episodes 20`, tasks opened to so101 for the measurement)
    category = "semantic"
    gripper_types = FINGERED_TYPES
    success_height = 0.10
    max_episode_steps = 250
    target = "fragile"
    # the tabletop arms' jaws with their provisional (unmeasured) grasp values never keep the gentle
    # grip through the lift (bench/bench_expert_success.py --tasks FragileBox: 0/20 on franka_panda,
    # 0/5 on the other arms, also on the code before the suite grew)
    unsupported_cells = refuse_cells(
        ("so101_jaw", "koch_jaw", "openarm_gripper"),
        ("*",),
        "the force-limited close with this jaw's provisional grasp values drops or crushes the box (0/20)",
    )
    #: object parameters (the ``novel`` variant overrides them): the fragile box's half-size
    #: ranges (x, y, z), mass range, crush-force range (N), colour, friction
    FRAGILE_HALF = ((0.020, 0.024), (0.020, 0.024), (0.022, 0.028))
    FRAGILE_MASS = (0.04, 0.10)
    CRUSH_FORCE = (35.0, 40.0)
    FRAGILE_RGBA = (0.97, 0.88, 0.55, 1.0)
    FRAGILE_FRICTION = (1.0, 0.005, 0.0001)
    variants = {
        "novel": {
            "FRAGILE_HALF": ((0.017, 0.020), (0.017, 0.020), (0.028, 0.033)),
            "FRAGILE_MASS": (0.03, 0.07),
            "CRUSH_FORCE": (36.0, 41.0),
            "FRAGILE_RGBA": (0.75, 0.88, 0.97, 1.0),
            "FRAGILE_FRICTION": (0.85, 0.005, 0.0001),
        }
    }
    variant_descriptions = {
        "train": "a pale-yellow egg box: 4-4.8 x 4-4.8 x 4.4-5.6 cm, 0.04-0.10 kg, crush force 35-40 N, friction 1.0",
        "novel": "a slimmer, taller pale-blue pastry box: 3.4-4 x 3.4-4 x 5.6-6.6 cm, 0.03-0.07 kg, "
        "crush force 36-41 N, friction 0.85",
    }
    instruction_templates = (
        "gently pick up the fragile egg box without crushing it",
        "lift the fragile box gently, do not squeeze it",
    )
    gripper_instructions = {
        **dict.fromkeys(
            ("parallel_jaw", "three_finger"),
            "close step by step until a light grip force is reached, then hold that command and lift the box",
        ),
        "soft": "close the compliant fingers at full pressure (they cannot squeeze hard enough to crush the box) and lift it",
        "dexterous": "cage the box in the open hand, curl the fingers by feel to a light grip and lift it",
    }

    def build(self, spec: mujoco.MjSpec, layout: SceneLayout) -> None:
        self.top_z = layout.table_top_z
        c = layout.workspace_center
        self.add_free_box(
            spec,
            "fragile",
            (0.022, 0.022, 0.025),
            0.06,
            (c[0], c[1], self.top_z + 0.03),
            rgba=self.FRAGILE_RGBA,
            friction=self.FRAGILE_FRICTION,
        )
        self.add_free_box(
            spec,
            "distractor",
            (0.0225, 0.0225, 0.0225),
            0.3,
            (c[0], c[1] + 0.12, self.top_z + 0.03),
            rgba=(0.45, 0.45, 0.48, 1.0),
        )

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        xy = np.array([0.5 + rng.uniform(-0.04, 0.04), rng.uniform(-0.05, 0.05)])
        yaw = rng.uniform(-math.pi / 4, math.pi / 4)
        half = np.array([rng.uniform(*r) for r in self.FRAGILE_HALF])
        mass = rng.uniform(*self.FRAGILE_MASS)
        self.crush_force = float(rng.uniform(*self.CRUSH_FORCE))
        side = 1.0 if rng.uniform() < 0.5 else -1.0
        gap = rng.uniform(0.11, 0.14)
        d_yaw = rng.uniform(-math.pi / 4, math.pi / 4)
        self.box_half = half
        obj = self.objects["fragile"]
        set_box_half_size(model, obj.geom_ids[0], half)
        model.body_mass[obj.body_id] = mass
        model.body_inertia[obj.body_id] = box_inertia(mass, half)
        self.commit_model_edits(model)
        obj.set_pose(data, (*xy, self.top_z + half[2] + 0.0005), yaw_quat(yaw))
        d = self.objects["distractor"]
        dxy = xy + rot2(0.0) @ np.array([0.0, side * gap])
        d.set_pose(data, (*dxy, self.top_z + 0.0225 + 0.0005), yaw_quat(d_yaw))

    def grip_force(self, model, data) -> float:
        return self.contacts.normal_force(data, self.objects["fragile"].body_id)

    def reset_trackers(self, model, data) -> None:
        self.max_force = self.grip_force(model, data)

    def update_trackers(self, model, data) -> None:
        self.max_force = max(self.max_force, self.grip_force(model, data))

    def constraint_parts(self, model, data) -> dict[str, bool]:
        return {"not_crushed": not self.max_force > self.crush_force}

    def report_parts(self, model, data) -> dict:
        return {
            "grip_force": float(self.grip_force(model, data)),
            "max_grip_force": float(self.max_force),
            "crush_force": float(self.crush_force),
            "crushed": bool(self.max_force > self.crush_force),
        }


def _fragile_plan(ex: Expert):
    t = ex.task
    prof = ex.profile
    p = ex.obj_pos("fragile")
    half = t.box_half
    yaw_b = math.atan2(ex.obj_mat("fragile")[1, 0], ex.obj_mat("fragile")[0, 0])
    # closing axis across the narrower horizontal side
    yaw, across = (yaw_b, half[0]) if half[0] <= half[1] else (yaw_b + math.pi / 2, half[1])
    yaw = yaw_near(ex, yaw, math.pi)
    z = max(p[2] - ex.table_top_z, tip_reach(ex) + 0.004)
    if prof.gripper_type == "soft":
        z = max(p[2] - ex.table_top_z, prof.tip_depth + 0.002)
    grasp = np.array([p[0], p[1], _z(ex, z)])
    above = grasp + np.array([0, 0, 0.10])
    return down_mat(yaw), grasp, above, across


@register_strategy(
    "FragileBox",
    "soft_full_close",
    ("soft",),
    "close the compliant fingers at full pressure: they cannot squeeze hard enough to crush",
)
def fragile_soft(ex: Expert):
    prof = ex.profile
    R, grasp, above, _ = _fragile_plan(ex)
    return [
        *approach_descend_phases(
            above,
            grasp,
            R,
            prof.open_cmd,
            approach_description="move above the fragile box, fingers vented",
            descend_description="lower the fingers around the box",
            descend_speed=0.015,
        ),
        RampGrip(
            "inflate", prof.open_cmd, prof.close_cmd, 10, description="raise the pressure over half a second"
        ),
        Actuate("grasp", prof.close_cmd, description="full pressure: the fingers wrap the box softly"),
        *lift_hold_phases(
            grasp + np.array([0, 0, 0.15]),
            R,
            prof.close_cmd,
            prof.lift_speed,
            lift_description="lift the box",
            hold_description="hold the box without squeezing harder",
        ),
    ]


@register_strategy(
    "FragileBox",
    "force_limited_close",
    ("parallel_jaw", "three_finger"),
    "close step by step until a light grip force is reached, then hold that command and lift",
)
def fragile_gentle(ex: Expert):
    prof = ex.profile
    R, grasp, above, across = _fragile_plan(ex)
    pre = command_for_half_gap(prof, across + 0.004)

    def held_cmd(e: Expert) -> float:
        return float(e.memory.get("gentle_cmd", prof.close_cmd))

    class _HoldGentle(Hold):
        def step(self, e: Expert):
            self.keep = held_cmd(e)
            return super().step(e)

    class _LiftGentle(MoveTo):
        def step(self, e: Expert):
            self.grip = held_cmd(e)
            return super().step(e)

    return [
        *approach_descend_phases(
            above,
            grasp,
            R,
            pre,
            approach_description="move above the fragile box, fingers pre-shaped just wider than it",
            descend_description="lower the fingers around the box, centred on it",
            descend_speed=0.015,
            descend_tol=0.0015,
            settle=3,
        ),
        ForceLimitedClose(
            "gentle_close",
            pre,
            prof.gentle_force,  # well under the smallest crush force (35 N)
            contact_cmd=command_for_half_gap(prof, across),
            description="close until a light grip force is reached",
        ),
        _LiftGentle(
            "lift",
            grasp + np.array([0, 0, 0.15]),
            R,
            grip=None,
            speed=GENTLE_LIFT_SPEED,
            tol=0.005,
            max_steps=80,
            role="lift",
            description="lift the box with the light grip",
        ),
        _HoldGentle("hold", 14, description="hold the box with the light grip"),
    ]


@register_strategy(
    "FragileBox",
    "hand_gentle_cage",
    ("dexterous",),
    "cage the box in the open hand, curl the fingers by force feedback to a light grip, lift",
)
def fragile_hand(ex: Expert):
    prof = ex.profile
    R, grasp, _, _ = _fragile_plan(ex)
    above = grasp + np.array([0, 0, 0.10])
    return [
        *approach_descend_phases(
            above,
            grasp,
            R,
            prof.open_cmd,
            approach_description="move above the fragile box, hand open",
            descend_description="lower the open hand round the box, the palm just clear of its top",
            settle=3,
        ),
        *gentle_lift_phases(
            ex,
            grasp,
            R,
            HandGentleClose(
                "gentle_close", HAND_GENTLE_FORCE, description="curl the fingers to a light grip"
            ),
        ),
    ]


@register_strategy(
    "FragileBox",
    "naive_full_close",
    ("parallel_jaw", "three_finger"),
    "baseline: an ordinary top pinch at full grip force",
    default=False,
)
def fragile_naive(ex: Expert):
    R, grasp, _, _ = _fragile_plan(ex)
    return _naive_top(ex, "fragile", grasp, math.atan2(R[1, 0], R[0, 0]))
