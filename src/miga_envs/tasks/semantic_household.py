"""``semantic`` tasks with household objects (registered on import of :mod:`miga_envs.tasks.semantic`).

- :class:`HotPan` (``miga/HotPan-v0``): a saucepan must be lifted by its handle; its hot body must
  never be touched.
- :class:`RipeFruit` (``miga/RipeFruit-v0``): a ripe tomato is bruised (failure) as soon as the
  gripper presses on it harder than its bruise force.
- :class:`WetPaintBox` (``miga/WetPaintBox-v0``): a box with freshly painted top face must be
  lifted without touching the paint.
- :class:`LooseLidJar` (``miga/LooseLidJar-v0``): a jar whose lid only rests on it must be lifted
  by the jar itself (the lid, a separate body, comes away alone).
- :class:`PaintBucket` (``miga/PaintBucket-v0``): a paint bucket must be lifted by its bail handle,
  never touching the paint-smeared bucket.
- :class:`KitchenKnife` (``miga/KitchenKnife-v0``): a kitchen knife must be lifted by its handle,
  never touching the blade.

As in :mod:`miga_envs.tasks.semantic`, the rules track their constraint over the whole episode
(from the end of the settling steps); see :class:`~miga_envs.tasks.base.LiftHoldTask` for the
shared lift-and-hold part of the rule.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from miga_envs.gripper_types import ALL_TYPES, FINGERED_TYPES
from miga_envs.registration import register_task
from miga_envs.tasks.base import LiftHoldTask, SceneLayout, box_inertia, set_box_half_size
from miga_envs.tasks.flat import POROUS_CONAFFINITY, POROUS_CONTYPE
from miga_envs.tasks.helpers import (
    add_free_body,
    add_free_geom,
    add_object_geom,
    cylinder_inertia,
    find_geom,
    set_body_inertia,
    set_cylinder,
    set_cylinder_size,
    set_sphere,
    yaw_quat,
)

#: contact time constant and damping of a flat-faced part pinched between two stiff pads (the
#: WetPaintBox box, the knife's handle): with the tasks' stiffer CONTACT_SOLREF it chatters and its
#: contacts drop out for a control step now and then
PINCHED_SOLREF = (0.01, 1.0)

BOX = mujoco.mjtGeom.mjGEOM_BOX
CYLINDER = mujoco.mjtGeom.mjGEOM_CYLINDER
SPHERE = mujoco.mjtGeom.mjGEOM_SPHERE


# --- HotPan ---------------------------------------------------------------------------------------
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
    hold_steps = 10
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


# --- RipeFruit ------------------------------------------------------------------------------------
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
    hold_steps = 10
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


# --- WetPaintBox ----------------------------------------------------------------------------------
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
    hold_steps = 10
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


# --- LooseLidJar ----------------------------------------------------------------------------------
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
    hold_steps = 10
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


# --- PaintBucket ----------------------------------------------------------------------------------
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
    bits of a porous surface (:data:`miga_envs.tasks.flat.POROUS_CONTYPE`), which no suction pad
    touches (``tests/tasks/test_semantic_household.py`` presses a cup on the bar: no lift).
    """

    name = "PaintBucket"
    category = "semantic"
    gripper_types = FINGERED_TYPES
    success_height = 0.10
    max_episode_steps = 250
    hold_steps = 10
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


# --- KitchenKnife ---------------------------------------------------------------------------------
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
    hold_steps = 10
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
