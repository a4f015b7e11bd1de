"""``miga/FoamInsert-v0``: lift a box out of the fitted pocket of a foam insert: the task and its
expert strategies.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from miga_envs.experts.base import Expert, register_strategy
from miga_envs.experts.primitives import (
    down_mat,
    fixed_jaw_shift,
    most_reachable,
    top_grasp_height,
    top_pick_phases,
    yaw_of_mat,
)
from miga_envs.registration import register_task
from miga_envs.tasks.base import LiftHoldTask, SceneLayout, box_inertia, set_box_half_size
from miga_envs.tasks.constrained.shared import FINGERS, MIN_PAD_DEPTH, RIM_CLEARANCE, UP
from miga_envs.tasks.helpers import add_static_box, rot2, yaw_quat


@register_task
class FoamInsert(LiftHoldTask):
    """Lift a box out of the fitted pocket of a foam insert (``miga/FoamInsert-v0``).

    **Scene.** A static foam block (a case's insert, 2-2.8 cm thick, 22 x 22 cm) has a pocket cut
    to the shape of a box (4.4-5.2 x 6-6.8 cm, 6-6.8 cm tall) with 3-5 mm of clearance per side;
    the box stands in it, its lower 2-2.8 cm below the foam's surface. Nothing reaches down beside
    the box: the foam stops fingertips (and a hand's fingers) at its surface.

    **Strategies.** A suction cup seals on the box's top face; finger grippers close across the
    box's narrow side with their fingertips, at any point of the stroke, above the foam.
    (Dexterous hands are not supported: the Shadow hand's power grasp holds a box only where its
    fingers curl under the box's bottom edge, which the foam covers.)

    **Randomization.** Insert centre x in 0.47-0.53 m, y in -0.05..0.05 m, yaw +-0.5 rad; box
    half sizes (0.022-0.026, 0.030-0.034, 0.030-0.034 m), mass 0.08-0.2 kg; clearance 3-5 mm;
    pocket depth 2-2.8 cm.

    **Success rule** (reported in ``info``): ``lifted`` (box centre 0.10 m above its rest height)
    and ``held`` for ``hold_steps`` = 10 consecutive control steps; ``in_pocket`` reports whether
    the box's bottom is still below the foam's surface.
    """

    name = "FoamInsert"
    fixture_body = "insert"
    category = "constrained"
    gripper_types = ("parallel_jaw", "three_finger", "soft", "suction")
    success_height = 0.10
    max_episode_steps = 250
    target = "object"
    instruction_templates = (
        "take the box out of the foam insert",
        "lift the box out of its pocket in the foam",
    )
    gripper_instructions = {
        **dict.fromkeys(
            ("parallel_jaw", "three_finger", "soft"),
            "close across the box's narrow side with the fingertips above the foam and lift it out",
        ),
        "suction": "seal on the box's top face and lift it straight out of the pocket",
    }

    #: half extent of the foam block (x, y) around the pocket centre (m)
    FOAM_HALF = 0.11
    #: pocket depth range (m)
    POCKET_DEPTH = (0.020, 0.028)
    #: object parameters (the ``novel`` variant overrides them): the box's half-size ranges
    #: (narrow side, wide side, height), mass range, colour, friction
    BOX_HALF = ((0.022, 0.026), (0.030, 0.034), (0.030, 0.034))
    BOX_MASS = (0.08, 0.20)
    BOX_RGBA = (0.2, 0.45, 0.85, 1.0)
    BOX_FRICTION = (1.0, 0.005, 0.0001)
    variants = {
        "novel": {
            "BOX_HALF": ((0.020, 0.023), (0.026, 0.030), (0.033, 0.036)),
            "BOX_MASS": (0.12, 0.25),
            "BOX_RGBA": (0.9, 0.5, 0.15, 1.0),
            "BOX_FRICTION": (0.8, 0.005, 0.0001),
        }
    }
    variant_descriptions = {
        "train": "a blue box: 4.4-5.2 x 6-6.8 x 6-6.8 cm, 0.08-0.20 kg, friction 1.0",
        "novel": "a slimmer, taller orange box: 4-4.6 x 5.2-6 x 6.6-7.2 cm, 0.12-0.25 kg, friction 0.8",
    }

    def build(self, spec: mujoco.MjSpec, layout: SceneLayout) -> None:
        self.top_z = layout.table_top_z
        c = layout.workspace_center
        self.fixture = spec.worldbody.add_body(name="insert", pos=[c[0], c[1], self.top_z])
        for n in ("foam_xpos", "foam_xneg", "foam_ypos", "foam_yneg"):
            add_static_box(self.fixture, n, (0.01, 0.01, 0.01), (0.0, 0.0, 0.01), rgba=(0.2, 0.2, 0.22, 1.0))
        self.add_free_box(
            spec,
            "object",
            (0.024, 0.032, 0.032),
            0.15,
            (c[0], c[1], self.top_z + 0.04),
            rgba=self.BOX_RGBA,
            friction=self.BOX_FRICTION,
        )

    def bind(self, model: mujoco.MjModel, scene) -> None:
        super().bind(model, scene)
        self.fixture_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "insert")
        self.foam_ids = {
            n: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, n)
            for n in ("foam_xpos", "foam_xneg", "foam_ypos", "foam_yneg")
        }

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        center = np.array([0.5 + rng.uniform(-0.03, 0.03), rng.uniform(-0.05, 0.05)])
        yaw = float(rng.uniform(-0.5, 0.5))
        half = np.array([rng.uniform(*r) for r in self.BOX_HALF])
        mass = float(rng.uniform(*self.BOX_MASS))
        clearance = float(rng.uniform(0.003, 0.005))
        depth = float(rng.uniform(*self.POCKET_DEPTH))
        px, py = half[0] + clearance, half[1] + clearance  # pocket half sizes
        f = self.FOAM_HALF
        self.insert_center, self.insert_yaw, self.box_half = center, yaw, half
        self.pocket_half, self.foam_depth = np.array([px, py]), depth
        model.body_pos[self.fixture_id] = (*center, self.top_z)
        model.body_quat[self.fixture_id] = yaw_quat(yaw)
        g = self.foam_ids
        # two slabs beside the pocket along x (full length in y), two closing it along y
        for sign, n in ((1.0, "foam_xpos"), (-1.0, "foam_xneg")):
            model.geom_pos[g[n]] = (sign * (px + f) / 2, 0.0, depth / 2)
            set_box_half_size(model, g[n], ((f - px) / 2, f, depth / 2))
        for sign, n in ((1.0, "foam_ypos"), (-1.0, "foam_yneg")):
            model.geom_pos[g[n]] = (0.0, sign * (py + f) / 2, depth / 2)
            set_box_half_size(model, g[n], (px, (f - py) / 2, depth / 2))
        obj = self.objects["object"]
        set_box_half_size(model, obj.geom_ids[0], half)
        model.body_mass[obj.body_id] = mass
        model.body_inertia[obj.body_id] = box_inertia(mass, half)
        self.commit_model_edits(model)
        obj.set_pose(data, (*center, self.top_z + half[2] + 0.0005), yaw_quat(yaw))

    @property
    def foam_top_z(self) -> float:
        """World height of the foam's surface."""
        return self.top_z + self.foam_depth

    def report_parts(self, model, data) -> dict:
        p = self.objects["object"].pos(data)
        local = rot2(self.insert_yaw).T @ (p[:2] - self.insert_center)
        inside = bool(np.all(np.abs(local) < self.pocket_half + 0.01))
        return {"in_pocket": bool(inside and p[2] - self.box_half[2] < self.foam_top_z)}


def _foam_box_pick(ex: Expert, *, above_foam: bool = True) -> list:
    """Top-down pick of the box in the pocket: suction on the top face; fingers across the narrow
    side. With ``above_foam`` the fingertips stay above the foam (else above the table)."""
    t = ex.task
    pr = ex.profile
    p = ex.obj_pos("object")
    half = t.box_half
    top = p[2] + half[2]
    support = t.foam_top_z if above_foam else ex.table_top_z
    if pr.is_suction:
        z = top_grasp_height(pr, p[2], top, support)
        return top_pick_phases(
            ex,
            np.array([p[0], p[1], z]),
            down_mat(yaw_of_mat(ex.tcp_mat)),
            lift=0.16,
            labels={"grasp": "seal"},
        )
    z = max(p[2], support + pr.reach_depth + RIM_CLEARANCE)
    z = min(z, top - MIN_PAD_DEPTH + pr.reach_depth)
    # closing axis across the narrow side (box x): of the half-turn choices the one reached best
    yaw = t.insert_yaw
    cands = [down_mat(yaw + k * math.pi) for k in (0, 1, -1)]
    g = np.array([p[0], p[1], z])
    k = most_reachable(ex.env, g + 0.08 * UP, cands)
    g = g + fixed_jaw_shift(pr, half[0]) * cands[k][:, 0]
    return top_pick_phases(ex, g, cands[k], lift=0.16, approach_height=0.08)


@register_strategy(
    "FoamInsert", "seal_on_top", ("suction",), "seal the cup on the box's top face and lift it out"
)
def foam_suction(ex: Expert):
    return _foam_box_pick(ex)


@register_strategy(
    "FoamInsert",
    "pinch_above_foam",
    FINGERS,
    "close across the box's narrow side, fingertips held above the foam",
)
def foam_pinch(ex: Expert):
    return _foam_box_pick(ex)


@register_strategy(
    "FoamInsert",
    "pinch_box_middle",
    FINGERS,
    "baseline: grasp the box at its middle as if it stood free (the fingertips land on the foam)",
    default=False,
)
def foam_naive(ex: Expert):
    return _foam_box_pick(ex, above_foam=False)
