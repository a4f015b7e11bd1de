"""``miga/WetPaintBox-v0``: lift a box whose top face is wet paint, never touching the paint: the task
and its expert strategies.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from miga_envs.experts.base import Actuate, Expert, register_strategy
from miga_envs.experts.primitives import (
    down_mat,
    most_reachable,
    side_orientations,
    side_pick_phases,
    tip_reach,
    top_pick_phases,
    yaw_near,
)
from miga_envs.registration import register_task
from miga_envs.tasks.base import LiftHoldTask, SceneLayout, box_inertia, set_box_half_size
from miga_envs.tasks.helpers import add_free_body, add_object_geom, find_geom, set_body_inertia, yaw_quat
from miga_envs.tasks.semantic.shared import (
    BOX,
    PINCHED_SOLREF,
    _approach_descend,
    _lift_hold,
    _toward_centre_line,
    side_seal_phases,
)


@register_task
class WetPaintBox(LiftHoldTask):
    """Lift a box whose top face is wet paint, never touching the paint (``miga/WetPaintBox-v0``).

    **Scene.** A wooden box (4.0-4.6 cm x 4.2-5.0 cm, 6.4-7.4 cm high, 0.10-0.18 kg) stands on the
    table; its top face has just been painted (a glossy layer 3 mm thick, inset 4 mm from the
    edges: only something pressing on the top face touches it).

    **Randomization.** Position x in 0.46-0.54 m, y in -0.05..0.05 m, yaw -pi..pi; sizes and mass
    as above.

    **Success rule** (reported in ``info``): ``lifted`` (the box 0.10 m above its rest height) and
    ``held`` (the gripper touches the box's sides or bottom, not the paint) for ``hold_steps`` = 10
    consecutive control steps, and ``paint_contact`` (the gripper touched the paint at some step
    since the reset) stays False throughout (constraint ``paint_untouched``).

    **Gripper strategies.** The three-finger and soft grippers have long fingers: they close
    across the box's narrow sides from above, pads low on the sides and palm / manifold above the
    paint (``pinch_sides_below_paint``). A parallel jaw's fingers are shorter than the box: from
    above, its housing (the Koch and SO-101 jaws' servo) lands on the paint before the pads are
    low enough, so it turns horizontal and closes across the box from the side, below the paint
    (``side_pinch_below_paint``). A suction cup can only seal on a flat face, and the top one is
    wet: it turns horizontal and seals on the side face that looks towards the table's centre
    line, a wide cup's rim 1 cm below the painted edge (``side_seal``). Not supported: dexterous
    (with the three-finger plan the Inspire hand keeps off the paint, 5/5, but the Shadow hand's
    cage presses the box up against its palm and touches the paint, 0/5).
    """

    name = "WetPaintBox"
    category = "semantic"
    gripper_types = ("parallel_jaw", "three_finger", "soft", "suction")
    success_height = 0.10
    max_episode_steps = 250
    target = "box"
    PAINT_HALF_THICKNESS = 0.0015
    PAINT_INSET = 0.004
    #: object parameters (the ``novel`` variant overrides them): half-size ranges (x: the narrow
    #: side, y, z), mass range, box and paint colours, friction
    BOX_HALF = ((0.020, 0.023), (0.021, 0.025), (0.032, 0.037))
    MASS = (0.10, 0.18)
    BOX_RGBA = (0.78, 0.62, 0.42, 1.0)
    PAINT_RGBA = (0.1, 0.55, 0.3, 1.0)
    BOX_FRICTION = (1.0, 0.005, 0.0001)
    variants = {
        "novel": {
            "BOX_HALF": ((0.018, 0.020), (0.019, 0.022), (0.036, 0.040)),
            "MASS": (0.08, 0.15),
            "BOX_RGBA": (0.9, 0.9, 0.88, 1.0),
            "PAINT_RGBA": (0.75, 0.1, 0.15, 1.0),
            "BOX_FRICTION": (0.85, 0.005, 0.0001),
        }
    }
    variant_descriptions = {
        "train": "a wooden box, top painted green: 4.0-4.6 x 4.2-5.0 x 6.4-7.4 cm, 0.10-0.18 kg, friction 1.0",
        "novel": "a slimmer, taller white box, top painted red: 3.6-4.0 x 3.8-4.4 x 7.2-8.0 cm, "
        "0.08-0.15 kg, friction 0.85",
    }
    instruction_templates = (
        "lift the box without touching its freshly painted top",
        "pick up the box, keeping off the wet paint on its top face",
    )
    gripper_instructions = {
        "parallel_jaw": "come in from the side with the tcp horizontal, close across the box below the paint and lift it",
        **dict.fromkeys(
            ("three_finger", "soft"),
            "close across the box's narrow sides from above, the palm clear of the wet top, and lift it",
        ),
        "suction": "turn the cup horizontal, seal on one of the box's side faces and lift it",
    }

    def build(self, spec: mujoco.MjSpec, layout: SceneLayout) -> None:
        self.top_z = layout.table_top_z
        c = layout.workspace_center
        body = add_free_body(self, spec, "box", (c[0], c[1], self.top_z + 0.035))
        # a softer contact than the tasks' default (see PINCHED_SOLREF)
        add_object_geom(
            body,
            "box_body",
            BOX,
            (0.026, 0.03, 0.03),
            (0, 0, 0),
            0.14,
            self.BOX_RGBA,
            self.BOX_FRICTION,
            solref=PINCHED_SOLREF,
        )
        add_object_geom(
            body,
            "box_paint",
            BOX,
            (0.022, 0.026, self.PAINT_HALF_THICKNESS),
            (0, 0, 0.03 + self.PAINT_HALF_THICKNESS),
            0.001,
            self.PAINT_RGBA,
        )

    def bind(self, model: mujoco.MjModel, scene) -> None:
        super().bind(model, scene)
        self.body_geom = find_geom(model, "box_body")
        self.paint_geom = find_geom(model, "box_paint")

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        xy = np.array([0.5 + rng.uniform(-0.04, 0.04), rng.uniform(-0.05, 0.05)])
        yaw = rng.uniform(-math.pi, math.pi)
        half = np.array([rng.uniform(*r) for r in self.BOX_HALF])
        mass = rng.uniform(*self.MASS)
        self.box_half = half
        set_box_half_size(model, self.body_geom, half)
        ph = self.PAINT_HALF_THICKNESS
        paint = np.array([half[0] - self.PAINT_INSET, half[1] - self.PAINT_INSET, ph])
        set_box_half_size(model, self.paint_geom, paint)
        model.geom_pos[self.paint_geom] = (0, 0, half[2] + ph)
        box = self.objects["box"]
        set_body_inertia(model, box.body_id, [(mass, (0, 0, 0), box_inertia(mass, half))])
        self.commit_model_edits(model)
        box.set_pose(data, (*xy, self.top_z + half[2] + 0.0005), yaw_quat(yaw))

    def reset_trackers(self, model, data) -> None:
        self.paint_contact = self.contacts.touches_geoms(data, [self.paint_geom])

    def update_trackers(self, model, data) -> None:
        self.paint_contact = self.paint_contact or self.contacts.touches_geoms(data, [self.paint_geom])

    def is_held(self, model, data) -> bool:
        return self.contacts.touches_geoms(data, [self.body_geom])

    def constraint_parts(self, model, data) -> dict[str, bool]:
        return {"paint_untouched": not self.paint_contact}

    def report_parts(self, model, data) -> dict:
        return {"paint_contact": bool(self.paint_contact)}


def _paint_box_axes(ex: Expert):
    t = ex.task
    Rb = ex.obj_mat("box")
    return t, ex.obj_pos("box"), Rb[:2, 0] / np.linalg.norm(Rb[:2, 0]), Rb[:2, 1] / np.linalg.norm(Rb[:2, 1])


def _paint_face_towards(ex: Expert, a0):
    """The side face to come in on: of the faces whose inward direction lies within 60 degrees
    of the approach ``a0``, the one whose horizontal tcp the arm reaches best at the box (wrist
    limits); its outward normal, distance from the centre, and the half width across it."""
    t, p, ax, ay = _paint_box_axes(ex)
    h = t.box_half
    faces = [(ax, h[0], h[1]), (-ax, h[0], h[1]), (ay, h[1], h[0]), (-ay, h[1], h[0])]
    faces.sort(key=lambda f: float(np.dot(f[0], a0)))
    cands = [f for f in faces if -float(np.dot(f[0], a0)) >= 0.5] or faces[:1]
    mats = [side_orientations(ex, -f[0])[0] for f in cands]
    return cands[most_reachable(ex.env, p, mats)]


@register_strategy(
    "WetPaintBox",
    "side_pinch_below_paint",
    ("parallel_jaw",),
    "come in from the side with the tcp horizontal, close across the box below the paint, lift",
)
def paint_side_pinch(ex: Expert):
    t = ex.task
    prof = ex.profile
    p = ex.obj_pos("box")
    n, depth, _ = _paint_face_towards(ex, _toward_centre_line(ex, "box"))
    approach = -n
    R, R_down = side_orientations(ex, approach)
    top_h = p[2] - ex.table_top_z + t.box_half[2]
    z = min(max(p[2] - ex.table_top_z, prof.half_y + 0.004), top_h - 0.02)
    grasp = np.array([p[0], p[1], ex.table_top_z + z])
    standoff = grasp - np.r_[approach * (depth + 0.06), 0.0]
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
        descriptions={
            "orient": "pitch the tcp horizontal beside the box",
            "approach_side": "lower to the box's middle beside it",
            "insert": "move in so the jaws straddle the box",
            "grasp": "close across the box's sides, below the paint",
            "lift": "lift the box",
            "hold": "hold the box still",
        },
    )


@register_strategy(
    "WetPaintBox",
    "pinch_sides_below_paint",
    ("three_finger", "soft"),
    "close across the narrow sides from above, pads low on the sides, palm above the wet top, lift",
)
def paint_pinch(ex: Expert):
    prof = ex.profile
    t, p, ax, ay = _paint_box_axes(ex)
    half = t.box_half
    across = ax if half[0] <= half[1] else ay
    top_h = p[2] - ex.table_top_z + half[2]
    low = prof.tip_depth + 0.002 if prof.gripper_type == "soft" else tip_reach(ex) + 0.004
    # the pads (and the finger parts above them) stay 1 cm below the top edge
    z = max(min(p[2] - ex.table_top_z, top_h - prof.pad_up - 0.010), low)
    R = down_mat(yaw_near(ex, math.atan2(across[1], across[0]), math.pi))
    grasp = np.array([p[0], p[1], ex.table_top_z + z])
    return [
        *_approach_descend(ex, grasp, R, prof.open_cmd, "box, fingers open beside its sides"),
        Actuate("grasp", prof.close_cmd, description="close across the box's sides, below the paint"),
        *_lift_hold(grasp, R, prof.close_cmd, prof.lift_speed, "box"),
    ]


@register_strategy(
    "WetPaintBox",
    "side_seal",
    ("suction",),
    "turn the cup horizontal and seal on the side face towards the table's centre line, lift",
)
def paint_side_seal(ex: Expert):
    p = ex.obj_pos("box")
    n, d, _ = _paint_face_towards(ex, _toward_centre_line(ex, "box"))
    # at the face's middle, but a wide cup's rim at least 1 cm below the painted top edge (the
    # box tilts a little on the cup as it lifts)
    top_h = p[2] - ex.table_top_z + ex.task.box_half[2]
    z = min(p[2] - ex.table_top_z, top_h - ex.profile.aperture / 2 - 0.010)
    return side_seal_phases(ex, p[:2], n, d, z, "box")


@register_strategy(
    "WetPaintBox",
    "naive_top_pick",
    ("parallel_jaw", "three_finger", "soft", "suction"),
    "baseline: the ordinary top-down pick (a cup seals on the top face)",
    default=False,
)
def paint_naive(ex: Expert):
    t, p, ax, ay = _paint_box_axes(ex)
    half = t.box_half
    across = ax if half[0] <= half[1] else ay
    if ex.profile.is_suction:
        z = p[2] + half[2] + 2 * t.PAINT_HALF_THICKNESS + ex.profile.grasp_z_offset
    else:
        z = max(p[2], ex.table_top_z + tip_reach(ex) + 0.004)
    R = down_mat(yaw_near(ex, math.atan2(across[1], across[0]), math.pi))
    return top_pick_phases(ex, np.array([p[0], p[1], z]), R, 0.15)
