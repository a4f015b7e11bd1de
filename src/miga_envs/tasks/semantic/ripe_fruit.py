"""``miga/RipeFruit-v0``: lift a ripe tomato without bruising it: the task and its expert strategies."""

from __future__ import annotations

import math

import mujoco
import numpy as np

from miga_envs.experts.base import Actuate, Expert, register_strategy
from miga_envs.experts.primitives import (
    command_for_half_gap,
    down_mat,
    pinch_mat,
    tip_reach,
    top_pick_phases,
    yaw_near,
)
from miga_envs.registration import register_task
from miga_envs.tasks.base import LiftHoldTask, SceneLayout
from miga_envs.tasks.helpers import add_free_geom, set_sphere
from miga_envs.tasks.semantic.shared import (
    HAND_GENTLE_FORCE,
    SPHERE,
    ForceLimitedClose,
    HandGentleClose,
    RampGrip,
    _approach_descend,
    _lift_hold,
    gentle_lift_phases,
)


@register_task
class RipeFruit(LiftHoldTask):
    """Lift a ripe tomato without bruising it (``miga/RipeFruit-v0``).

    **Scene.** A ripe tomato (a sphere, radius 3.0-3.5 cm, 0.07-0.12 kg, red) lies on the table
    (rolling friction keeps it from drifting); two sturdy green limes (radius 2.6 cm, 0.08 kg)
    lie 10-13 cm from it.

    **Randomization.** Position x in 0.46-0.54 m, y in -0.05..0.05 m; radius and mass as above;
    bruise force 35-40 N; the limes at random angles around it.

    **Success rule** (reported in ``info``): ``lifted`` (the tomato's centre 0.10 m above its rest
    height) and ``held`` for ``hold_steps`` = 10 consecutive control steps, and the tomato is not
    bruised throughout the episode: ``max_grip_force`` (largest total normal force of the
    gripper's contacts on the tomato, sampled every control step since the reset) stays at or
    below ``bruise_force`` (constraint ``not_bruised``); ``grip_force`` is the current value,
    ``bruised`` whether the record went over the limit.

    **Gripper strategies.** A soft gripper closes at full pressure round the equator
    (``soft_full_close``): its compliant fingers saturate below the bruise force. The rigid
    three-finger gripper squeezes with hundreds of N at full command, so it closes step by step
    at the equator until a light grip force is reached and keeps that command
    (``force_limited_close``). A hand cups the tomato from above and curls its synergy by force
    feedback to a light grip (``hand_gentle_cage``): it has no aperture table or grip stiffness to
    plan with, only the force it feels. Not supported: parallel jaws (the small jaws open to 6-7
    cm, hardly wider than the tomato: coming down round it they land on it and press 200-540 N:
    Koch and SO-101 jaws 0/20, OpenArm 16/20) and suction (the vacuum's 40-80 N holding force
    reaches or exceeds the bruise force).
    """

    name = "RipeFruit"
    category = "semantic"
    gripper_types = ("three_finger", "soft", "dexterous")
    success_height = 0.10
    max_episode_steps = 250
    target = "fruit"
    N_LIMES = 2
    #: object parameters (the ``novel`` variant overrides them): radius, mass and bruise-force
    #: ranges (N), colour, friction (sliding, torsional, rolling)
    RADIUS = (0.030, 0.035)
    MASS = (0.07, 0.12)
    BRUISE_FORCE = (35.0, 40.0)
    FRUIT_RGBA = (0.85, 0.15, 0.1, 1.0)
    FRUIT_FRICTION = (1.0, 0.005, 0.0005)
    variants = {
        "novel": {
            "RADIUS": (0.034, 0.037),
            "MASS": (0.10, 0.14),
            "BRUISE_FORCE": (36.0, 41.0),
            "FRUIT_RGBA": (0.95, 0.6, 0.35, 1.0),
            "FRUIT_FRICTION": (0.85, 0.005, 0.0005),
        }
    }
    variant_descriptions = {
        "train": "a red tomato: radius 3.0-3.5 cm, 0.07-0.12 kg, bruise force 35-40 N, friction 1.0",
        "novel": "a larger, heavier orange peach: radius 3.4-3.7 cm, 0.10-0.14 kg, bruise force 36-41 N, friction 0.85",
    }
    instruction_templates = (
        "pick up the ripe tomato gently without bruising it",
        "lift the ripe fruit without squeezing it",
    )
    gripper_instructions = {
        "three_finger": "close at the tomato's equator step by step until a light grip force is reached, then lift it",
        "soft": "close the compliant fingers round the tomato at full pressure and lift it",
        "dexterous": "cup the tomato in the hand and curl the fingers by feel to a light grip, then lift it",
    }

    def build(self, spec: mujoco.MjSpec, layout: SceneLayout) -> None:
        self.top_z = layout.table_top_z
        c = layout.workspace_center
        r = self.RADIUS[1]
        add_free_geom(
            self,
            spec,
            "fruit",
            SPHERE,
            (r, 0, 0),
            0.1,
            (c[0], c[1], self.top_z + r),
            rgba=self.FRUIT_RGBA,
            friction=self.FRUIT_FRICTION,
        )
        for i in range(self.N_LIMES):
            add_free_geom(
                self,
                spec,
                f"lime{i}",
                SPHERE,
                (0.026, 0, 0),
                0.08,
                (c[0] + 0.12, c[1] + 0.06 * i, self.top_z + 0.026),
                rgba=(0.35, 0.65, 0.2, 1.0),
                friction=(1.0, 0.005, 0.0005),
            )

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        xy = np.array([0.5 + rng.uniform(-0.04, 0.04), rng.uniform(-0.05, 0.05)])
        r = rng.uniform(*self.RADIUS)
        mass = rng.uniform(*self.MASS)
        self.bruise_force = float(rng.uniform(*self.BRUISE_FORCE))
        self.radius = r
        fruit = self.objects["fruit"]
        set_sphere(model, fruit, r, mass)
        self.commit_model_edits(model)
        fruit.set_pose(data, (*xy, self.top_z + r + 0.0005))
        start = rng.uniform(-math.pi, math.pi)
        for i in range(self.N_LIMES):
            ang = start + i * rng.uniform(0.6 * math.pi, 1.4 * math.pi)
            d = rng.uniform(0.10, 0.13)
            lxy = xy + d * np.array([math.cos(ang), math.sin(ang)])
            self.objects[f"lime{i}"].set_pose(data, (*lxy, self.top_z + 0.026 + 0.0005))

    def grip_force(self, model, data) -> float:
        return self.contacts.normal_force(data, self.objects["fruit"].body_id)

    def reset_trackers(self, model, data) -> None:
        self.max_force = self.grip_force(model, data)

    def update_trackers(self, model, data) -> None:
        self.max_force = max(self.max_force, self.grip_force(model, data))

    def constraint_parts(self, model, data) -> dict[str, bool]:
        return {"not_bruised": not self.max_force > self.bruise_force}

    def report_parts(self, model, data) -> dict:
        return {
            "grip_force": float(self.grip_force(model, data)),
            "max_grip_force": float(self.max_force),
            "bruise_force": float(self.bruise_force),
            "bruised": bool(self.max_force > self.bruise_force),
        }


def _fruit_plan(ex: Expert, z_min: float):
    p = ex.obj_pos("fruit")
    R = pinch_mat(down_mat(yaw_near(ex, 0.0, math.pi)), ex.profile.opposition_axis)
    z = max(p[2] - ex.table_top_z, z_min)
    return R, np.array([p[0], p[1], ex.table_top_z + z])


@register_strategy(
    "RipeFruit",
    "force_limited_close",
    ("three_finger",),
    "close at the equator step by step until a light grip force is reached, hold that command, lift",
)
def fruit_gentle(ex: Expert):
    prof = ex.profile
    r = ex.task.radius
    R, grasp = _fruit_plan(ex, tip_reach(ex) + 0.004)
    pre = command_for_half_gap(prof, r + 0.006)
    close = ForceLimitedClose(
        "gentle_close",
        pre,
        prof.gentle_force,
        contact_cmd=command_for_half_gap(prof, r),
        description="close at the equator until a light grip force is reached",
    )
    return [
        *_approach_descend(ex, grasp, R, pre, "tomato, fingers pre-shaped just wider than it"),
        *gentle_lift_phases(ex, grasp, R, close, noun="tomato"),
    ]


@register_strategy(
    "RipeFruit",
    "soft_full_close",
    ("soft",),
    "close the compliant fingers round the equator at full pressure: they cannot squeeze hard enough to bruise",
)
def fruit_soft(ex: Expert):
    prof = ex.profile
    R, grasp = _fruit_plan(ex, prof.tip_depth + 0.002)
    return [
        *_approach_descend(ex, grasp, R, prof.open_cmd, "tomato, fingers vented"),
        RampGrip(
            "inflate", prof.open_cmd, prof.close_cmd, 10, description="raise the pressure over half a second"
        ),
        Actuate("grasp", prof.close_cmd, description="full pressure: the fingers wrap the tomato softly"),
        *_lift_hold(grasp, R, prof.close_cmd, prof.lift_speed, "tomato"),
    ]


@register_strategy(
    "RipeFruit",
    "hand_gentle_cage",
    ("dexterous",),
    "cup the tomato in the open hand, curl the fingers by force feedback to a light grip, lift",
)
def fruit_hand(ex: Expert):
    prof = ex.profile
    # the hand's power-grasp cup: its offset from the tomato's centre (never below the centre:
    # the fingers close under the equator), the fingertips allowed 1 cm below the table's
    # virtual floor (which clamps them)
    dx, dz = prof.power_offset
    p = ex.obj_pos("fruit")
    R = down_mat(yaw_near(ex, 0.0, math.pi))
    z = max(p[2] + max(dz, 0.0), ex.table_top_z + prof.reach_depth - 0.01)
    grasp = np.array([p[0], p[1], z]) + dx * R[:, 0]
    close = HandGentleClose("gentle_close", HAND_GENTLE_FORCE, description="curl the fingers to a light grip")
    return [
        *_approach_descend(ex, grasp, R, prof.open_cmd, "tomato, hand open"),
        *gentle_lift_phases(ex, grasp, R, close, noun="tomato"),
    ]


@register_strategy(
    "RipeFruit",
    "naive_full_close",
    ("three_finger", "dexterous"),
    "baseline: an ordinary top pinch at full grip force",
    default=False,
)
def fruit_naive(ex: Expert):
    R, grasp = _fruit_plan(ex, tip_reach(ex) + 0.004)
    return top_pick_phases(ex, grasp, R, 0.15)
