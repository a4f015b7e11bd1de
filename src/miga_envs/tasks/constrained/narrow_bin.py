"""``miga/NarrowBin-v0``: lift a box out of a narrow bin: the task and its expert strategies."""

from __future__ import annotations

import math

import mujoco
import numpy as np

from miga_envs.experts.base import Actuate, Expert, MoveTo, register_strategy
from miga_envs.experts.primitives import (
    command_for_half_gap,
    down_mat,
    fixed_jaw_shift,
    lift_hold_phases,
    yaw_near,
)
from miga_envs.registration import register_task
from miga_envs.tasks.base import LiftHoldTask, SceneLayout, box_inertia, set_box_half_size
from miga_envs.tasks.constrained.shared import FINGERS_2, SOFT_TIP_PRESS, _pick_box_in_open, _z
from miga_envs.tasks.helpers import add_static_box, rot2, yaw_quat


@register_task
class NarrowBin(LiftHoldTask):
    """Lift a box out of a narrow bin (``miga/NarrowBin-v0``).

    **Scene.** A static bin (four walls on the table, as high as the box or up to 1 cm lower)
    holds an upright box. Across the bin's short axis there are only 7-10 mm between the box
    and each wall: open fingers do not fit there. Along the long axis there is a 5-5.5 cm gap at
    each end of the box. (The three-finger gripper's two-finger side is wider than the short
    axis, so it is not supported.)

    **Strategies.** A suction cup seals on the top face from above; finger grippers turn their
    closing axis along the bin's long axis, pre-shape to the box length and reach down into the
    end gaps; a gripper that closes across the short axis collides with the walls.

    **Randomization.** Bin centre x in 0.47-0.53 m, y in -0.05..0.05 m, bin yaw -0.3..0.3 rad;
    box half sizes (short axis 0.028-0.032, long axis 0.030-0.034, height 0.030-0.040 m), mass
    0.08-0.22 kg, wall clearances as above, wall height = box height minus 0-10 mm.

    **Success rule** (reported in ``info``): ``lifted`` (box centre 0.12 m above its rest height)
    and ``held`` for ``hold_steps`` = 10 consecutive control steps; ``in_bin`` reports whether the
    box is still inside the walls.
    """

    name = "NarrowBin"
    # tabletop arms: not the SO-101: its cup and soft fingers succeed (20/20) but its jaws do
    # not (5/20) (`bench/bench_expert_success.py --tasks NarrowBin --platforms so101 --episodes
    # 20`, tasks opened to so101 for the measurement)
    fixture_body = "bin"
    category = "constrained"
    gripper_types = ("parallel_jaw", "soft", "suction")
    success_height = 0.12
    max_episode_steps = 250
    instruction_templates = (
        "lift the box out of the narrow bin",
        "pick the box up out of the tight bin",
    )
    gripper_instructions = {
        **dict.fromkeys(
            ("parallel_jaw", "soft"),
            "turn the closing axis along the bin, reach down into the gaps at the box's ends, close on it and lift it out",
        ),
        "suction": "seal on the box's top face inside the bin and lift it straight out",
    }

    WALL_HALF_THICK = 0.006
    #: object parameters (the ``novel`` variant overrides them): the box's half-size ranges
    #: (short axis, long axis, height), mass range, colour, friction
    BOX_HALF = ((0.028, 0.032), (0.030, 0.034), (0.030, 0.040))
    BOX_MASS = (0.08, 0.22)
    BOX_RGBA = (0.85, 0.2, 0.15, 1.0)
    BOX_FRICTION = (1.0, 0.005, 0.0001)
    variants = {
        "novel": {
            "BOX_HALF": ((0.024, 0.027), (0.026, 0.029), (0.036, 0.044)),
            "BOX_MASS": (0.15, 0.28),
            "BOX_RGBA": (0.9, 0.75, 0.2, 1.0),
            "BOX_FRICTION": (0.8, 0.005, 0.0001),
        }
    }
    variant_descriptions = {
        "train": "a red box: 5.6-6.4 (short axis) x 6-6.8 (long axis) x 6-8 cm, 0.08-0.22 kg, friction 1.0",
        "novel": "a slimmer, taller yellow box: 4.8-5.4 x 5.2-5.8 x 7.2-8.8 cm, 0.15-0.28 kg, friction 0.8",
    }

    def build(self, spec: mujoco.MjSpec, layout: SceneLayout) -> None:
        self.top_z = layout.table_top_z
        c = layout.workspace_center
        self.fixture = spec.worldbody.add_body(name="bin", pos=[c[0], c[1], self.top_z])
        for name in ("bin_side_pos", "bin_side_neg", "bin_end_pos", "bin_end_neg"):
            add_static_box(
                self.fixture, name, (0.01, 0.01, 0.01), (0.0, 0.0, 0.01), rgba=(0.35, 0.5, 0.7, 1.0)
            )
        self.add_free_box(
            spec,
            "object",
            (0.03, 0.023, 0.035),
            0.2,
            (c[0], c[1], self.top_z + 0.04),
            rgba=self.BOX_RGBA,
            friction=self.BOX_FRICTION,
        )

    def bind(self, model: mujoco.MjModel, scene) -> None:
        super().bind(model, scene)
        self.fixture_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "bin")
        self.wall_ids = {
            n: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, n)
            for n in ("bin_side_pos", "bin_side_neg", "bin_end_pos", "bin_end_neg")
        }

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        center = np.array([0.5 + rng.uniform(-0.03, 0.03), rng.uniform(-0.05, 0.05)])
        yaw = rng.uniform(-0.3, 0.3)
        half = np.array([rng.uniform(*r) for r in self.BOX_HALF])
        mass = rng.uniform(*self.BOX_MASS)
        side_gap = rng.uniform(0.007, 0.010)
        end_gap = rng.uniform(0.050, 0.055)
        wall_h = 2 * half[2] - rng.uniform(0.0, 0.010)
        inner = np.array([half[0] + side_gap, half[1] + end_gap])
        t = self.WALL_HALF_THICK
        self.bin_center, self.bin_yaw, self.bin_inner, self.wall_height = center, yaw, inner, wall_h
        self.box_half = half
        model.body_pos[self.fixture_id] = (*center, self.top_z)
        model.body_quat[self.fixture_id] = yaw_quat(yaw)
        w = self.wall_ids
        for sign, name in ((1.0, "bin_side_pos"), (-1.0, "bin_side_neg")):  # walls along the long axis
            model.geom_pos[w[name]] = (sign * (inner[0] + t), 0.0, wall_h / 2)
            set_box_half_size(model, w[name], (t, inner[1] + 2 * t, wall_h / 2))
        for sign, name in ((1.0, "bin_end_pos"), (-1.0, "bin_end_neg")):
            model.geom_pos[w[name]] = (0.0, sign * (inner[1] + t), wall_h / 2)
            set_box_half_size(model, w[name], (inner[0], t, wall_h / 2))
        obj = self.objects["object"]
        set_box_half_size(model, obj.geom_ids[0], half)
        model.body_mass[obj.body_id] = mass
        model.body_inertia[obj.body_id] = box_inertia(mass, half)
        self.commit_model_edits(model)
        offset = rng.uniform(-0.008, 0.008)
        xy = center + rot2(yaw) @ np.array([0.0, offset])
        obj.set_pose(data, (*xy, self.top_z + half[2] + 0.0005), yaw_quat(yaw))

    def long_axis(self) -> np.ndarray:
        """Unit vector (world xy) along the bin's long axis."""
        return rot2(self.bin_yaw) @ np.array([0.0, 1.0])

    def report_parts(self, model, data) -> dict:
        p = self.objects["object"].pos(data)
        local = rot2(self.bin_yaw).T @ (p[:2] - self.bin_center)
        inside = bool(np.all(np.abs(local) < self.bin_inner) and p[2] - self.top_z < self.wall_height)
        return {"in_bin": inside}


#: NarrowBin lift speed at most (m per control step) for a gripper with one fixed jaw: the SO-101
#: / Koch jaw's grip on the box's end faces slips at its own 2 cm per step (6/10 on franka_panda,
#: 2-3/5 on the other arms)
BIN_LIFT_SPEED = 0.01


@register_strategy(
    "NarrowBin",
    "suction_from_above",
    ("suction",),
    "seal the cup on the box's top face inside the bin and lift it straight out",
)
def narrowbin_suction(ex: Expert):
    return _pick_box_in_open(ex, "object", lift=0.17, labels={"approach": "approach_above", "grasp": "seal"})


@register_strategy(
    "NarrowBin",
    "rotate_into_end_gaps",
    FINGERS_2,
    "turn the closing axis along the bin, pre-shape to the box and reach down into the end gaps",
)
def narrowbin_fingers(ex: Expert):
    t = ex.task
    p = ex.obj_pos("object")
    half = t.box_half
    prof = ex.profile
    yaw = yaw_near(ex, t.bin_yaw + math.pi / 2, math.pi)  # closing axis along the long axis
    R = down_mat(yaw)
    pre = command_for_half_gap(prof, half[1] + 0.012)
    gap = prof.body_gap
    z_center = p[2] - ex.table_top_z
    z = max(z_center, t.wall_height - gap + 0.008, prof.tip_depth + 0.004)
    z = min(z, 2 * half[2] - 0.012)  # keep the pads on the box
    if prof.gripper_type == "soft":  # fingertips down to the floor: the curl wraps the lower edges
        z = max(prof.tip_depth - SOFT_TIP_PRESS, t.wall_height - gap + 0.008)
    # a gripper with one fixed jaw: its fixed pad onto the box's end face (0 for the others)
    grasp = np.array([p[0], p[1], _z(ex, z)]) + fixed_jaw_shift(prof, float(half[1])) * R[:, 0]
    above = grasp.copy()
    above[2] = _z(ex, t.wall_height + prof.tip_depth + 0.05)
    return [
        MoveTo(
            "approach_above",
            above,
            R,
            grip=pre,
            free=True,
            jitter=0.003,
            tol=0.005,
            max_steps=120,
            description="move above the bin with the closing axis along its long axis, fingers pre-shaped",
        ),
        MoveTo(
            "descend_into_gaps",
            grasp,
            R,
            grip=pre,
            speed=0.012,
            tol=0.003,
            settle=2,
            max_steps=80,
            role="reach",
            description="lower the fingers into the gaps at the box's ends",
        ),
        Actuate("grasp", prof.close_cmd, description="close on the box's end faces"),
        *lift_hold_phases(
            grasp + np.array([0, 0, 0.17]),
            R,
            prof.close_cmd,
            prof.lift_speed if prof.grasp.fixed_pad_offset is None else min(prof.lift_speed, BIN_LIFT_SPEED),
            lift_description="lift the box straight up out of the bin",
            hold_description="hold the box above the bin",
        ),
    ]


@register_strategy(
    "NarrowBin",
    "naive_top_pinch",
    FINGERS_2,
    "baseline: pinch the box from above across its narrower side (the tight axis: fingers hit the walls)",
    default=False,
)
def narrowbin_naive(ex: Expert):
    return _pick_box_in_open(ex, "object", lift=0.17)
