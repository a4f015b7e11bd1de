"""``semantic`` tasks: what the object is for decides where and how hard it may be held.

- :class:`UprightCup` (``miga/UprightCup-v0``): a filled cup must be lifted by its body, never
  touching its rim, and stay upright (tilt limit) throughout.
- :class:`ToolHandle` (``miga/ToolHandle-v0``): a hammer-like tool must be lifted by its handle;
  touching its head at any time fails the episode.
- :class:`FragileBox` (``miga/FragileBox-v0``): a fragile box is crushed (failure) as soon as the
  gripper presses on it harder than its crush force; a sturdy distractor box stands next to it.

Six more semantic tasks with household objects (HotPan, RipeFruit, WetPaintBox, LooseLidJar,
PaintBucket, KitchenKnife) live in :mod:`miga_envs.tasks.semantic_household` (:data:`miga_envs.tasks.TASK_MODULES` loads
both). The category's page is docs/tasks_semantic.md.

The rules track their constraint over the whole episode (from the end of the settling steps):
``info`` reports the running record (``max_tilt_deg``, ``rim_contact``, ``head_contact``,
``max_grip_force``) next to the current values. See :class:`~miga_envs.tasks.base.LiftHoldTask`
for the shared lift-and-hold part of the rule.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from miga_envs.gripper_types import FINGERED_TYPES
from miga_envs.registration import register_task
from miga_envs.tasks.base import LiftHoldTask, SceneLayout, box_inertia, refuse_cells, set_box_half_size
from miga_envs.tasks.helpers import (
    add_free_body,
    add_object_geom,
    cylinder_inertia,
    find_geom,
    rot2,
    set_body_inertia,
    set_cylinder_size,
    tilt_deg,
    yaw_quat,
)

BOX = mujoco.mjtGeom.mjGEOM_BOX
CYLINDER = mujoco.mjtGeom.mjGEOM_CYLINDER


# --- UprightCup ---------------------------------------------------------------------------------
@register_task
class UprightCup(LiftHoldTask):
    """Lift a filled cup by its body and keep it upright (``miga/UprightCup-v0``).

    **Scene.** A cylindrical cup (radius 2.8-3.2 cm, 9.5-11 cm tall) full of liquid stands on the
    table. Its top 2.5 cm is the rim band (a separate geom, white: where lips touch), the rest is
    the body (blue).

    **Strategies.** A parallel jaw's fingers are shorter than the rim band: from above, its
    housing lands on the rim before its pads reach the body, so it comes in from the side (tcp
    horizontal) and closes across the body at the centre-of-mass height. The three-finger
    gripper and the soft gripper have long fingers: they straddle the cup from above and close
    on the body, palm / manifold high above the rim. All lift slowly. Suction is not supported
    (the cup's top is open).

    **Randomization.** Position x in 0.46-0.54 m, y in -0.05..0.05 m, yaw; radius, body height
    7-8.5 cm, filled mass 0.20-0.35 kg.

    **Success rule** (reported in ``info``): ``lifted`` (cup 0.10 m above its rest height) and
    ``held`` (the gripper touches the cup's body) for ``hold_steps`` = 10 consecutive control steps,
    and the constraint holds throughout the episode: ``max_tilt_deg`` (largest tilt of the cup axis
    from vertical since the reset) stays at or below ``tilt_limit_deg`` = 15 and ``rim_contact``
    (the gripper touched the rim at some step since the reset) stays False. ``tilt_deg`` is the
    current tilt, ``upright`` whether the tilt record is within the limit.
    """

    name = "UprightCup"
    # tabletop arms: not the SO-101: its soft fingers succeed (20/20) but its jaws' side pinch
    # needs a horizontal tcp the 5 joints cannot hold (0/20) (`bench/bench_expert_success.py
    # --tasks UprightCup --platforms so101 --episodes 20`, tasks opened to so101 for the
    # measurement)
    category = "semantic"
    gripper_types = ("parallel_jaw", "three_finger", "soft")
    success_height = 0.10
    max_episode_steps = 250
    hold_steps = 10
    target = "cup"
    tilt_limit_deg = 15.0
    RIM_HALF = 0.0125
    #: object parameters (the ``novel`` variant overrides them): radius, body-height and filled
    #: mass ranges, body colour, friction of body and rim
    RADIUS = (0.028, 0.032)
    BODY_HEIGHT = (0.070, 0.085)
    MASS = (0.20, 0.35)
    BODY_RGBA = (0.2, 0.45, 0.8, 1.0)
    CUP_FRICTION = (1.0, 0.005, 0.0001)
    variants = {
        "novel": {
            "RADIUS": (0.025, 0.0275),
            "BODY_HEIGHT": (0.064, 0.072),
            "MASS": (0.15, 0.25),
            "BODY_RGBA": (0.8, 0.35, 0.2, 1.0),
            "CUP_FRICTION": (0.8, 0.005, 0.0001),
        }
    }
    variant_descriptions = {
        "train": "a blue mug: radius 2.8-3.2 cm, body 7-8.5 cm + 2.5 cm rim, filled 0.20-0.35 kg, friction 1.0",
        "novel": "a slimmer, shorter terracotta mug: radius 2.5-2.75 cm, body 6.4-7.2 cm + 2.5 cm rim, "
        "filled 0.15-0.25 kg, friction 0.8",
    }
    instruction_templates = (
        "lift the full mug by its body, keeping it upright and away from the rim",
        "pick up the filled mug without spilling and without touching its rim",
    )
    gripper_instructions = {
        "parallel_jaw": "come in from the side with the tcp horizontal, close across the mug's body and lift it slowly, upright",
        "three_finger": "wrap the three fingers round the mug's body with the palm high above the rim and lift it slowly",
        "soft": "straddle the mug from above, close the long soft fingers on its lower body and lift it slowly",
    }

    def build(self, spec: mujoco.MjSpec, layout: SceneLayout) -> None:
        self.top_z = layout.table_top_z
        c = layout.workspace_center
        body = add_free_body(self, spec, "cup", (c[0], c[1], self.top_z))
        add_object_geom(
            body, "cup_body", CYLINDER, (0.03, 0.04), (0, 0, 0.04), 0.2, self.BODY_RGBA, self.CUP_FRICTION
        )
        add_object_geom(
            body,
            "cup_rim",
            CYLINDER,
            (0.03, self.RIM_HALF),
            (0, 0, 0.08 + self.RIM_HALF),
            0.02,
            (0.95, 0.95, 0.95, 1.0),
            self.CUP_FRICTION,
        )
        body.add_geom(
            name="cup_liquid",
            type=CYLINDER,
            size=[0.026, 0.001],
            pos=[0, 0, 0.096],
            rgba=[0.45, 0.25, 0.1, 1],
            contype=0,
            conaffinity=0,
            density=0,
            group=2,
        )

    def bind(self, model: mujoco.MjModel, scene) -> None:
        super().bind(model, scene)
        self.body_geom = find_geom(model, "cup_body")
        self.rim_geom = find_geom(model, "cup_rim")
        self.liquid_geom = find_geom(model, "cup_liquid")

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        xy = np.array([0.5 + rng.uniform(-0.04, 0.04), rng.uniform(-0.05, 0.05)])
        yaw = rng.uniform(-math.pi, math.pi)
        r = rng.uniform(*self.RADIUS)
        hb = rng.uniform(*self.BODY_HEIGHT) / 2  # body half height
        mass = rng.uniform(*self.MASS)
        rh = self.RIM_HALF
        self.radius, self.body_half_height, self.height = r, hb, 2 * hb + 2 * rh
        set_cylinder_size(model, self.body_geom, r, hb)
        model.geom_pos[self.body_geom] = (0, 0, hb)
        set_cylinder_size(model, self.rim_geom, r, rh)
        model.geom_pos[self.rim_geom] = (0, 0, 2 * hb + rh)
        set_cylinder_size(model, self.liquid_geom, r - 0.004, 0.001)
        model.geom_pos[self.liquid_geom] = (0, 0, 2 * hb + 2 * rh + 0.0005)
        # the liquid fills the body: mass split by height
        m_body = mass * (2 * hb) / (2 * hb + 2 * rh)
        m_rim = mass - m_body
        cup = self.objects["cup"]
        set_body_inertia(
            model,
            cup.body_id,
            [
                (m_body, (0, 0, hb), cylinder_inertia(m_body, r, hb)),
                (m_rim, (0, 0, 2 * hb + rh), cylinder_inertia(m_rim, r, rh)),
            ],
        )
        self.commit_model_edits(model)
        cup.set_pose(data, (*xy, self.top_z + 0.0005), yaw_quat(yaw))

    def reset_trackers(self, model, data) -> None:
        self.max_tilt = tilt_deg(self.objects["cup"].quat(data))
        self.rim_contact = self.contacts.touches_geoms(data, [self.rim_geom])

    def update_trackers(self, model, data) -> None:
        self.max_tilt = max(self.max_tilt, tilt_deg(self.objects["cup"].quat(data)))
        self.rim_contact = self.rim_contact or self.contacts.touches_geoms(data, [self.rim_geom])

    def is_held(self, model, data) -> bool:
        return self.contacts.touches_geoms(data, [self.body_geom])

    def constraint_parts(self, model, data) -> dict[str, bool]:
        return {"upright": bool(self.max_tilt <= self.tilt_limit_deg), "rim_untouched": not self.rim_contact}

    def report_parts(self, model, data) -> dict:
        return {
            "tilt_deg": tilt_deg(self.objects["cup"].quat(data)),
            "max_tilt_deg": float(self.max_tilt),
            "tilt_limit_deg": float(self.tilt_limit_deg),
            "rim_contact": bool(self.rim_contact),
        }


# --- ToolHandle ---------------------------------------------------------------------------------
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
    hold_steps = 10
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


# --- FragileBox ---------------------------------------------------------------------------------
@register_task
class FragileBox(LiftHoldTask):
    """Lift a fragile box without crushing it (``miga/FragileBox-v0``).

    **Scene.** A light, fragile box (an egg carton: 4-4.8 cm wide, 4.4-5.6 cm high, 40-100 g,
    pale yellow) and a sturdy distractor box (grey, 4.5 cm, 300 g) 11-14 cm to its side.

    **Strategies.** A soft gripper closes at full pressure: its compliant fingers saturate at
    about 20-30 N on this box, under the crush force. A rigid gripper (parallel jaw, three
    fingers) at full command squeezes with 140-470 N and crushes it, so it closes slowly, stops
    when its fingers touch and settles on a light grip force (a force-controlled gripper's
    gentle grasp), then lifts slowly. A dexterous hand at full command squeezes with 45-75 N;
    it has no aperture table or grip stiffness to plan a close with, so it cages the box and
    curls its synergy by force feedback alone until a light grip force is reached. Suction is not
    supported (the vacuum's 40-80 N holding force reaches or exceeds the crush force).

    **Randomization.** Position x in 0.46-0.54 m, y in -0.05..0.05 m, yaw -pi/4..pi/4; sizes and
    mass as above; crush force 35-40 N; the distractor on a random side.

    **Success rule** (reported in ``info``): ``lifted`` (box 0.10 m above its rest height) and
    ``held`` for ``hold_steps`` = 10 consecutive control steps, and the box is not crushed
    throughout the episode: ``max_grip_force`` (largest total normal force of the gripper's contacts
    on the box, sampled every control step since the reset) stays at or below ``crush_force``;
    ``grip_force`` is the current value, ``crushed`` whether the record went over the limit.
    """

    name = "FragileBox"
    # tabletop arms: not the SO-101: its soft fingers succeed (20/20) but its jaws do not keep
    # the gentle grip through the lift (0/20) (`bench/bench_expert_success.py --tasks
    # FragileBox --platforms so101 --episodes 20`, tasks opened to so101 for the measurement)
    category = "semantic"
    gripper_types = FINGERED_TYPES
    success_height = 0.10
    max_episode_steps = 250
    hold_steps = 10
    target = "fragile"
    # the tabletop arms' jaws with their provisional (unmeasured) grasp values never keep the gentle
    # grip through the lift (bench/bench_expert_success.py --tasks FragileBox: 0/20 on franka_panda,
    # 0/5 on the other arms, also on the code before the suite grew)
    unsupported_cells = refuse_cells(
        ("so101_jaw", "koch_jaw", "openarm_gripper"),
        ("*",),
        "the force-limited close with this jaw's provisional grasp values drops or crushes the box (0/20)",
    )
    #: object parameters (the ``novel`` variant overrides them): the fragile box's half-size
    #: ranges (x, y, z), mass range, crush-force range (N), colour, friction
    FRAGILE_HALF = ((0.020, 0.024), (0.020, 0.024), (0.022, 0.028))
    FRAGILE_MASS = (0.04, 0.10)
    CRUSH_FORCE = (35.0, 40.0)
    FRAGILE_RGBA = (0.97, 0.88, 0.55, 1.0)
    FRAGILE_FRICTION = (1.0, 0.005, 0.0001)
    variants = {
        "novel": {
            "FRAGILE_HALF": ((0.017, 0.020), (0.017, 0.020), (0.028, 0.033)),
            "FRAGILE_MASS": (0.03, 0.07),
            "CRUSH_FORCE": (36.0, 41.0),
            "FRAGILE_RGBA": (0.75, 0.88, 0.97, 1.0),
            "FRAGILE_FRICTION": (0.85, 0.005, 0.0001),
        }
    }
    variant_descriptions = {
        "train": "a pale-yellow egg box: 4-4.8 x 4-4.8 x 4.4-5.6 cm, 0.04-0.10 kg, crush force 35-40 N, friction 1.0",
        "novel": "a slimmer, taller pale-blue pastry box: 3.4-4 x 3.4-4 x 5.6-6.6 cm, 0.03-0.07 kg, "
        "crush force 36-41 N, friction 0.85",
    }
    instruction_templates = (
        "gently pick up the fragile egg box without crushing it",
        "lift the fragile box gently, do not squeeze it",
    )
    gripper_instructions = {
        **dict.fromkeys(
            ("parallel_jaw", "three_finger"),
            "close step by step until a light grip force is reached, then hold that command and lift the box",
        ),
        "soft": "close the compliant fingers at full pressure (they cannot squeeze hard enough to crush the box) and lift it",
        "dexterous": "cage the box in the open hand, curl the fingers by feel to a light grip and lift it",
    }

    def build(self, spec: mujoco.MjSpec, layout: SceneLayout) -> None:
        self.top_z = layout.table_top_z
        c = layout.workspace_center
        self.add_free_box(
            spec,
            "fragile",
            (0.022, 0.022, 0.025),
            0.06,
            (c[0], c[1], self.top_z + 0.03),
            rgba=self.FRAGILE_RGBA,
            friction=self.FRAGILE_FRICTION,
        )
        self.add_free_box(
            spec,
            "distractor",
            (0.0225, 0.0225, 0.0225),
            0.3,
            (c[0], c[1] + 0.12, self.top_z + 0.03),
            rgba=(0.45, 0.45, 0.48, 1.0),
        )

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        xy = np.array([0.5 + rng.uniform(-0.04, 0.04), rng.uniform(-0.05, 0.05)])
        yaw = rng.uniform(-math.pi / 4, math.pi / 4)
        half = np.array([rng.uniform(*r) for r in self.FRAGILE_HALF])
        mass = rng.uniform(*self.FRAGILE_MASS)
        self.crush_force = float(rng.uniform(*self.CRUSH_FORCE))
        side = 1.0 if rng.uniform() < 0.5 else -1.0
        gap = rng.uniform(0.11, 0.14)
        d_yaw = rng.uniform(-math.pi / 4, math.pi / 4)
        self.box_half = half
        obj = self.objects["fragile"]
        set_box_half_size(model, obj.geom_ids[0], half)
        model.body_mass[obj.body_id] = mass
        model.body_inertia[obj.body_id] = box_inertia(mass, half)
        self.commit_model_edits(model)
        obj.set_pose(data, (*xy, self.top_z + half[2] + 0.0005), yaw_quat(yaw))
        d = self.objects["distractor"]
        dxy = xy + rot2(0.0) @ np.array([0.0, side * gap])
        d.set_pose(data, (*dxy, self.top_z + 0.0225 + 0.0005), yaw_quat(d_yaw))

    def grip_force(self, model, data) -> float:
        return self.contacts.normal_force(data, self.objects["fragile"].body_id)

    def reset_trackers(self, model, data) -> None:
        self.max_force = self.grip_force(model, data)

    def update_trackers(self, model, data) -> None:
        self.max_force = max(self.max_force, self.grip_force(model, data))

    def constraint_parts(self, model, data) -> dict[str, bool]:
        return {"not_crushed": not self.max_force > self.crush_force}

    def report_parts(self, model, data) -> dict:
        return {
            "grip_force": float(self.grip_force(model, data)),
            "max_grip_force": float(self.max_force),
            "crush_force": float(self.crush_force),
            "crushed": bool(self.max_force > self.crush_force),
        }
