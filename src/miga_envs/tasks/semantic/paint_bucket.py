"""``miga/PaintBucket-v0``: lift a paint bucket by its bail handle, never touching the bucket: the task
and its expert strategies.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from miga_envs.collision import POROUS_CONAFFINITY, POROUS_CONTYPE
from miga_envs.experts.base import Actuate, Expert, register_strategy
from miga_envs.experts.primitives import down_mat, tip_reach, top_pick_phases, yaw_near
from miga_envs.gripper_types import FINGERED_TYPES
from miga_envs.registration import register_task
from miga_envs.tasks.base import LiftHoldTask, SceneLayout, set_box_half_size
from miga_envs.tasks.helpers import (
    add_free_body,
    add_object_geom,
    cylinder_inertia,
    find_geom,
    set_body_inertia,
    set_cylinder_size,
    yaw_quat,
)
from miga_envs.tasks.semantic.shared import BOX, CYLINDER, _approach_descend, _lift_hold


@register_task
class PaintBucket(LiftHoldTask):
    """Lift a paint bucket by its bail handle, never touching the bucket (``miga/PaintBucket-v0``).

    **Scene.** A paint bucket (radius 5.5-6 cm, 6.5-7.5 cm high, 0.25-0.40 kg, smeared with wet
    paint) stands on the table. Its bail handle stands upright: two flat ears on opposite
    sides of the rim and a round grip bar (radius 6-7 mm) 5.5-6.5 cm above the rim, joining them
    across the bucket's top.

    **Randomization.** Position x in 0.46-0.54 m, y in -0.05..0.05 m, yaw -pi..pi; sizes and mass
    as above.

    **Success rule** (reported in ``info``): ``lifted`` (the bucket's base 0.10 m above its rest
    height) and ``held`` (the gripper touches the bail) for ``hold_steps`` = 10 consecutive control
    steps, and ``bucket_contact`` (the gripper touched the bucket at some step since the reset)
    stays False throughout (constraint ``bucket_untouched``).

    **Gripper strategies.** Finger grippers (parallel jaw, three fingers, soft) close across the
    grip bar from above, closing axis across the bar, fingertips far above the rim; rigid pads
    on the bar's axis, soft fingers lower, so that their curled tips close under the bar (at the
    bar's height they slip off it: 2/5) (``pinch_bail``). A hand hooks the bar (``hook_bail``): palm down on the bar, fingers curled
    round it (both hands curl in the tcp x-z plane, so tcp x goes across the bar), the bucket
    hanging below. Not supported: suction: the bail (2 cm ears, a round 12-14 mm bar) is narrower
    than every cup (3.2-5 cm), so no lip can seal on it; the model gives the bail the collision
    bits of a porous surface (:data:`miga_envs.collision.POROUS_CONTYPE`), which no suction pad
    touches (``tests/tasks/test_semantic_household.py`` presses a cup on the bar: no lift).
    """

    name = "PaintBucket"
    category = "semantic"
    gripper_types = FINGERED_TYPES
    success_height = 0.10
    max_episode_steps = 250
    target = "bucket"
    EAR_HALF = (0.004, 0.010)  # half thickness (radial) and half width of an ear
    #: object parameters (the ``novel`` variant overrides them): bucket radius and height ranges,
    #: bar height above the rim, bar radius, bucket mass, colours, bail friction
    RADIUS = (0.055, 0.060)
    HEIGHT = (0.065, 0.075)
    BAR_RISE = (0.055, 0.065)
    BAR_RADIUS = (0.006, 0.007)
    MASS = (0.25, 0.40)
    BUCKET_RGBA = (0.85, 0.85, 0.9, 1.0)
    BAIL_RGBA = (0.2, 0.2, 0.22, 1.0)
    BAIL_FRICTION = (1.0, 0.005, 0.0001)
    variants = {
        "novel": {
            "RADIUS": (0.058, 0.063),
            "HEIGHT": (0.060, 0.068),
            "BAR_RISE": (0.060, 0.070),
            "BAR_RADIUS": (0.007, 0.008),
            "MASS": (0.20, 0.32),
            "BUCKET_RGBA": (0.3, 0.45, 0.85, 1.0),
            "BAIL_RGBA": (0.7, 0.7, 0.72, 1.0),
            "BAIL_FRICTION": (0.85, 0.005, 0.0001),
        }
    }
    variant_descriptions = {
        "train": "a white paint bucket: radius 5.5-6 cm, 6.5-7.5 cm high, 0.25-0.40 kg; a black bail, "
        "grip bar 1.2-1.4 cm thick 5.5-6.5 cm above the rim, friction 1.0",
        "novel": "a wider, lower blue bucket: radius 5.8-6.3 cm, 6.0-6.8 cm high, 0.20-0.32 kg; a steel "
        "bail, grip bar 1.4-1.6 cm thick 6-7 cm above the rim, friction 0.85",
    }
    instruction_templates = (
        "lift the paint bucket by its handle without touching the bucket",
        "pick up the bucket holding only its bail handle",
    )
    gripper_instructions = {
        **dict.fromkeys(
            ("parallel_jaw", "three_finger", "soft"),
            "close across the handle's grip bar from above and lift the bucket",
        ),
        "dexterous": "hook the fingers round the handle's grip bar, palm on top, and lift the bucket",
    }

    def build(self, spec: mujoco.MjSpec, layout: SceneLayout) -> None:
        self.top_z = layout.table_top_z
        c = layout.workspace_center
        body = add_free_body(self, spec, "bucket", (c[0], c[1], self.top_z))
        add_object_geom(body, "bucket_body", CYLINDER, (0.057, 0.035), (0, 0, 0.035), 0.3, self.BUCKET_RGBA)
        for side in ("left", "right"):
            add_object_geom(
                body, f"bail_ear_{side}", BOX, (0.004, 0.01, 0.035), (0, 0.06, 0.1), 0.005, self.BAIL_RGBA,
                self.BAIL_FRICTION,
            )  # fmt: skip
        bar = add_object_geom(
            body, "bail_bar", CYLINDER, (0.0065, 0.06), (0, 0, 0.13), 0.01, self.BAIL_RGBA, self.BAIL_FRICTION
        )
        bar.quat = [math.cos(math.pi / 4), math.sin(math.pi / 4), 0.0, 0.0]  # along the body's y axis

    def bind(self, model: mujoco.MjModel, scene) -> None:
        super().bind(model, scene)
        self.bucket_geom = find_geom(model, "bucket_body")
        self.ear_geoms = [find_geom(model, f"bail_ear_{s}") for s in ("left", "right")]
        self.bar_geom = find_geom(model, "bail_bar")
        self.bail_geoms = [*self.ear_geoms, self.bar_geom]
        # the bail is narrower than every suction cup (a 2 cm ear, a 12-16 mm round bar): no lip
        # can seal on it; modelled like a porous surface, which no suction pad touches
        for g in self.bail_geoms:
            model.geom_contype[g] = POROUS_CONTYPE
            model.geom_conaffinity[g] = POROUS_CONAFFINITY

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        xy = np.array([0.5 + rng.uniform(-0.04, 0.04), rng.uniform(-0.05, 0.05)])
        yaw = rng.uniform(-math.pi, math.pi)
        r = rng.uniform(*self.RADIUS)
        hh = rng.uniform(*self.HEIGHT) / 2
        rise = rng.uniform(*self.BAR_RISE)
        br = rng.uniform(*self.BAR_RADIUS)
        mass = rng.uniform(*self.MASS)
        et, ew = self.EAR_HALF
        bar_z = 2 * hh + rise
        # the ears: from 1 cm below the rim up to the bar, just outside the wall
        ear_lo = 2 * hh - 0.01
        ear_half_h = (bar_z - ear_lo) / 2
        self.radius, self.half_height, self.bar_z, self.bar_radius = r, hh, bar_z, br
        set_cylinder_size(model, self.bucket_geom, r, hh)
        model.geom_pos[self.bucket_geom] = (0, 0, hh)
        for g, s in zip(self.ear_geoms, (1.0, -1.0), strict=True):
            set_box_half_size(model, g, (ew, et, ear_half_h))
            model.geom_pos[g] = (0, s * (r + et + 0.001), ear_lo + ear_half_h)
        set_cylinder_size(model, self.bar_geom, br, r + 2 * et + 0.001)
        model.geom_pos[self.bar_geom] = (0, 0, bar_z)
        bucket = self.objects["bucket"]
        set_body_inertia(model, bucket.body_id, [(mass, (0, 0, hh), cylinder_inertia(mass, r, hh))])
        self.commit_model_edits(model)
        bucket.set_pose(data, (*xy, self.top_z + 0.0005), yaw_quat(yaw))

    def reset_trackers(self, model, data) -> None:
        self.bucket_contact = self.contacts.touches_geoms(data, [self.bucket_geom])

    def update_trackers(self, model, data) -> None:
        self.bucket_contact = self.bucket_contact or self.contacts.touches_geoms(data, [self.bucket_geom])

    def is_held(self, model, data) -> bool:
        return self.contacts.touches_geoms(data, self.bail_geoms)

    def constraint_parts(self, model, data) -> dict[str, bool]:
        return {"bucket_untouched": not self.bucket_contact}

    def report_parts(self, model, data) -> dict:
        return {"bucket_contact": bool(self.bucket_contact)}


def _bar_plan(ex: Expert):
    t = ex.task
    Rb = ex.obj_mat("bucket")
    bar = Rb[:2, 1] / np.linalg.norm(Rb[:2, 1])  # the grip bar lies along the body's y axis
    p = ex.obj_pos("bucket")
    return t, p, math.atan2(-bar[0], bar[1])  # yaw of the closing axis, across the bar


@register_strategy(
    "PaintBucket",
    "pinch_bail",
    ("parallel_jaw", "three_finger", "soft"),
    "close the fingers across the bail's grip bar from above (soft: tips under it), well above the rim, lift",
)
def bucket_pinch(ex: Expert):
    prof = ex.profile
    t, p, yaw = _bar_plan(ex)
    R = down_mat(yaw_near(ex, yaw, math.pi))
    # soft fingers hold with their curled tips: the tcp goes below the bar so the tips close
    # under it (rigid pads: the tcp on the bar's axis)
    dz = -(t.bar_radius + 0.005) if prof.gripper_type == "soft" else 0.0
    grasp = np.array([p[0], p[1], p[2] + t.bar_z + dz])
    return [
        *_approach_descend(ex, grasp, R, prof.open_cmd, "grip bar, closing axis across it"),
        Actuate("grasp_handle", prof.close_cmd, description="close across the grip bar"),
        *_lift_hold(grasp, R, prof.close_cmd, 0.010, "bucket by its handle"),
    ]


@register_strategy(
    "PaintBucket",
    "hook_bail",
    ("dexterous",),
    "hook the fingers round the bail's grip bar, palm on top, the bucket hanging below, lift",
)
def bucket_hook(ex: Expert):
    prof = ex.profile
    t, p, yaw = _bar_plan(ex)
    # a hook grasp (see wrap_handle): tcp x across the bar, the palm no higher than its
    # power-grasp height above the bar
    R = down_mat(yaw_near(ex, yaw, math.pi))
    dz = min(prof.power_offset[1], 0.0)
    grasp = np.array([p[0], p[1], p[2] + t.bar_z + dz])
    return [
        *_approach_descend(ex, grasp, R, prof.open_cmd, "grip bar, hand open"),
        Actuate("grasp_handle", prof.close_cmd, description="curl the fingers round the grip bar"),
        *_lift_hold(grasp, R, prof.close_cmd, prof.lift_speed, "bucket by its handle"),
    ]


@register_strategy(
    "PaintBucket",
    "naive_top_pick",
    FINGERED_TYPES,
    "baseline: the ordinary top-down pick across the bucket's body",
    default=False,
)
def bucket_naive(ex: Expert):
    t, p, yaw = _bar_plan(ex)
    z = max(p[2] + t.half_height, ex.table_top_z + tip_reach(ex) + 0.004)
    return top_pick_phases(
        ex, np.array([p[0], p[1], z]), down_mat(yaw_near(ex, yaw + math.pi / 2, math.pi)), 0.15
    )
