"""``miga/ToolHandle-v0``: lift a hammer-like tool by its handle, never touching its head: the task and
its expert strategies.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from miga_envs.experts.base import Actuate, Expert, MoveTo, register_strategy
from miga_envs.experts.primitives import (
    down_mat,
    lift_hold_phases,
    tip_reach,
    yaw_near,
)
from miga_envs.registration import register_task
from miga_envs.tasks.base import LiftHoldTask, SceneLayout, box_inertia, set_box_half_size
from miga_envs.tasks.helpers import add_free_body, add_object_geom, find_geom, set_body_inertia, yaw_quat
from miga_envs.tasks.semantic.shared import BOX, _naive_top, _z


@register_task
class ToolHandle(LiftHoldTask):
    """Lift a hammer-like tool by its handle, never touching its head (``miga/ToolHandle-v0``).

    **Scene.** A tool lies flat on the table: a wooden handle (16-20 cm long, 3.4-4.0 cm wide,
    2.2-2.8 cm thick) and a heavy steel head (4.4 cm long, 8-10 cm across, 4.0-4.8 cm high) at one
    end; the centre of mass lies close to the head, so a grasp far out on the handle has to carry
    a large torque.

    **Strategies.** Finger grippers close across the handle near the head (but clear of it); a
    suction cup seals on the handle's top face near the head, keeping the cup off the head's
    (larger, flatter and more tempting) top face.

    **Randomization.** Handle centre x in 0.46-0.54 m, y in -0.06..0.06 m, yaw -pi..pi; handle
    and head sizes as above, handle mass 0.06-0.10 kg, head mass 0.20-0.35 kg.

    **Success rule** (reported in ``info``): ``lifted`` (handle centre 0.10 m above its rest height)
    and ``held`` (the gripper touches the handle) for ``hold_steps`` = 10 consecutive control steps,
    and ``head_contact`` (the gripper touched the head at some step since the reset) stays False
    throughout.
    """

    name = "ToolHandle"
    # tabletop arms: the SO-101 (its jaw, the Koch jaw, its suction cup) lifts the tool by its
    # handle: 20/20 each (`bench/bench_expert_success.py --tasks ToolHandle --platforms so101
    # --episodes 20`, tasks opened to so101 for the measurement)
    tabletop_platforms = ("so101",)
    category = "semantic"
    gripper_types = ("parallel_jaw", "three_finger", "suction")
    success_height = 0.10
    max_episode_steps = 250
    target = "tool"
    #: object parameters (the ``novel`` variant overrides them): handle half-size ranges (length,
    #: width, thickness), head half-size ranges (across, height; its half length is fixed at
    #: ``HEAD_HALF_LENGTH``), handle and head mass ranges, colours, handle friction
    HANDLE_HALF = ((0.08, 0.10), (0.017, 0.020), (0.011, 0.014))
    HEAD_HALF_LENGTH = 0.022
    HEAD_HALF = ((0.040, 0.050), (0.020, 0.024))
    HANDLE_MASS = (0.06, 0.10)
    HEAD_MASS = (0.20, 0.35)
    HANDLE_RGBA = (0.72, 0.52, 0.3, 1.0)
    HEAD_RGBA = (0.35, 0.37, 0.4, 1.0)
    HANDLE_FRICTION = (1.0, 0.005, 0.0001)
    variants = {
        "novel": {
            "HANDLE_HALF": ((0.095, 0.11), (0.0165, 0.0185), (0.013, 0.016)),
            "HEAD_HALF_LENGTH": 0.026,
            "HEAD_HALF": ((0.034, 0.040), (0.024, 0.028)),
            "HANDLE_MASS": (0.04, 0.08),
            "HEAD_MASS": (0.15, 0.25),
            "HANDLE_RGBA": (0.15, 0.15, 0.15, 1.0),
            "HEAD_RGBA": (0.65, 0.2, 0.15, 1.0),
            "HANDLE_FRICTION": (0.85, 0.005, 0.0001),
        }
    }
    variant_descriptions = {
        "train": "a hammer: wooden handle 16-20 x 3.4-4.0 x 2.2-2.8 cm (0.06-0.10 kg), steel head "
        "4.4 x 8-10 x 4.0-4.8 cm (0.20-0.35 kg), handle friction 1.0",
        "novel": "a mallet: longer black rubber-grip handle 19-22 x 3.3-3.7 x 2.6-3.2 cm (0.04-0.08 kg), "
        "red head 5.2 x 6.8-8 x 4.8-5.6 cm (0.15-0.25 kg), handle friction 0.85",
    }
    instruction_templates = (
        "pick up the hammer by its handle",
        "lift the tool holding only its handle, not its head",
    )
    gripper_instructions = {
        **dict.fromkeys(
            ("parallel_jaw", "three_finger"),
            "close across the handle just short of the heavy head and lift the hammer",
        ),
        "suction": "seal on the handle's top face near, but off, the head and lift the hammer",
    }

    def build(self, spec: mujoco.MjSpec, layout: SceneLayout) -> None:
        self.top_z = layout.table_top_z
        c = layout.workspace_center
        body = add_free_body(self, spec, "tool", (c[0], c[1], self.top_z + 0.02))
        add_object_geom(
            body,
            "tool_handle",
            BOX,
            (0.09, 0.018, 0.012),
            (0, 0, 0),
            0.08,
            self.HANDLE_RGBA,
            self.HANDLE_FRICTION,
        )
        add_object_geom(body, "tool_head", BOX, (0.022, 0.045, 0.022), (0.112, 0, 0.01), 0.3, self.HEAD_RGBA)

    def bind(self, model: mujoco.MjModel, scene) -> None:
        super().bind(model, scene)
        self.handle_geom = find_geom(model, "tool_handle")
        self.head_geom = find_geom(model, "tool_head")

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        xy = np.array([0.5 + rng.uniform(-0.04, 0.04), rng.uniform(-0.06, 0.06)])
        yaw = rng.uniform(-math.pi, math.pi)
        handle = np.array([rng.uniform(*r) for r in self.HANDLE_HALF])
        head = np.array([self.HEAD_HALF_LENGTH, *(rng.uniform(*r) for r in self.HEAD_HALF)])
        m_handle, m_head = rng.uniform(*self.HANDLE_MASS), rng.uniform(*self.HEAD_MASS)
        head_pos = np.array([handle[0] + head[0], 0.0, head[2] - handle[2]])  # bottoms flush
        self.handle_half, self.head_half, self.head_pos = handle, head, head_pos
        set_box_half_size(model, self.handle_geom, handle)
        set_box_half_size(model, self.head_geom, head)
        model.geom_pos[self.head_geom] = head_pos
        tool = self.objects["tool"]
        set_body_inertia(
            model,
            tool.body_id,
            [
                (m_handle, (0, 0, 0), box_inertia(m_handle, handle)),
                (m_head, head_pos, box_inertia(m_head, head)),
            ],
        )
        self.commit_model_edits(model)
        tool.set_pose(data, (*xy, self.top_z + handle[2] + 0.0005), yaw_quat(yaw))

    def reset_trackers(self, model, data) -> None:
        self.head_contact = self.contacts.touches_geoms(data, [self.head_geom])

    def update_trackers(self, model, data) -> None:
        self.head_contact = self.head_contact or self.contacts.touches_geoms(data, [self.head_geom])

    def is_held(self, model, data) -> bool:
        return self.contacts.touches_geoms(data, [self.handle_geom])

    def constraint_parts(self, model, data) -> dict[str, bool]:
        return {"head_untouched": not self.head_contact}

    def report_parts(self, model, data) -> dict:
        return {"head_contact": bool(self.head_contact)}


def _handle_frame(ex: Expert):
    t = ex.task
    R = ex.obj_mat("tool")
    u = R[:2, 0] / np.linalg.norm(R[:2, 0])  # along the handle, towards the head
    v = np.array([-u[1], u[0]])
    return t, ex.obj_pos("tool"), u, v


@register_strategy(
    "ToolHandle",
    "pinch_handle_near_head",
    ("parallel_jaw", "three_finger"),
    "close the fingers across the handle just short of the heavy head, lift",
)
def tool_pinch(ex: Expert):
    prof = ex.profile
    t, p, u, v = _handle_frame(ex)
    hl = t.handle_half[0]
    s = hl - prof.finger_half_width - 0.012  # from the handle centre towards the head
    xy = p[:2] + s * u
    z = max(p[2] - ex.table_top_z, tip_reach(ex) + 0.004)
    yaw = yaw_near(ex, math.atan2(v[1], v[0]), math.pi)
    R = down_mat(yaw)
    grasp = np.array([xy[0], xy[1], _z(ex, z)])
    above = grasp + np.array([0, 0, 0.10])
    return [
        MoveTo(
            "approach_handle",
            above,
            R,
            grip=prof.open_cmd,
            free=True,
            jitter=0.003,
            tol=0.005,
            max_steps=120,
            description="move above the handle next to the head, closing axis across the handle",
        ),
        MoveTo(
            "descend",
            grasp,
            R,
            grip=prof.open_cmd,
            speed=0.015,
            tol=0.003,
            settle=2,
            max_steps=80,
            role="reach",
            description="lower the fingers beside the handle",
        ),
        Actuate("grasp_handle", prof.close_cmd, description="close across the handle"),
        *lift_hold_phases(
            grasp + np.array([0, 0, 0.15]),
            R,
            prof.close_cmd,
            0.012,
            lift_description="lift the tool by its handle",
            hold_description="hold the tool by its handle",
        ),
    ]


@register_strategy(
    "ToolHandle",
    "suction_on_handle",
    ("suction",),
    "seal the cup on the handle's top face near (but off) the head, lift",
)
def tool_suction(ex: Expert):
    prof = ex.profile
    t, p, u, v = _handle_frame(ex)
    hl = t.handle_half[0]
    cup_r = prof.aperture / 2
    s = hl - cup_r - 0.014  # the hanging head tilts the tool towards the cup: keep a margin
    xy = p[:2] + s * u
    z = p[2] - ex.table_top_z + t.handle_half[2] + prof.grasp_z_offset
    yaw = yaw_near(ex, math.atan2(v[1], v[0]), math.pi / 2)
    R = down_mat(yaw)
    grasp = np.array([xy[0], xy[1], _z(ex, z)])
    above = grasp + np.array([0, 0, 0.10])
    return [
        MoveTo(
            "approach_handle",
            above,
            R,
            grip=-1.0,
            free=True,
            jitter=0.003,
            tol=0.005,
            max_steps=120,
            description="move above the handle, the cup's rim clear of the head",
        ),
        MoveTo(
            "descend",
            grasp,
            R,
            grip=-1.0,
            speed=0.012,
            tol=0.002,
            settle=2,
            max_steps=80,
            role="reach",
            description="press the cup onto the handle's top face",
        ),
        Actuate("seal", prof.close_cmd, description="vacuum on"),
        *lift_hold_phases(
            grasp + np.array([0, 0, 0.15]),
            R,
            prof.close_cmd,
            0.012,
            lift_description="lift the tool by its handle",
            hold_description="hold the tool by its handle",
        ),
    ]


@register_strategy(
    "ToolHandle",
    "naive_balance_pick",
    ("parallel_jaw", "three_finger", "suction"),
    "baseline: pick the tool at its balance point (the centre of mass, where the head meets the handle)",
    default=False,
)
def tool_naive(ex: Expert):
    t, p, _, v = _handle_frame(ex)
    com = ex.env.data.xipos[t.objects["tool"].body_id]
    if ex.profile.is_suction:
        z = p[2] + t.handle_half[2] + ex.profile.grasp_z_offset
    else:
        z = max(p[2], ex.table_top_z + tip_reach(ex) + 0.004)
    return _naive_top(ex, "tool", np.array([com[0], com[1], z]), math.atan2(v[1], v[0]))
