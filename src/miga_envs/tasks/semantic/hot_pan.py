"""``miga/HotPan-v0``: lift a hot saucepan by its handle, never touching the pan: the task and its
expert strategies.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from miga_envs.experts.base import Actuate, Expert, register_strategy
from miga_envs.experts.primitives import down_mat, tip_reach, top_pick_phases, yaw_near
from miga_envs.gripper_types import ALL_TYPES
from miga_envs.registration import register_task
from miga_envs.tasks.base import LiftHoldTask, SceneLayout, box_inertia, set_box_half_size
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
class HotPan(LiftHoldTask):
    """Lift a hot saucepan by its handle, never touching the pan (``miga/HotPan-v0``).

    **Scene.** A small saucepan stands on the table: a low, wide pan (radius 6.5-7.5 cm, 3.6-4.4
    cm high, dark: hot) with a straight handle (13-15 cm long, 2.6-3.0 cm wide, 1.6-2.0 cm thick)
    sticking out of its rim, its top flush with the rim, so it floats 2-3 cm above the table.
    The pan carries most of the mass: a grasp on the handle has to carry its torque.

    **Randomization.** The handle's middle at x in 0.46-0.54 m, y in -0.06..0.06 m, the handle
    pointing anywhere (yaw -pi..pi), the pan behind it; sizes as above, pan mass 0.15-0.25 kg,
    handle mass 0.03-0.05 kg.

    **Success rule** (reported in ``info``): ``lifted`` (the saucepan's origin, the pan's centre on
    its base, 0.10 m above its rest height) and ``held`` (the gripper touches the handle) for
    ``hold_steps`` = 10 consecutive control steps, and ``pan_contact`` (the gripper touched the
    pan at some step since the reset) stays False throughout (constraint ``pan_untouched``).

    **Gripper strategies.** Parallel jaws, three fingers and soft fingers close across the
    handle close to the pan, fingers a finger's half width plus 1.5 cm clear of its wall
    (``pinch_handle_near_pan``); a suction cup seals on the handle's flat top face, its rim off
    the pan's rim (``suction_on_handle_top``); a hand hooks the handle (``wrap_handle``): palm on
    its top, fingers curled round it into the free space below it (both hands curl in the tcp
    x-z plane, so tcp x goes across the handle), its wide finger row set further out along the
    handle.
    """

    name = "HotPan"
    category = "semantic"
    gripper_types = ALL_TYPES
    success_height = 0.10
    max_episode_steps = 250
    target = "pan"
    #: object parameters (the ``novel`` variant overrides them): pan radius, pan height, handle
    #: half-size ranges (length, width, thickness), pan and handle mass ranges, colours, friction
    PAN_RADIUS = (0.065, 0.075)
    PAN_HEIGHT = (0.036, 0.044)
    HANDLE_HALF = ((0.065, 0.075), (0.013, 0.015), (0.008, 0.010))
    PAN_MASS = (0.15, 0.25)
    HANDLE_MASS = (0.03, 0.05)
    PAN_RGBA = (0.25, 0.25, 0.28, 1.0)
    HANDLE_RGBA = (0.55, 0.32, 0.18, 1.0)
    HANDLE_FRICTION = (1.0, 0.005, 0.0001)
    variants = {
        "novel": {
            "PAN_RADIUS": (0.060, 0.066),
            "PAN_HEIGHT": (0.038, 0.042),
            "HANDLE_HALF": ((0.068, 0.076), (0.012, 0.0135), (0.008, 0.010)),
            "PAN_MASS": (0.12, 0.20),
            "HANDLE_MASS": (0.025, 0.04),
            "PAN_RGBA": (0.7, 0.45, 0.3, 1.0),
            "HANDLE_RGBA": (0.12, 0.12, 0.12, 1.0),
            "HANDLE_FRICTION": (0.85, 0.005, 0.0001),
        }
    }
    variant_descriptions = {
        "train": "a dark steel saucepan: radius 6.5-7.5 cm, 3.6-4.4 cm high (0.15-0.25 kg), wooden handle "
        "13-15 x 2.6-3.0 x 1.6-2.0 cm (0.03-0.05 kg), handle friction 1.0",
        "novel": "a smaller copper milk pan: radius 6.0-6.6 cm, 3.8-4.2 cm high (0.12-0.20 kg), "
        "narrower black handle 13.6-15.2 x 2.4-2.7 x 1.6-2.0 cm (0.025-0.04 kg), handle friction 0.85",
    }
    instruction_templates = (
        "lift the hot saucepan by its handle without touching the pan",
        "pick up the saucepan holding only its handle",
    )
    gripper_instructions = {
        **dict.fromkeys(
            ("parallel_jaw", "three_finger", "soft"),
            "close across the handle close to, but clear of, the hot pan and lift it",
        ),
        "suction": "seal on the handle's flat top face, the cup clear of the pan, and lift it",
        "dexterous": "wrap the hand round the handle, palm on top and fingers curled under it, and lift it",
    }

    def build(self, spec: mujoco.MjSpec, layout: SceneLayout) -> None:
        self.top_z = layout.table_top_z
        c = layout.workspace_center
        body = add_free_body(self, spec, "pan", (c[0], c[1], self.top_z))
        add_object_geom(body, "pan_body", CYLINDER, (0.07, 0.02), (0, 0, 0.02), 0.2, self.PAN_RGBA)
        add_object_geom(
            body,
            "pan_handle",
            BOX,
            (0.07, 0.014, 0.009),
            (0.14, 0, 0.031),
            0.04,
            self.HANDLE_RGBA,
            self.HANDLE_FRICTION,
        )

    def bind(self, model: mujoco.MjModel, scene) -> None:
        super().bind(model, scene)
        self.pan_geom = find_geom(model, "pan_body")
        self.handle_geom = find_geom(model, "pan_handle")

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        mid = np.array([0.5 + rng.uniform(-0.04, 0.04), rng.uniform(-0.06, 0.06)])
        yaw = rng.uniform(-math.pi, math.pi)
        r = rng.uniform(*self.PAN_RADIUS)
        hp = rng.uniform(*self.PAN_HEIGHT) / 2
        handle = np.array([rng.uniform(*b) for b in self.HANDLE_HALF])
        m_pan, m_handle = rng.uniform(*self.PAN_MASS), rng.uniform(*self.HANDLE_MASS)
        # the handle starts 5 mm inside the pan's wall, its top flush with the rim
        handle_pos = np.array([r - 0.005 + handle[0], 0.0, 2 * hp - handle[2]])
        self.radius, self.pan_half_height, self.handle_half, self.handle_pos = r, hp, handle, handle_pos
        set_cylinder_size(model, self.pan_geom, r, hp)
        model.geom_pos[self.pan_geom] = (0, 0, hp)
        set_box_half_size(model, self.handle_geom, handle)
        model.geom_pos[self.handle_geom] = handle_pos
        pan = self.objects["pan"]
        set_body_inertia(
            model,
            pan.body_id,
            [
                (m_pan, (0, 0, hp), cylinder_inertia(m_pan, r, hp)),
                (m_handle, handle_pos, box_inertia(m_handle, handle)),
            ],
        )
        self.commit_model_edits(model)
        u = np.array([math.cos(yaw), math.sin(yaw)])
        xy = mid - handle_pos[0] * u
        pan.set_pose(data, (*xy, self.top_z + 0.0005), yaw_quat(yaw))

    def reset_trackers(self, model, data) -> None:
        self.pan_contact = self.contacts.touches_geoms(data, [self.pan_geom])

    def update_trackers(self, model, data) -> None:
        self.pan_contact = self.pan_contact or self.contacts.touches_geoms(data, [self.pan_geom])

    def is_held(self, model, data) -> bool:
        return self.contacts.touches_geoms(data, [self.handle_geom])

    def constraint_parts(self, model, data) -> dict[str, bool]:
        return {"pan_untouched": not self.pan_contact}

    def report_parts(self, model, data) -> dict:
        return {"pan_contact": bool(self.pan_contact)}


def _pan_frame(ex: Expert):
    """Handle direction ``u`` (from the pan's centre out along the handle), its normal ``v``, the
    pan's centre, and the handle's centre height above the table."""
    t = ex.task
    R = ex.obj_mat("pan")
    u = R[:2, 0] / np.linalg.norm(R[:2, 0])
    v = np.array([-u[1], u[0]])
    p = ex.obj_pos("pan")
    return t, p, u, v, p[2] - ex.table_top_z + t.handle_pos[2]


@register_strategy(
    "HotPan",
    "pinch_handle_near_pan",
    ("parallel_jaw", "three_finger", "soft"),
    "close the fingers across the handle close to the pan, fingers clear of its wall, lift",
)
def pan_pinch(ex: Expert):
    prof = ex.profile
    t, p, u, v, h = _pan_frame(ex)
    s = t.radius + prof.finger_half_width + 0.015  # from the pan's centre out along the handle
    xy = p[:2] + s * u
    z = max(h, tip_reach(ex) + 0.004)
    R = down_mat(yaw_near(ex, math.atan2(v[1], v[0]), math.pi))
    grasp = np.array([xy[0], xy[1], ex.table_top_z + z])
    return [
        *_approach_descend(ex, grasp, R, prof.open_cmd, "handle, closing axis across it"),
        Actuate("grasp_handle", prof.close_cmd, description="close across the handle"),
        *_lift_hold(grasp, R, prof.close_cmd, 0.010, "saucepan by its handle"),
    ]


@register_strategy(
    "HotPan",
    "suction_on_handle_top",
    ("suction",),
    "seal the cup on the handle's flat top face, its rim clear of the pan, lift",
)
def pan_suction(ex: Expert):
    prof = ex.profile
    t, p, u, v, h = _pan_frame(ex)
    s = t.radius + prof.aperture / 2 + 0.02
    xy = p[:2] + s * u
    z = h + t.handle_half[2] + prof.grasp_z_offset
    R = down_mat(yaw_near(ex, math.atan2(v[1], v[0]), math.pi / 2))
    grasp = np.array([xy[0], xy[1], ex.table_top_z + z])
    return [
        *_approach_descend(ex, grasp, R, -1.0, "handle's top face", speed=0.010),
        Actuate("seal", prof.close_cmd, description="vacuum on"),
        *_lift_hold(grasp, R, prof.close_cmd, 0.010, "saucepan by its handle"),
    ]


#: the largest half extent (m) of a hand along a handle its hook grasp counts
HOOK_HALF_SPAN = 0.08


@register_strategy(
    "HotPan",
    "wrap_handle",
    ("dexterous",),
    "wrap the hand round the handle: palm on top, fingers curled under it, finger row clear of the pan",
)
def pan_wrap(ex: Expert):
    prof = ex.profile
    t, p, u, v, h = _pan_frame(ex)
    # a hook grasp: both hands curl their fingers in the tcp x-z plane, so tcp x goes across the
    # handle (for a hand whose thumb opposes along tcp y the thumb lies along the handle); the
    # hand's half extent along the handle (tcp y, at most 8 cm: a thumb lying along the handle
    # reaches further, but above it) plus a margin out from the pan's wall
    s = t.radius + min(prof.half_y, HOOK_HALF_SPAN) + 0.015
    R = down_mat(yaw_near(ex, math.atan2(v[1], v[0]), math.pi))
    # the palm rests on the handle's top: never above the hand's power-grasp height
    dz = min(prof.power_offset[1], 0.0)
    xy = p[:2] + s * u
    grasp = np.array([xy[0], xy[1], ex.table_top_z + h + dz])
    return [
        *_approach_descend(ex, grasp, R, prof.open_cmd, "handle, hand open"),
        Actuate("grasp_handle", prof.close_cmd, description="curl the fingers round the handle"),
        *_lift_hold(grasp, R, prof.close_cmd, prof.lift_speed, "saucepan by its handle"),
    ]


@register_strategy(
    "HotPan",
    "naive_pinch_at_centre",
    ("parallel_jaw", "three_finger", "suction", "dexterous"),
    "baseline: an ordinary top pick at the saucepan's centre of mass (on the pan)",
    default=False,
)
def pan_naive(ex: Expert):
    t, _, _, v, _ = _pan_frame(ex)
    com = ex.env.data.xipos[t.objects["pan"].body_id]
    top = ex.table_top_z + 2 * t.pan_half_height
    if ex.profile.is_suction:
        z = top + ex.profile.grasp_z_offset
    else:
        z = max(com[2], ex.table_top_z + tip_reach(ex) + 0.004)
    R = down_mat(yaw_near(ex, math.atan2(v[1], v[0]), math.pi))
    return top_pick_phases(ex, np.array([com[0], com[1], z]), R, 0.15)
