"""``constrained`` tasks where a holder, rack or rail decides where the object can be grasped.

- :class:`CupHolder` (``miga/CupHolder-v0``): a can stands in a tight ring (a car's cup holder);
  only its upper part is exposed.
- :class:`FoamInsert` (``miga/FoamInsert-v0``): a box stands in a fitted pocket of a foam insert.
- :class:`BoardStand` (``miga/BoardStand-v0``): a thin board stands upright in a slotted stand
  (a cutting board in its holder); only its top edge and its broad faces above the stand are
  exposed.
- :class:`EggCup` (``miga/EggCup-v0``): a ball rests on a narrow cup stand; a knocked ball falls.
- :class:`BottleRack` (``miga/BottleRack-v0``): a long bottle lies in the two cradles of a rack.
- :class:`BallChannel` (``miga/BallChannel-v0``): a ball lies between two rails with no room for a
  finger across the channel.

Each uses :class:`~miga_envs.tasks.base.LiftHoldTask`; the fixtures are STATIC geometry placed
and turned per episode (their pose is in ``environment_state``). :mod:`miga_envs.tasks.constrained`
imports this module, so the tasks register with the category.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from miga_envs.contact import body_touches
from miga_envs.gripper_types import ALL_TYPES, FINGERED_TYPES
from miga_envs.registration import register_task
from miga_envs.tasks.base import LiftHoldTask, SceneLayout, box_inertia, set_box_half_size
from miga_envs.tasks.flat import SOFT_SOLREF
from miga_envs.tasks.helpers import (
    add_free_geom,
    add_static_box,
    quat_mul,
    rot2,
    set_cylinder,
    set_sphere,
    yaw_quat,
)

#: colour of the holders
HOLDER_RGBA = (0.3, 0.3, 0.35, 1.0)


# --- CupHolder ----------------------------------------------------------------------------------
@register_task
class CupHolder(LiftHoldTask):
    """Take a can out of a tight cup holder (``miga/CupHolder-v0``).

    **Scene.** A static ring (a 12-sided wall, 5.5-7 cm high, like a car's cup holder) stands on
    the table; an upright can (6-6.6 cm across, 11-12.4 cm tall) stands in it with only 4-6 mm
    between its side and the ring. The lower half of the can is out of every gripper's reach:
    fingers closed around the can's middle (where a top-down pinch of a free can goes) land on
    the ring's rim.

    **Strategies.** A suction cup seals on the can's flat lid and draws it straight up; finger
    grippers (parallel jaws, the three-finger gripper, the soft fingers) close across the
    exposed upper part with the fingertips held above the rim. (Dexterous hands are not
    supported: the Shadow hand's power synergy cages an object by tilting it against the palm,
    which an upright can held by the ring does not allow; it lifts no can, held or free.)

    **Randomization.** Holder centre x in 0.47-0.53 m, y in -0.05..0.05 m, yaw free; can radius
    3.0-3.3 cm, half height 5.5-6.2 cm, mass 0.15-0.35 kg; clearance 4-6 mm; ring height 5.5-7 cm.

    **Success rule** (reported in ``info``): ``lifted`` (can centre 0.10 m above its rest height)
    and ``held`` for ``hold_steps`` = 10 consecutive control steps; ``in_holder`` reports whether
    the can's bottom is still below the ring's rim.
    """

    name = "CupHolder"
    fixture_body = "holder"
    category = "constrained"
    gripper_types = ("parallel_jaw", "three_finger", "soft", "suction")
    success_height = 0.10
    max_episode_steps = 250
    hold_steps = 10
    target = "can"
    instruction_templates = (
        "take the can out of its holder",
        "lift the can up and out of the holder",
    )
    gripper_instructions = {
        **dict.fromkeys(
            ("parallel_jaw", "three_finger", "soft"),
            "close across the can's exposed top part with the fingertips above the holder's rim and lift it out",
        ),
        "suction": "seal on the can's lid and draw it straight up out of the holder",
    }

    SEGMENTS = 12
    #: ring height range (m)
    RING_HEIGHT = (0.055, 0.070)
    WALL_HALF_THICK = 0.005
    #: object parameters (the ``novel`` variant overrides them): can radius and half-height
    #: ranges, mass range, colour, friction
    RADIUS = (0.030, 0.033)
    HALF_HEIGHT = (0.055, 0.062)
    MASS = (0.15, 0.35)
    CAN_RGBA = (0.75, 0.1, 0.1, 1.0)
    CAN_FRICTION = (1.0, 0.005, 0.0001)
    variants = {
        "novel": {
            "RADIUS": (0.027, 0.030),
            "HALF_HEIGHT": (0.060, 0.066),
            "MASS": (0.25, 0.40),
            "CAN_RGBA": (0.15, 0.55, 0.3, 1.0),
            "CAN_FRICTION": (0.8, 0.005, 0.0001),
        }
    }
    variant_descriptions = {
        "train": "a red can: 6-6.6 cm across, 11-12.4 cm tall, 0.15-0.35 kg, friction 1.0",
        "novel": "a slimmer, taller green bottle-like can: 5.4-6 cm across, 12-13.2 cm tall, 0.25-0.40 kg, "
        "friction 0.8",
    }

    def build(self, spec: mujoco.MjSpec, layout: SceneLayout) -> None:
        self.top_z = layout.table_top_z
        c = layout.workspace_center
        self.fixture = spec.worldbody.add_body(name="holder", pos=[c[0], c[1], self.top_z])
        for i in range(self.SEGMENTS):
            add_static_box(
                self.fixture, f"holder_wall{i}", (0.01, 0.01, 0.01), (0.0, 0.0, 0.01), rgba=HOLDER_RGBA
            )
        add_free_geom(
            self,
            spec,
            "can",
            mujoco.mjtGeom.mjGEOM_CYLINDER,
            (0.031, 0.058, 0.0),
            0.25,
            (c[0], c[1], self.top_z + 0.06),
            rgba=self.CAN_RGBA,
            friction=self.CAN_FRICTION,
        )

    def bind(self, model: mujoco.MjModel, scene) -> None:
        super().bind(model, scene)
        self.fixture_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "holder")
        self.wall_ids = [
            mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"holder_wall{i}")
            for i in range(self.SEGMENTS)
        ]

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        center = np.array([0.5 + rng.uniform(-0.03, 0.03), rng.uniform(-0.05, 0.05)])
        yaw = rng.uniform(-math.pi, math.pi)
        radius = float(rng.uniform(*self.RADIUS))
        half_h = float(rng.uniform(*self.HALF_HEIGHT))
        mass = float(rng.uniform(*self.MASS))
        clearance = float(rng.uniform(0.004, 0.006))
        ring_h = float(rng.uniform(*self.RING_HEIGHT))
        inner = radius + clearance
        t = self.WALL_HALF_THICK
        # segments of a regular polygon whose inscribed circle is `inner` (a little longer: no gaps)
        half_len = (inner + 2 * t) * math.tan(math.pi / self.SEGMENTS) + 0.001
        self.holder_center, self.radius, self.half_height = center, radius, half_h
        self.inner_radius, self.ring_height = inner, ring_h
        model.body_pos[self.fixture_id] = (*center, self.top_z)
        model.body_quat[self.fixture_id] = yaw_quat(yaw)
        for i, g in enumerate(self.wall_ids):
            a = 2 * math.pi * i / self.SEGMENTS
            model.geom_pos[g] = ((inner + t) * math.cos(a), (inner + t) * math.sin(a), ring_h / 2)
            model.geom_quat[g] = yaw_quat(a)
            set_box_half_size(model, g, (t, half_len, ring_h / 2))
        can = self.objects["can"]
        set_cylinder(model, can, radius, half_h, mass)
        self.commit_model_edits(model)
        offset = rot2(rng.uniform(-math.pi, math.pi)) @ np.array([rng.uniform(0.0, clearance * 0.5), 0.0])
        can.set_pose(data, (*(center + offset), self.top_z + half_h + 0.0005), (1.0, 0.0, 0.0, 0.0))

    @property
    def rim_z(self) -> float:
        """World height of the ring's rim."""
        return self.top_z + self.ring_height

    def report_parts(self, model, data) -> dict:
        p = self.objects["can"].pos(data)
        inside = float(np.linalg.norm(p[:2] - self.holder_center)) < self.inner_radius + 0.01
        return {"in_holder": bool(inside and p[2] - self.half_height < self.rim_z)}


# --- FoamInsert ---------------------------------------------------------------------------------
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
    hold_steps = 10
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


# --- BoardStand ---------------------------------------------------------------------------------
@register_task
class BoardStand(LiftHoldTask):
    """Lift a thin board out of the slot of its stand (``miga/BoardStand-v0``).

    **Scene.** A static stand (two rails 3-4 cm high, like a cutting-board or plate holder) holds
    an upright board (1.6-2.2 cm thick, 12-14 cm wide, 12-14 cm tall) in the slot between them,
    2-3 mm of clearance per side; it stands to one side of the table's centre line, its broad
    faces looking along the table's width (one towards the centre line). Only the
    board's top edge and its broad faces above the rails are exposed. The top edge is narrower
    than a suction cup (a real cup's lip would hang off both faces and leak), and the board is
    wider than a parallel gripper's aperture (no grasp across its width).

    **Strategies.** A suction cup turns horizontal, seals on the broad face that looks towards
    the centre line, above the rails, and draws the board straight up out of the slot; finger grippers
    (parallel jaws, the three-finger gripper, the soft fingers) come from above with the closing
    axis across the board's thickness and pinch its top edge.

    **Randomization.** Side (+y or -y), stand centre x in 0.47-0.53 m, 3-6 cm off the centre
    line, yaw +-0.3 rad about facing along y; board half sizes (thickness 0.008-0.011, width 0.060-0.070, height
    0.060-0.070 m), mass 0.15-0.30 kg; clearance 2-3 mm; rail height 3-4 cm.

    **Success rule** (reported in ``info``): ``lifted`` (board centre 0.10 m above its rest height)
    and ``held`` for ``hold_steps`` = 10 consecutive control steps; ``in_stand`` reports whether
    the board's bottom edge is still below the rails' top.
    """

    name = "BoardStand"
    fixture_body = "stand"
    category = "constrained"
    gripper_types = ("parallel_jaw", "three_finger", "soft", "suction")
    success_height = 0.10
    max_episode_steps = 300
    hold_steps = 10
    target = "board"
    instruction_templates = (
        "lift the board out of its stand",
        "take the cutting board out of the holder",
    )
    gripper_instructions = {
        **dict.fromkeys(
            ("parallel_jaw", "three_finger", "soft"),
            "come from above with the closing axis across the board, pinch its top edge and lift it out",
        ),
        "suction": "turn the cup horizontal, seal on the board's broad face above the stand and lift it straight up",
    }

    RAIL_HALF_THICK = 0.008
    #: object parameters (the ``novel`` variant overrides them): the board's half-size ranges
    #: (thickness, width, height), mass range, colour, friction
    BOARD_HALF = ((0.008, 0.011), (0.060, 0.070), (0.060, 0.070))
    BOARD_MASS = (0.15, 0.30)
    BOARD_RGBA = (0.8, 0.65, 0.4, 1.0)
    BOARD_FRICTION = (1.0, 0.005, 0.0001)
    variants = {
        "novel": {
            "BOARD_HALF": ((0.007, 0.009), (0.055, 0.065), (0.065, 0.075)),
            "BOARD_MASS": (0.20, 0.35),
            "BOARD_RGBA": (0.3, 0.3, 0.33, 1.0),
            "BOARD_FRICTION": (0.8, 0.005, 0.0001),
        }
    }
    variant_descriptions = {
        "train": "a wooden board: 1.6-2.2 cm thick, 12-14 cm wide, 12-14 cm tall, 0.15-0.30 kg, friction 1.0",
        "novel": "a thinner, taller slate tablet: 1.4-1.8 cm thick, 11-13 cm wide, 13-15 cm tall, 0.20-0.35 kg, "
        "friction 0.8",
    }

    def build(self, spec: mujoco.MjSpec, layout: SceneLayout) -> None:
        self.top_z = layout.table_top_z
        c = layout.workspace_center
        self.fixture = spec.worldbody.add_body(name="stand", pos=[c[0], c[1], self.top_z])
        for n in ("stand_rail_near", "stand_rail_far"):
            add_static_box(self.fixture, n, (0.01, 0.01, 0.01), (0.0, 0.0, 0.01), rgba=HOLDER_RGBA)
        # a thin board pinched between two pads needs the softer contact (no stick-slip chatter)
        add_free_geom(
            self,
            spec,
            "board",
            mujoco.mjtGeom.mjGEOM_BOX,
            (0.01, 0.065, 0.065),
            0.2,
            (c[0], c[1], self.top_z + 0.07),
            rgba=self.BOARD_RGBA,
            friction=self.BOARD_FRICTION,
            solref=SOFT_SOLREF,
        )

    def bind(self, model: mujoco.MjModel, scene) -> None:
        super().bind(model, scene)
        self.fixture_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "stand")
        self.rail_ids = [
            mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, n)
            for n in ("stand_rail_near", "stand_rail_far")
        ]

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        # the stand sits to one side of the table's centre line (at random), its broad faces
        # looking along y: one towards the centre line, where an arm reaches it from the side
        side = 1.0 if rng.uniform() < 0.5 else -1.0
        center = np.array([rng.uniform(0.47, 0.53), side * rng.uniform(0.03, 0.06)])
        yaw = float(math.pi / 2 + rng.uniform(-0.3, 0.3))
        self.side = side
        half = np.array([rng.uniform(*r) for r in self.BOARD_HALF])
        mass = float(rng.uniform(*self.BOARD_MASS))
        clearance = float(rng.uniform(0.002, 0.003))
        rail_h = float(rng.uniform(0.030, 0.040))
        t = self.RAIL_HALF_THICK
        self.stand_center, self.stand_yaw, self.board_half, self.rail_height = center, yaw, half, rail_h
        model.body_pos[self.fixture_id] = (*center, self.top_z)
        model.body_quat[self.fixture_id] = yaw_quat(yaw)
        # stand frame: x across the slot (the board's thickness), y along it
        for sign, g in zip((-1.0, 1.0), self.rail_ids, strict=True):
            model.geom_pos[g] = (sign * (half[0] + clearance + t), 0.0, rail_h / 2)
            set_box_half_size(model, g, (t, half[1] + 0.01, rail_h / 2))
        obj = self.objects["board"]
        set_box_half_size(model, obj.geom_ids[0], half)
        model.body_mass[obj.body_id] = mass
        model.body_inertia[obj.body_id] = box_inertia(mass, half)
        self.commit_model_edits(model)
        obj.set_pose(data, (*center, self.top_z + half[2] + 0.0005), yaw_quat(yaw))

    def face_normal(self) -> np.ndarray:
        """Unit vector (world xy) out of the broad face that looks towards the table's centre line."""
        n = rot2(self.stand_yaw) @ np.array([1.0, 0.0])
        return n if n[1] * self.side < 0 else -n

    def report_parts(self, model, data) -> dict:
        p = self.objects["board"].pos(data)
        return {"in_stand": bool(p[2] - self.board_half[2] < self.top_z + self.rail_height)}


# --- EggCup -------------------------------------------------------------------------------------
@register_task
class EggCup(LiftHoldTask):
    """Lift a ball off a narrow cup stand (``miga/EggCup-v0``).

    **Scene.** A static stand (a post 5-7 cm tall carrying a small cup: four short blocks in a
    ring, like an egg cup or a display stand) holds a felt-covered ball (6.2-6.8 cm across); the
    cup is narrower than the ball, so the ball's lower half hangs free around it, and the post
    stops anything that would close under the ball's centre. A ball knocked off the cup falls to
    the table.

    **Strategies.** Parallel jaws pinch the ball exactly at its equator (flat pads off the
    equator squeeze it up and out); the three-finger gripper and the soft fingers envelop it from
    just above the equator; a dexterous hand cups it from above, its fingers curling under the
    equator around the cup. (A suction cup does not seal on the felt.)

    **Randomization.** Stand centre x in 0.47-0.53 m, y in -0.05..0.05 m, yaw free; ball radius
    3.1-3.4 cm, mass 0.04-0.09 kg; post height 5-7 cm; cup radius 1.6-1.9 cm.

    **Success rule** (reported in ``info``): ``lifted`` (ball centre 0.10 m above its rest height)
    and ``held`` for ``hold_steps`` = 10 consecutive control steps; constraint ``not_dropped``: the
    ball never touches the table.
    """

    name = "EggCup"
    fixture_body = "eggcup"
    category = "constrained"
    gripper_types = FINGERED_TYPES
    success_height = 0.10
    max_episode_steps = 250
    hold_steps = 10
    target = "ball"
    instruction_templates = (
        "lift the ball off its stand",
        "take the ball off the stand without dropping it",
    )
    gripper_instructions = {
        "parallel_jaw": "pinch the ball between the jaws exactly at its equator and lift it off the stand",
        **dict.fromkeys(
            ("three_finger", "soft"),
            "close the fingers around the ball from just above its equator and lift it",
        ),
        "dexterous": "cup the ball from above, curling the fingers under its equator around the stand, and lift it",
    }

    POST_HALF = 0.008
    CUP_BLOCKS = 4
    #: object parameters (the ``novel`` variant overrides them): ball radius and mass ranges,
    #: colour, friction
    RADIUS = (0.031, 0.034)
    MASS = (0.04, 0.09)
    BALL_RGBA = (0.8, 0.9, 0.2, 1.0)
    BALL_FRICTION = (1.0, 0.005, 0.0005)
    variants = {
        "novel": {
            "RADIUS": (0.0285, 0.031),
            "MASS": (0.08, 0.13),
            "BALL_RGBA": (0.95, 0.5, 0.1, 1.0),
            "BALL_FRICTION": (0.8, 0.005, 0.0005),
        }
    }
    variant_descriptions = {
        "train": "a yellow felt ball (tennis ball): 6.2-6.8 cm across, 0.04-0.09 kg, friction 1.0",
        "novel": "a smaller, heavier orange ball (a fruit): 5.7-6.2 cm across, 0.08-0.13 kg, friction 0.8",
    }

    def build(self, spec: mujoco.MjSpec, layout: SceneLayout) -> None:
        self.top_z = layout.table_top_z
        c = layout.workspace_center
        self.fixture = spec.worldbody.add_body(name="eggcup", pos=[c[0], c[1], self.top_z])
        add_static_box(self.fixture, "eggcup_post", (0.01, 0.01, 0.01), (0.0, 0.0, 0.01), rgba=HOLDER_RGBA)
        for i in range(self.CUP_BLOCKS):
            add_static_box(
                self.fixture, f"eggcup_block{i}", (0.01, 0.01, 0.01), (0.0, 0.0, 0.01), rgba=HOLDER_RGBA
            )
        add_free_geom(
            self,
            spec,
            "ball",
            mujoco.mjtGeom.mjGEOM_SPHERE,
            (0.032, 0.0, 0.0),
            0.06,
            (c[0], c[1], self.top_z + 0.1),
            rgba=self.BALL_RGBA,
            friction=self.BALL_FRICTION,
        )

    def bind(self, model: mujoco.MjModel, scene) -> None:
        super().bind(model, scene)
        self.fixture_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "eggcup")
        self.post_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "eggcup_post")
        self.block_ids = [
            mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"eggcup_block{i}")
            for i in range(self.CUP_BLOCKS)
        ]
        g = int(self.objects["ball"].geom_ids[0])
        model.geom_condim[g] = 6  # rolling friction: the ball does not roll off the cup by itself
        self.ground_geoms = [
            mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, n) for n in ("table_top", "floor")
        ]

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        center = np.array([0.5 + rng.uniform(-0.03, 0.03), rng.uniform(-0.05, 0.05)])
        yaw = float(rng.uniform(-math.pi, math.pi))
        r = float(rng.uniform(*self.RADIUS))
        mass = float(rng.uniform(*self.MASS))
        post_h = float(rng.uniform(0.05, 0.07))
        cup_r = float(rng.uniform(0.016, 0.019))
        self.stand_center, self.radius, self.post_height, self.cup_radius = center, r, post_h, cup_r
        model.body_pos[self.fixture_id] = (*center, self.top_z)
        model.body_quat[self.fixture_id] = yaw_quat(yaw)
        model.geom_pos[self.post_id] = (0.0, 0.0, post_h / 2)
        set_box_half_size(model, self.post_id, (self.POST_HALF, self.POST_HALF, post_h / 2))
        bh = 0.006  # cup blocks: 1.2 cm cubes on top of the post, their inner edges on the cup circle
        for i, g in enumerate(self.block_ids):
            a = 2 * math.pi * i / self.CUP_BLOCKS
            model.geom_pos[g] = ((cup_r - bh) * math.cos(a), (cup_r - bh) * math.sin(a), post_h + bh)
            model.geom_quat[g] = yaw_quat(a)
            set_box_half_size(model, g, (bh, bh, bh))
        ball = self.objects["ball"]
        set_sphere(model, ball, r, mass)
        self.commit_model_edits(model)
        # the ball rests on the blocks' inner top edges (radius cup_r - 2 bh from the axis)
        rho = cup_r - 2 * bh
        z = self.top_z + post_h + 2 * bh + math.sqrt(max(r * r - rho * rho, 0.0))
        ball.set_pose(data, (*center, z + 0.0005), (1.0, 0.0, 0.0, 0.0))

    def constraint_parts(self, model, data) -> dict[str, bool]:
        return {"not_dropped": not body_touches(model, data, self.objects["ball"].body_id, self.ground_geoms)}


# --- BottleRack ---------------------------------------------------------------------------------
@register_task
class BottleRack(LiftHoldTask):
    """Lift a bottle lying in the two cradles of a rack (``miga/BottleRack-v0``).

    **Scene.** A static rack (two cradles 15-17 cm apart, each a pair of blocks 4-5 cm high that
    the bottle rests between, like a wine rack) holds a long cylinder (a wine bottle or rolling
    pin: 6-6.8 cm across, 24-26 cm long) lying on its side; its ends lie in the cradles and its
    middle hangs free 3-4 cm above the table. The cylinder is longer than any gripper's aperture
    and its ends are boxed in by the cradles, so every grasp goes across its middle, between the
    cradles, and must fit there.

    **Strategies.** A suction cup seals on the top line of the cylinder's middle; finger grippers
    close across the diameter there, the closing axis perpendicular to the axis; a dexterous hand
    turns its fingers across the cylinder, palm on top, and curls them under it into the free
    space below (the cradles leave room for the palm between them).

    **Randomization.** Rack centre x in 0.47-0.53 m, y in -0.05..0.05 m, yaw +-0.5 rad about the
    y axis; bottle radius 3.0-3.4 cm, half length 12-13 cm, mass 0.2-0.4 kg; cradle spacing
    (centre to centre) 15-17 cm; cradle height 4-5 cm.

    **Success rule** (reported in ``info``): ``lifted`` (bottle centre 0.10 m above its rest height)
    and ``held`` for ``hold_steps`` = 10 consecutive control steps; constraint ``stays_level``:
    the bottle's axis stays within 30 deg of horizontal (tipping one end out of its cradle first
    breaks it).
    """

    name = "BottleRack"
    fixture_body = "rack"
    category = "constrained"
    gripper_types = ALL_TYPES
    success_height = 0.10
    max_episode_steps = 250
    hold_steps = 10
    target = "bottle"
    instruction_templates = (
        "lift the bottle out of the rack",
        "take the bottle lying in the rack and raise it",
    )
    gripper_instructions = {
        **dict.fromkeys(
            ("parallel_jaw", "three_finger", "soft"),
            "close across the bottle's middle between the cradles, closing axis across its axis, and lift it",
        ),
        "suction": "seal on the top line of the bottle's middle and lift it level out of the cradles",
        "dexterous": "lay the palm on the bottle's middle, curl the fingers under it and lift it level",
    }

    BLOCK_HALF = (0.008, 0.008)
    #: the blocks' inner edges lie this many radii off the bottle's axis
    CRADLE_REACH = 0.7
    #: object parameters (the ``novel`` variant overrides them): radius, half-length and mass
    #: ranges, colour, friction
    RADIUS = (0.030, 0.034)
    HALF_LENGTH = (0.12, 0.13)
    MASS = (0.20, 0.40)
    BOTTLE_RGBA = (0.15, 0.4, 0.2, 1.0)
    BOTTLE_FRICTION = (1.0, 0.005, 0.002)
    variants = {
        "novel": {
            "RADIUS": (0.027, 0.030),
            "HALF_LENGTH": (0.125, 0.135),
            "MASS": (0.30, 0.45),
            "BOTTLE_RGBA": (0.55, 0.35, 0.2, 1.0),
            "BOTTLE_FRICTION": (0.8, 0.005, 0.0001),
        }
    }
    variant_descriptions = {
        "train": "a green bottle: 6-6.8 cm across, 24-26 cm long, 0.20-0.40 kg, friction 1.0",
        "novel": "a slimmer, longer wooden rolling pin: 5.4-6 cm across, 25-27 cm long, 0.30-0.45 kg, friction 0.8",
    }

    BLOCKS = ("rack_a_pos", "rack_a_neg", "rack_b_pos", "rack_b_neg")

    def build(self, spec: mujoco.MjSpec, layout: SceneLayout) -> None:
        self.top_z = layout.table_top_z
        c = layout.workspace_center
        self.fixture = spec.worldbody.add_body(name="rack", pos=[c[0], c[1], self.top_z])
        for n in self.BLOCKS:
            add_static_box(self.fixture, n, (0.01, 0.01, 0.01), (0.0, 0.0, 0.01), rgba=(0.55, 0.4, 0.25, 1.0))
        add_free_geom(
            self,
            spec,
            "bottle",
            mujoco.mjtGeom.mjGEOM_CYLINDER,
            (0.032, 0.125, 0.0),
            0.3,
            (c[0], c[1], self.top_z + 0.08),
            rgba=self.BOTTLE_RGBA,
            friction=self.BOTTLE_FRICTION,
        )

    def bind(self, model: mujoco.MjModel, scene) -> None:
        super().bind(model, scene)
        self.fixture_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "rack")
        self.block_ids = {n: mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, n) for n in self.BLOCKS}
        # rolling friction: a nudged bottle does not roll out of its cradles
        model.geom_condim[int(self.objects["bottle"].geom_ids[0])] = 6

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        center = np.array([0.5 + rng.uniform(-0.03, 0.03), rng.uniform(-0.05, 0.05)])
        yaw = float(rng.uniform(-0.5, 0.5))  # rack frame: y along the bottle
        r = float(rng.uniform(*self.RADIUS))
        hl = float(rng.uniform(*self.HALF_LENGTH))
        mass = float(rng.uniform(*self.MASS))
        spacing = float(rng.uniform(0.15, 0.17))
        block_h = float(rng.uniform(0.04, 0.05))
        rho = self.CRADLE_REACH * r  # the bottle rests on the blocks' inner top edges, this far off its axis
        bx, by = self.BLOCK_HALF
        self.rack_center, self.rack_yaw, self.radius, self.half_length = center, yaw, r, hl
        self.cradle_spacing, self.block_height = spacing, block_h
        model.body_pos[self.fixture_id] = (*center, self.top_z)
        model.body_quat[self.fixture_id] = yaw_quat(yaw)
        for n, g in self.block_ids.items():
            along = (spacing / 2) * (1.0 if n.startswith("rack_a") else -1.0)
            across = (rho + bx) * (1.0 if n.endswith("pos") else -1.0)
            model.geom_pos[g] = (across, along, block_h / 2)
            set_box_half_size(model, g, (bx, by, block_h / 2))
        bottle = self.objects["bottle"]
        set_cylinder(model, bottle, r, hl, mass)
        self.commit_model_edits(model)
        z = self.top_z + block_h + math.sqrt(r * r - rho * rho)
        # body z (the cylinder axis) along the rack's y: a quarter turn about x, then the yaw
        q_lie = np.array([math.cos(math.pi / 4), math.sin(math.pi / 4), 0.0, 0.0])
        bottle.set_pose(data, (*center, z + 0.0005), quat_mul(yaw_quat(yaw), q_lie))

    def axis(self, data: mujoco.MjData) -> np.ndarray:
        """The bottle's axis (unit, world frame)."""
        m = np.zeros(9)
        mujoco.mju_quat2Mat(m, self.objects["bottle"].quat(data))
        return m.reshape(3, 3)[:, 2]

    def constraint_parts(self, model, data) -> dict[str, bool]:
        tilt = math.degrees(math.asin(min(1.0, abs(float(self.axis(data)[2])))))
        return {"stays_level": tilt <= 30.0}


# --- BallChannel --------------------------------------------------------------------------------
@register_task
class BallChannel(LiftHoldTask):
    """Lift a ball out of a narrow channel (``miga/BallChannel-v0``).

    **Scene.** Two static rails (a ball-return gutter) run either side of a felt-covered ball
    (6.2-6.8 cm across) with only 8-12 mm between the ball and each rail; the rails reach 0.9-1.0
    ball radii up its side (just below its equator). Across the channel there is no room for a
    finger beside the ball; along it the channel is open.

    **Strategies.** Parallel jaws turn their closing axis along the channel and pinch the ball at
    its equator; the three-finger gripper and the soft fingers envelop it from just above the
    equator, closing along the channel; a dexterous hand points its fingers along the channel and
    cups the ball from above, the fingers curling under its front, the palm over the rails. A
    gripper closing across the channel lands its fingers on the rails. (A suction cup does not
    seal on the felt.)

    **Randomization.** Channel centre x in 0.47-0.53 m, y in -0.05..0.05 m, yaw +-0.6 rad; ball
    radius 3.1-3.4 cm, mass 0.04-0.09 kg, offset along the channel +-1 cm; clearance 8-12 mm;
    rail height 0.9-1.0 radii.

    **Success rule** (reported in ``info``): ``lifted`` (ball centre 0.10 m above its rest height)
    and ``held`` for ``hold_steps`` = 10 consecutive control steps; ``in_channel`` reports whether
    the ball's bottom is still below the rails' top.
    """

    name = "BallChannel"
    fixture_body = "channel"
    category = "constrained"
    gripper_types = FINGERED_TYPES
    success_height = 0.10
    max_episode_steps = 250
    hold_steps = 10
    target = "ball"
    instruction_templates = (
        "take the ball out of the channel",
        "lift the ball out from between the rails",
    )
    gripper_instructions = {
        "parallel_jaw": "turn the closing axis along the channel and pinch the ball at its equator",
        **dict.fromkeys(
            ("three_finger", "soft"),
            "close the fingers around the ball along the channel from just above its equator and lift it",
        ),
        "dexterous": "point the fingers along the channel, cup the ball from above and lift it out",
    }

    RAIL_HALF_THICK = 0.008
    RAIL_HALF_LENGTH = 0.14
    #: object parameters (the ``novel`` variant overrides them): ball radius and mass ranges,
    #: colour, friction
    RADIUS = (0.031, 0.034)
    MASS = (0.04, 0.09)
    BALL_RGBA = (0.85, 0.85, 0.2, 1.0)
    BALL_FRICTION = (1.0, 0.005, 0.0005)
    variants = {
        "novel": {
            "RADIUS": (0.0285, 0.031),
            "MASS": (0.08, 0.13),
            "BALL_RGBA": (0.9, 0.35, 0.1, 1.0),
            "BALL_FRICTION": (0.8, 0.005, 0.0005),
        }
    }
    variant_descriptions = {
        "train": "a yellow felt ball (tennis ball): 6.2-6.8 cm across, 0.04-0.09 kg, friction 1.0",
        "novel": "a smaller, heavier orange ball (a fruit): 5.7-6.2 cm across, 0.08-0.13 kg, friction 0.8",
    }

    def build(self, spec: mujoco.MjSpec, layout: SceneLayout) -> None:
        self.top_z = layout.table_top_z
        c = layout.workspace_center
        self.fixture = spec.worldbody.add_body(name="channel", pos=[c[0], c[1], self.top_z])
        for n in ("channel_rail_pos", "channel_rail_neg"):
            add_static_box(self.fixture, n, (0.01, 0.01, 0.01), (0.0, 0.0, 0.01), rgba=HOLDER_RGBA)
        add_free_geom(
            self,
            spec,
            "ball",
            mujoco.mjtGeom.mjGEOM_SPHERE,
            (0.032, 0.0, 0.0),
            0.06,
            (c[0], c[1], self.top_z + 0.04),
            rgba=self.BALL_RGBA,
            friction=self.BALL_FRICTION,
        )

    def bind(self, model: mujoco.MjModel, scene) -> None:
        super().bind(model, scene)
        self.fixture_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "channel")
        self.rail_ids = [
            mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, n)
            for n in ("channel_rail_pos", "channel_rail_neg")
        ]
        model.geom_condim[int(self.objects["ball"].geom_ids[0])] = 6  # rolling friction

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        center = np.array([0.5 + rng.uniform(-0.03, 0.03), rng.uniform(-0.05, 0.05)])
        yaw = float(rng.uniform(-0.6, 0.6))  # channel frame: y along the channel
        r = float(rng.uniform(*self.RADIUS))
        mass = float(rng.uniform(*self.MASS))
        clearance = float(rng.uniform(0.008, 0.012))
        rail_h = r * float(rng.uniform(0.9, 1.0))
        t = self.RAIL_HALF_THICK
        self.channel_center, self.channel_yaw, self.radius, self.rail_height = center, yaw, r, rail_h
        model.body_pos[self.fixture_id] = (*center, self.top_z)
        model.body_quat[self.fixture_id] = yaw_quat(yaw)
        for sign, g in zip((1.0, -1.0), self.rail_ids, strict=True):
            model.geom_pos[g] = (sign * (r + clearance + t), 0.0, rail_h / 2)
            set_box_half_size(model, g, (t, self.RAIL_HALF_LENGTH, rail_h / 2))
        ball = self.objects["ball"]
        set_sphere(model, ball, r, mass)
        self.commit_model_edits(model)
        xy = center + rot2(yaw) @ np.array([0.0, rng.uniform(-0.01, 0.01)])
        ball.set_pose(data, (*xy, self.top_z + r + 0.0005), (1.0, 0.0, 0.0, 0.0))

    def channel_axis(self) -> np.ndarray:
        """Unit vector (world xy) along the channel."""
        return rot2(self.channel_yaw) @ np.array([0.0, 1.0])

    def report_parts(self, model, data) -> dict:
        p = self.objects["ball"].pos(data)
        return {"in_channel": bool(p[2] - self.radius < self.top_z + self.rail_height)}
