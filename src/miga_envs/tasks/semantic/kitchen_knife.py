"""``miga/KitchenKnife-v0``: lift a kitchen knife by its handle, never touching the blade: the task and
its expert strategies.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from miga_envs.experts.base import Actuate, Expert, register_strategy
from miga_envs.experts.primitives import down_mat, tip_reach, top_pick_phases, yaw_near
from miga_envs.registration import register_task
from miga_envs.tasks.base import LiftHoldTask, SceneLayout, box_inertia, set_box_half_size
from miga_envs.tasks.helpers import add_free_body, add_object_geom, find_geom, set_body_inertia, yaw_quat
from miga_envs.tasks.semantic.shared import BOX, PINCHED_SOLREF, _approach_descend, _lift_hold


@register_task
class KitchenKnife(LiftHoldTask):
    """Lift a kitchen knife by its handle, never touching the blade (``miga/KitchenKnife-v0``).

    **Scene.** A kitchen knife lies flat on the table: a chunky handle (10-11 cm long, 2.6-3.0 cm
    wide, 2.4-2.8 cm thick, 0.05-0.07 kg) and a heavy, thin steel blade (12-14 cm long, 3-4 cm
    wide, 2 mm thick, 0.06-0.08 kg) in the handle's mid-plane, standing off the table; the knife
    rests on its handle and the blade's tip. The centre of mass lies over the blade, so the
    balance point is on the blade and a grasp on the handle carries a torque.

    **Randomization.** Handle centre x in 0.46-0.54 m, y in -0.06..0.06 m, yaw -pi..pi; sizes and
    masses as above.

    **Success rule** (reported in ``info``): ``lifted`` (the handle's centre 0.10 m above its rest
    height) and ``held`` (the gripper touches the handle) for ``hold_steps`` = 10 consecutive
    control steps, and ``blade_contact`` (the gripper touched the blade at some step since the
    reset) stays False throughout (constraint ``blade_untouched``).

    **Gripper strategies.** Finger grippers (parallel jaw, three fingers, soft) close across the
    handle towards its blade end, under the centre of mass, fingers clear of the blade by a
    finger's width plus a margin (``pinch_handle_off_blade``). A suction cup seals on the handle's
    top face; a cup wider than the handle hangs over its sides, so its centre stays a cup radius
    plus a margin away from the blade (``suction_on_handle``). Not supported: dexterous (the
    handle lies on the table, 2.4-2.8 cm thick: a hand's grasp needs its fingers under the
    object; with the finger plan both hands lift it in 0/5 episodes).
    """

    name = "KitchenKnife"
    category = "semantic"
    gripper_types = ("parallel_jaw", "three_finger", "soft", "suction")
    success_height = 0.10
    max_episode_steps = 250
    target = "knife"
    BLADE_HALF_THICKNESS = 0.001
    #: object parameters (the ``novel`` variant overrides them): handle half-size ranges (length,
    #: width, thickness), blade half-size ranges (length, width), handle and blade mass ranges,
    #: colours, handle friction
    HANDLE_HALF = ((0.050, 0.055), (0.013, 0.015), (0.012, 0.014))
    BLADE_HALF = ((0.060, 0.070), (0.015, 0.020))
    HANDLE_MASS = (0.05, 0.07)
    BLADE_MASS = (0.06, 0.08)
    HANDLE_RGBA = (0.15, 0.12, 0.1, 1.0)
    BLADE_RGBA = (0.8, 0.82, 0.85, 1.0)
    HANDLE_FRICTION = (1.0, 0.005, 0.0001)
    variants = {
        "novel": {
            "HANDLE_HALF": ((0.055, 0.060), (0.014, 0.016), (0.013, 0.015)),
            "BLADE_HALF": ((0.045, 0.055), (0.020, 0.025)),
            "HANDLE_MASS": (0.055, 0.075),
            "BLADE_MASS": (0.065, 0.085),
            "HANDLE_RGBA": (0.85, 0.75, 0.55, 1.0),
            "BLADE_RGBA": (0.55, 0.57, 0.6, 1.0),
            "HANDLE_FRICTION": (0.85, 0.005, 0.0001),
        }
    }
    variant_descriptions = {
        "train": "a chef's knife: black handle 10-11 x 2.6-3.0 x 2.4-2.8 cm (0.05-0.07 kg), blade 12-14 x 3-4 cm "
        "(0.06-0.08 kg), handle friction 1.0",
        "novel": "a cleaver: longer, thicker light-wood handle 11-12 x 2.8-3.2 x 2.6-3.0 cm (0.055-0.075 kg), "
        "shorter, wider blade 9-11 x 4-5 cm (0.065-0.085 kg), handle friction 0.85",
    }
    instruction_templates = (
        "pick up the kitchen knife by its handle",
        "lift the knife holding only its handle, never the blade",
    )
    gripper_instructions = {
        **dict.fromkeys(
            ("parallel_jaw", "three_finger", "soft"),
            "close across the handle towards its blade end, clear of the blade, and lift the knife",
        ),
        "suction": "seal on the handle's top face, the cup clear of the blade, and lift the knife",
    }

    def build(self, spec: mujoco.MjSpec, layout: SceneLayout) -> None:
        self.top_z = layout.table_top_z
        c = layout.workspace_center
        body = add_free_body(self, spec, "knife", (c[0], c[1], self.top_z + 0.01))
        add_object_geom(
            body,
            "knife_handle",
            BOX,
            (0.052, 0.013, 0.01),
            (0, 0, 0),
            0.07,
            self.HANDLE_RGBA,
            self.HANDLE_FRICTION,
            solref=PINCHED_SOLREF,
        )
        add_object_geom(
            body,
            "knife_blade",
            BOX,
            (0.065, 0.017, self.BLADE_HALF_THICKNESS),
            (0.117, 0, -0.009),
            0.05,
            self.BLADE_RGBA,
        )

    def bind(self, model: mujoco.MjModel, scene) -> None:
        super().bind(model, scene)
        self.handle_geom = find_geom(model, "knife_handle")
        self.blade_geom = find_geom(model, "knife_blade")

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        xy = np.array([0.5 + rng.uniform(-0.04, 0.04), rng.uniform(-0.06, 0.06)])
        yaw = rng.uniform(-math.pi, math.pi)
        handle = np.array([rng.uniform(*r) for r in self.HANDLE_HALF])
        blade = np.array([*(rng.uniform(*r) for r in self.BLADE_HALF), self.BLADE_HALF_THICKNESS])
        m_handle, m_blade = rng.uniform(*self.HANDLE_MASS), rng.uniform(*self.BLADE_MASS)
        # the blade's spine sits in the handle's mid-plane: the blade stands off the table, the
        # knife resting on its handle and the blade's tip
        blade_pos = np.array([handle[0] + blade[0], 0.0, 0.0])
        self.handle_half, self.blade_half, self.blade_pos = handle, blade, blade_pos
        set_box_half_size(model, self.handle_geom, handle)
        set_box_half_size(model, self.blade_geom, blade)
        model.geom_pos[self.blade_geom] = blade_pos
        knife = self.objects["knife"]
        set_body_inertia(
            model,
            knife.body_id,
            [
                (m_handle, (0, 0, 0), box_inertia(m_handle, handle)),
                (m_blade, blade_pos, box_inertia(m_blade, blade)),
            ],
        )
        self.commit_model_edits(model)
        knife.set_pose(data, (*xy, self.top_z + handle[2] + 0.0005), yaw_quat(yaw))

    def reset_trackers(self, model, data) -> None:
        self.blade_contact = self.contacts.touches_geoms(data, [self.blade_geom])

    def update_trackers(self, model, data) -> None:
        self.blade_contact = self.blade_contact or self.contacts.touches_geoms(data, [self.blade_geom])

    def is_held(self, model, data) -> bool:
        return self.contacts.touches_geoms(data, [self.handle_geom])

    def constraint_parts(self, model, data) -> dict[str, bool]:
        return {"blade_untouched": not self.blade_contact}

    def report_parts(self, model, data) -> dict:
        return {"blade_contact": bool(self.blade_contact)}


def _knife_frame(ex: Expert):
    R = ex.obj_mat("knife")
    u = R[:2, 0] / np.linalg.norm(R[:2, 0])  # along the handle, towards the blade
    v = np.array([-u[1], u[0]])
    return ex.task, ex.obj_pos("knife"), u, v


#: lift speed (m per control step) of a finger grasp on the knife's handle: small jaws hold the
#: handle low down by its upper edge, and a faster lift (0.012) jerks it out of them
KNIFE_LIFT_SPEED = 0.006
#: gap (m) the fingers keep from the blade's root
KNIFE_BLADE_MARGIN = 0.006


@register_strategy(
    "KitchenKnife",
    "pinch_handle_off_blade",
    ("parallel_jaw", "three_finger", "soft"),
    "close the fingers across the handle towards its blade end, a finger's width off the blade, lift",
)
def knife_pinch(ex: Expert):
    prof = ex.profile
    t, p, u, v = _knife_frame(ex)
    com = ex.env.data.xipos[t.objects["knife"].body_id]
    s_com = float(np.dot(com[:2] - p[:2], u))
    s = min(s_com, t.handle_half[0] - prof.finger_half_width - KNIFE_BLADE_MARGIN)
    xy = p[:2] + s * u
    low = prof.tip_depth + 0.002 if prof.gripper_type == "soft" else tip_reach(ex) + 0.004
    z = max(p[2] - ex.table_top_z, low)
    R = down_mat(yaw_near(ex, math.atan2(v[1], v[0]), math.pi))
    grasp = np.array([xy[0], xy[1], ex.table_top_z + z])
    return [
        *_approach_descend(ex, grasp, R, prof.open_cmd, "handle, closing axis across it"),
        Actuate("grasp_handle", prof.close_cmd, description="close across the handle"),
        *_lift_hold(grasp, R, prof.close_cmd, KNIFE_LIFT_SPEED, "knife by its handle"),
    ]


@register_strategy(
    "KitchenKnife",
    "suction_on_handle",
    ("suction",),
    "seal the cup on the handle's top face, a cup radius plus a margin off the blade, lift",
)
def knife_suction(ex: Expert):
    prof = ex.profile
    t, p, u, v = _knife_frame(ex)
    s = min(0.0, t.handle_half[0] - prof.aperture / 2 - 0.012)
    xy = p[:2] + s * u
    z = p[2] - ex.table_top_z + t.handle_half[2] + prof.grasp_z_offset
    R = down_mat(yaw_near(ex, math.atan2(v[1], v[0]), math.pi / 2))
    grasp = np.array([xy[0], xy[1], ex.table_top_z + z])
    return [
        *_approach_descend(ex, grasp, R, -1.0, "handle's top face", speed=0.010),
        Actuate("seal", prof.close_cmd, description="vacuum on"),
        *_lift_hold(grasp, R, prof.close_cmd, 0.012, "knife by its handle"),
    ]


@register_strategy(
    "KitchenKnife",
    "naive_balance_pick",
    ("parallel_jaw", "three_finger", "soft", "suction"),
    "baseline: pick the knife at its balance point (its centre of mass, over the heavy blade)",
    default=False,
)
def knife_naive(ex: Expert):
    t, p, _u, v = _knife_frame(ex)
    xy = ex.env.data.xipos[t.objects["knife"].body_id][:2]
    if ex.profile.is_suction:  # on the blade's top face
        z = p[2] + t.blade_pos[2] + t.blade_half[2] + ex.profile.grasp_z_offset
    else:
        z = max(p[2], ex.table_top_z + tip_reach(ex) + 0.004)
    R = down_mat(yaw_near(ex, math.atan2(v[1], v[0]), math.pi))
    return top_pick_phases(ex, np.array([xy[0], xy[1], z]), R, 0.15)
