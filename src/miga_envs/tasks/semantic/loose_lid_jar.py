"""``miga/LooseLidJar-v0``: lift a jar whose lid only rests on it: the task and its expert strategies."""

from __future__ import annotations

import math

import mujoco
import numpy as np

from miga_envs.experts.base import Actuate, Expert, register_strategy
from miga_envs.experts.primitives import (
    down_mat,
    side_orientations,
    side_pick_phases,
    tip_reach,
    top_pick_phases,
    yaw_near,
    yaw_of_mat,
)
from miga_envs.registration import register_task
from miga_envs.tasks.base import LiftHoldTask, SceneLayout
from miga_envs.tasks.helpers import add_free_geom, set_cylinder, yaw_quat
from miga_envs.tasks.semantic.shared import (
    CYLINDER,
    _approach_descend,
    _lift_hold,
    _toward_centre_line,
    side_seal_phases,
)


@register_task
class LooseLidJar(LiftHoldTask):
    """Lift a jar whose lid only rests on it (``miga/LooseLidJar-v0``).

    **Scene.** A glass jar of jam (radius 3.0-3.4 cm, 7.5-9 cm high, 0.20-0.32 kg) stands on the
    table; its lid (1.6-2.0 cm high, 2 mm wider than the jar, 0.02-0.04 kg) is not screwed on: it
    is a separate free body resting on the jar's top. Whatever holds only the lid lifts only
    the lid.

    **Randomization.** Position x in 0.46-0.54 m, y in -0.05..0.05 m, yaw -pi..pi; sizes and
    masses as above.

    **Success rule** (reported in ``info``): ``lifted`` (the jar 0.10 m above its rest height) and
    ``held`` (the gripper touches the jar itself, not only its lid) for ``hold_steps`` = 10
    consecutive control steps; ``lid_lift`` reports how far the lid rose.

    **Gripper strategies.** Three fingers and soft fingers straddle the jar from above and close
    on its body below the lid (``straddle_below_lid``); the small parallel jaws' fingers are
    too short for that (from above the Koch jaw knocks the lid off and topples the jar: 1/5),
    so a parallel jaw comes in from the side, tcp horizontal, and closes across the body
    (``side_pinch_body``). A suction cup on the lid lifts
    only the lid: it turns horizontal and seals on the jar's side wall (``side_seal``). Not
    supported: dexterous (a palm-on-lid wrap lifts the jar with the Inspire hand, 5/5, but the
    Shadow hand's cage, tuned for 5 cm boxes, tips the tall jar over: 0-1/5 over every
    placement tried).
    """

    name = "LooseLidJar"
    category = "semantic"
    gripper_types = ("parallel_jaw", "three_finger", "soft", "suction")
    success_height = 0.10
    max_episode_steps = 250
    target = "jar"
    #: object parameters (the ``novel`` variant overrides them): jar radius, jar height and lid
    #: height ranges, jar and lid mass ranges, colours, jar friction
    RADIUS = (0.030, 0.034)
    HEIGHT = (0.075, 0.090)
    LID_HEIGHT = (0.016, 0.020)
    MASS = (0.20, 0.32)
    LID_MASS = (0.02, 0.04)
    JAR_RGBA = (0.75, 0.2, 0.3, 0.9)
    LID_RGBA = (0.85, 0.75, 0.2, 1.0)
    JAR_FRICTION = (1.0, 0.005, 0.0001)
    variants = {
        "novel": {
            "RADIUS": (0.028, 0.030),
            "HEIGHT": (0.085, 0.098),
            "LID_HEIGHT": (0.014, 0.017),
            "MASS": (0.18, 0.28),
            "LID_MASS": (0.02, 0.03),
            "JAR_RGBA": (0.85, 0.55, 0.15, 0.9),
            "LID_RGBA": (0.3, 0.3, 0.32, 1.0),
            "JAR_FRICTION": (0.85, 0.005, 0.0001),
        }
    }
    variant_descriptions = {
        "train": "a jar of red jam: radius 3.0-3.4 cm, 7.5-9 cm high, 0.20-0.32 kg, friction 1.0; a "
        "loose gold lid 1.6-2.0 cm high, 0.02-0.04 kg",
        "novel": "a slimmer, taller jar of honey: radius 2.8-3.0 cm, 8.5-9.8 cm high, 0.18-0.28 kg, "
        "friction 0.85; a loose grey lid 1.4-1.7 cm high",
    }
    instruction_templates = (
        "pick up the jar; its lid is loose, so hold the jar itself",
        "lift the jar of jam without lifting it by its loose lid",
    )
    gripper_instructions = {
        "parallel_jaw": "come in from the side with the tcp horizontal, close across the jar below the lid and lift it",
        **dict.fromkeys(
            ("three_finger", "soft"),
            "straddle the jar from above and close the fingers on its body below the lid, then lift it",
        ),
        "suction": "turn the cup horizontal, seal on the jar's side wall and lift it",
    }

    def build(self, spec: mujoco.MjSpec, layout: SceneLayout) -> None:
        self.top_z = layout.table_top_z
        c = layout.workspace_center
        add_free_geom(
            self,
            spec,
            "jar",
            CYLINDER,
            (0.032, 0.04, 0),
            0.25,
            (c[0], c[1], self.top_z + 0.04),
            rgba=self.JAR_RGBA,
            friction=self.JAR_FRICTION,
        )
        add_free_geom(
            self,
            spec,
            "lid",
            CYLINDER,
            (0.034, 0.009, 0),
            0.03,
            (c[0], c[1], self.top_z + 0.09),
            rgba=self.LID_RGBA,
        )

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        xy = np.array([0.5 + rng.uniform(-0.04, 0.04), rng.uniform(-0.05, 0.05)])
        yaw = rng.uniform(-math.pi, math.pi)
        r = rng.uniform(*self.RADIUS)
        hh = rng.uniform(*self.HEIGHT) / 2
        lh = rng.uniform(*self.LID_HEIGHT) / 2
        self.radius, self.half_height, self.lid_half_height = r, hh, lh
        jar, lid = self.objects["jar"], self.objects["lid"]
        set_cylinder(model, jar, r, hh, rng.uniform(*self.MASS))
        set_cylinder(model, lid, r + 0.002, lh, rng.uniform(*self.LID_MASS))
        self.commit_model_edits(model)
        jar.set_pose(data, (*xy, self.top_z + hh + 0.0005), yaw_quat(yaw))
        lid.set_pose(data, (*xy, self.top_z + 2 * hh + lh + 0.001), yaw_quat(yaw))

    def is_held(self, model, data) -> bool:
        return self.gripper_touches(data, self.objects["jar"].body_id)

    def report_parts(self, model, data) -> dict:
        lid = self.objects["lid"]
        return {"lid_lift": float(lid.pos(data)[2] - lid.rest_pos[2])}


@register_strategy(
    "LooseLidJar",
    "straddle_below_lid",
    ("three_finger", "soft"),
    "straddle the jar from above, close the long fingers on its body below the lid, lift",
)
def jar_straddle(ex: Expert):
    t = ex.task
    prof = ex.profile
    p = ex.obj_pos("jar")
    top_h = 2 * t.half_height
    z_hi = top_h - prof.pad_up - 0.008  # the pads (and the finger bodies above them) below the lid
    low = prof.tip_depth + 0.002 if prof.gripper_type == "soft" else tip_reach(ex) + 0.004
    z = max(min(p[2] - ex.table_top_z, z_hi), low)
    R = down_mat(yaw_near(ex, yaw_of_mat(ex.tcp_mat), math.pi))
    grasp = np.array([p[0], p[1], ex.table_top_z + z])
    return [
        *_approach_descend(ex, grasp, R, prof.open_cmd, "jar, fingers open round the lid"),
        Actuate("grasp_body", prof.close_cmd, description="close on the jar's body, below the lid"),
        *_lift_hold(grasp, R, prof.close_cmd, 0.010, "jar"),
    ]


@register_strategy(
    "LooseLidJar",
    "side_pinch_body",
    ("parallel_jaw",),
    "come in from the side with the tcp horizontal, close across the body below the lid, lift",
)
def jar_side_pinch(ex: Expert):
    t = ex.task
    prof = ex.profile
    p = ex.obj_pos("jar")
    approach = _toward_centre_line(ex, "jar")
    R, R_down = side_orientations(ex, approach)
    z = min(max(p[2] - ex.table_top_z, prof.half_y + 0.004), 2 * t.half_height - 0.02)
    grasp = np.array([p[0], p[1], ex.table_top_z + z])
    standoff = grasp - np.r_[approach * (t.radius + 0.06), 0.0]
    return side_pick_phases(
        ex,
        R,
        R_down,
        grasp,
        standoff,
        standoff + np.array([0, 0, 0.10]),
        grasp + np.array([0, 0, 0.15]),
        open_cmd=prof.open_cmd,
        insert_cmd=prof.open_cmd,
        close_cmd=prof.close_cmd,
        lift_speed=0.010,
        turn_rise=0.03,
        turn_max_steps=120,
        lift_max_steps=120,
        labels={"grasp": "grasp_body"},
        descriptions={
            "orient": "pitch the tcp horizontal beside the jar",
            "approach_side": "lower to the jar's middle beside it",
            "insert": "move in so the fingers straddle the body",
            "grasp": "close across the body, below the lid",
            "lift": "lift the jar",
            "hold": "hold the jar still",
        },
    )


@register_strategy(
    "LooseLidJar",
    "side_seal",
    ("suction",),
    "turn the cup horizontal and seal on the jar's side wall, lift",
)
def jar_side_seal(ex: Expert):
    t = ex.task
    p = ex.obj_pos("jar")
    a0 = _toward_centre_line(ex, "jar")
    return side_seal_phases(ex, p[:2], -a0, t.radius, p[2] - ex.table_top_z, "jar")


@register_strategy(
    "LooseLidJar",
    "naive_top_pick",
    ("parallel_jaw", "three_finger", "soft", "suction"),
    "baseline: the ordinary top-down pick at the top (a cup seals on the lid)",
    default=False,
)
def jar_naive(ex: Expert):
    t = ex.task
    p = ex.obj_pos("lid")
    if ex.profile.is_suction:
        z = p[2] + t.lid_half_height + ex.profile.grasp_z_offset
    else:
        z = p[2]
    return top_pick_phases(
        ex, np.array([p[0], p[1], z]), down_mat(yaw_near(ex, yaw_of_mat(ex.tcp_mat), math.pi)), 0.15
    )
