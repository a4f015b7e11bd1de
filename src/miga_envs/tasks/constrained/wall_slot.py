"""``miga/WallSlot-v0``: lift a long box out of a slot between two walls: the task and its expert
strategies.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from miga_envs.experts.base import Actuate, Expert, MoveTo, register_strategy
from miga_envs.experts.primitives import down_mat, yaw_near
from miga_envs.registration import register_task
from miga_envs.tasks.base import LiftHoldTask, SceneLayout, box_inertia, set_box_half_size
from miga_envs.tasks.constrained.shared import _pick_box_in_open, _z
from miga_envs.tasks.helpers import add_static_box, rot2, yaw_quat


@register_task
class WallSlot(LiftHoldTask):
    """Lift a long box out of a slot between two walls (``miga/WallSlot-v0``).

    **Scene.** Two static walls (0.6-1.0 cm higher than the box) form a slot open at both ends; a long box (16-18 cm
    along the slot, 5-6 cm across, 4-5 cm high) lies in it with only 6-10 mm between each side
    and a wall, so open fingers (and even pre-shaped ones) cannot reach down beside it, and the
    box is longer than any gripper's aperture, so it cannot be grasped end to end either.

    **Strategies.** A suction cup seals on the top face and lifts it straight out; parallel jaws
    and the three-finger gripper first slide the box out of an open end of the slot (the closed
    fingers, a compact pusher, push on its end face), then grasp it in the open. (The soft
    gripper is not supported: its compliant fingertips let the long box roll out of the grip.)

    **Randomization.** Slot centre x in 0.47-0.53 m, y in -0.04..0.04 m, slot yaw -0.2..0.2 rad;
    box half sizes (across 0.025-0.030, along 0.080-0.090, height 0.020-0.025 m), mass
    0.10-0.25 kg, wall clearance 6-10 mm per side, box offset along the slot -1..1 cm.

    **Success rule** (reported in ``info``): ``lifted`` (box centre 0.10 m above its rest height)
    and ``held`` (touched by the gripper) for ``hold_steps`` = 10 consecutive control steps;
    ``in_slot`` reports whether the box centre is still between the walls.
    """

    name = "WallSlot"
    # tabletop arms: not the SO-101: its cup succeeds (20/20) but its jaws do not hold the box
    # after the slide-out (0/20) (`bench/bench_expert_success.py --tasks WallSlot --platforms so101
    # --episodes 20`, tasks opened to so101 for the measurement)
    fixture_body = "slot"
    category = "constrained"
    gripper_types = ("parallel_jaw", "three_finger", "suction")
    success_height = 0.10
    max_episode_steps = 300
    target = "object"
    instruction_templates = (
        "take the long box out of the slot between the walls",
        "get the box out from between the two walls and lift it",
    )
    gripper_instructions = {
        **dict.fromkeys(
            ("parallel_jaw", "three_finger"),
            "push the box out of the slot's open end with the closed fingers, then pinch it in the open and lift it",
        ),
        "suction": "seal on the box's top face between the walls and lift it straight out",
    }

    WALL_HALF_HEIGHT = 0.03
    WALL_HALF_THICK = 0.006
    #: walls reach this far past each end of the box (m)
    WALL_OVERHANG = 0.025
    #: object parameters (the ``novel`` variant overrides them): the box's half-size ranges
    #: (across, along, height), mass range, colour, friction
    BOX_HALF = ((0.025, 0.030), (0.080, 0.090), (0.020, 0.025))
    BOX_MASS = (0.10, 0.25)
    BOX_RGBA = (0.9, 0.55, 0.1, 1.0)
    BOX_FRICTION = (1.0, 0.005, 0.0001)
    variants = {
        "novel": {
            "BOX_HALF": ((0.022, 0.025), (0.082, 0.092), (0.023, 0.027)),
            "BOX_MASS": (0.20, 0.32),
            "BOX_RGBA": (0.25, 0.45, 0.8, 1.0),
            "BOX_FRICTION": (0.8, 0.005, 0.0001),
        }
    }
    variant_descriptions = {
        "train": "an orange long box: 5-6 cm across, 16-18 cm along, 4-5 cm high, 0.10-0.25 kg, friction 1.0",
        "novel": "a narrower, taller blue box: 4.4-5 cm across, 16.4-18.4 cm along, 4.6-5.4 cm high, "
        "0.20-0.32 kg, friction 0.8",
    }

    def build(self, spec: mujoco.MjSpec, layout: SceneLayout) -> None:
        self.top_z = layout.table_top_z
        c = layout.workspace_center
        self.fixture = spec.worldbody.add_body(name="slot", pos=[c[0], c[1], self.top_z])
        for side in ("left", "right"):
            add_static_box(
                self.fixture,
                f"slot_wall_{side}",
                (self.WALL_HALF_THICK, 0.12, self.WALL_HALF_HEIGHT),
                (0.0, 0.0, self.WALL_HALF_HEIGHT),
            )
        self.add_free_box(
            spec,
            "object",
            (0.027, 0.085, 0.022),
            0.25,
            (c[0], c[1], self.top_z + 0.03),
            rgba=self.BOX_RGBA,
            friction=self.BOX_FRICTION,
        )

    def bind(self, model: mujoco.MjModel, scene) -> None:
        super().bind(model, scene)
        self.fixture_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "slot")
        self.wall_ids = [
            mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"slot_wall_{s}") for s in ("left", "right")
        ]

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        center = np.array([0.5 + rng.uniform(-0.03, 0.03), rng.uniform(-0.04, 0.04)])
        yaw = rng.uniform(-0.2, 0.2)
        half = np.array([rng.uniform(*r) for r in self.BOX_HALF])
        mass = rng.uniform(*self.BOX_MASS)
        clearance = rng.uniform(0.006, 0.010)
        offset = rng.uniform(-0.01, 0.01)
        wall_h = 2 * half[2] + rng.uniform(0.006, 0.010)
        wall_half_len = half[1] + self.WALL_OVERHANG + 0.01
        # fixture frame: x across the slot, y along it
        self.slot_center, self.slot_yaw = center, yaw
        self.box_half, self.clearance, self.wall_half_len = half, clearance, wall_half_len
        self.wall_height = wall_h
        model.body_pos[self.fixture_id] = (*center, self.top_z)
        model.body_quat[self.fixture_id] = yaw_quat(yaw)
        for sign, g in zip((1.0, -1.0), self.wall_ids, strict=True):
            model.geom_pos[g] = (
                sign * (half[0] + clearance + self.WALL_HALF_THICK),
                0.0,
                wall_h / 2,
            )
            set_box_half_size(model, g, (self.WALL_HALF_THICK, wall_half_len, wall_h / 2))
        obj = self.objects["object"]
        set_box_half_size(model, obj.geom_ids[0], half)
        model.body_mass[obj.body_id] = mass
        model.body_inertia[obj.body_id] = box_inertia(mass, half)
        self.commit_model_edits(model)
        xy = center + rot2(yaw) @ np.array([0.0, offset])
        obj.set_pose(data, (*xy, self.top_z + half[2] + 0.0005), yaw_quat(yaw))

    def slot_axis(self) -> np.ndarray:
        """Unit vector (world xy) along the slot."""
        return rot2(self.slot_yaw) @ np.array([0.0, 1.0])

    def report_parts(self, model, data) -> dict:
        p = self.objects["object"].pos(data)[:2] - self.slot_center
        along = float(np.dot(p, self.slot_axis()))
        return {"in_slot": bool(abs(along) < self.wall_half_len)}


SAFE_HEIGHT = 0.13  # above the table top: clear of every fixture


@register_strategy(
    "WallSlot",
    "suction_from_above",
    ("suction",),
    "seal the cup on the box's top face between the walls and lift it straight out",
)
def wallslot_suction(ex: Expert):
    return _pick_box_in_open(ex, "object", lift=0.16, labels={"approach": "approach_above", "grasp": "seal"})


@register_strategy(
    "WallSlot",
    "slide_out_then_grasp",
    ("parallel_jaw", "three_finger"),
    "push the box out of the slot's open end with the closed gripper, then pinch it in the open",
)
def wallslot_slide(ex: Expert):
    t = ex.task
    cfg = ex.profile.push
    axis = np.asarray(t.slot_axis())
    center = np.asarray(t.slot_center)
    p = ex.obj_pos("object")
    half = t.box_half
    along0 = float(np.dot(p[:2] - center, axis))
    # push towards the end that leaves the box nearer the robot's centre line
    s = -1.0 if axis[1] * p[1] > 0 else 1.0
    if abs(p[1]) < 1e-3:
        s = 1.0 if along0 >= 0 else -1.0
    start_along = along0 - s * (half[1] + cfg.lead + 0.015)
    end_along = s * (t.wall_half_len + half[1] + 0.015) - s * (half[1] + cfg.lead + 0.005)
    box_top = 2 * half[2]
    wall_top = t.wall_height
    z_tip = 0.012  # tips this high above the table
    z_tcp = z_tip + cfg.tip
    z_tcp = max(z_tcp, box_top - cfg.body_gap + 0.008)  # the housing passes over the box
    if cfg.dip is not None:
        z_tcp = max(z_tcp, wall_top - cfg.dip + cfg.tip)
    yaw = yaw_near(ex, t.slot_yaw + math.pi / 2 + cfg.yaw, math.pi)  # pushing is symmetric under a half turn
    R = down_mat(yaw)

    # a gripper with one fixed jaw closes onto that jaw, off the tcp: centre the closed jaws on
    # the slot's centre line, not the tcp
    fixed = ex.profile.grasp.fixed_pad_offset
    off = -fixed * R[:2, 0] if fixed is not None else np.zeros(2)

    def at(along, height):
        xy = center + along * axis + off
        return np.array([xy[0], xy[1], _z(ex, height)])

    grip = cfg.grip
    phases = [
        MoveTo(
            "approach_slot_end",
            at(start_along, SAFE_HEIGHT),
            R,
            grip=grip,
            free=True,
            jitter=0.003,
            tol=0.006,
            max_steps=120,
            description="move above the slot, behind one end of the box, gripper closed",
        ),
        Actuate(
            "shape_pusher", grip, description="close the gripper into a compact pusher (vent a soft gripper)"
        ),
        MoveTo(
            "insert",
            at(start_along, z_tcp),
            R,
            grip=grip,
            speed=0.02,
            tol=0.004,
            settle=2,
            max_steps=60,
            description="lower the closed gripper into the slot behind the box's end face",
        ),
        MoveTo(
            "slide_out",
            at(end_along, z_tcp),
            R,
            grip=grip,
            speed=0.012,
            tol=0.006,
            max_steps=90,
            description="push the box along the slot until it is clear of the walls",
        ),
        MoveTo(
            "retreat",
            lambda e: e.tcp_pos - s * 0.012 * np.r_[axis, 0.0] + np.array([0, 0, 0.0]),
            R,
            grip=grip,
            speed=0.01,
            tol=0.004,
            max_steps=20,
            description="back off from the box's end face",
        ),
        MoveTo(
            "retreat",
            lambda e: np.r_[e.tcp_pos[:2], _z(e, SAFE_HEIGHT)],
            R,
            grip=-1.0,
            speed=0.03,
            tol=0.01,
            max_steps=40,
            description="rise clear of the box and the walls, open the gripper",
        ),
    ]
    phases += _pick_box_in_open(ex, "object", lift=0.16, labels={"approach": "pregrasp"})
    return phases


@register_strategy(
    "WallSlot",
    "naive_top_pinch",
    ("parallel_jaw", "three_finger"),
    "baseline: pinch the box from above inside the slot (the walls leave no room for the fingers)",
    default=False,
)
def wallslot_naive(ex: Expert):
    return _pick_box_in_open(ex, "object", lift=0.16)
