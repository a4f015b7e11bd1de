"""``constrained`` tasks: the space around the object decides how a gripper may reach it.

- :class:`WallSlot` (``miga/WallSlot-v0``): a long box lies in a slot between two walls that
  leave no room for open fingers; a suction cup lifts it from above, finger grippers first slide
  it out of the slot's open end, then grasp it in the open.
- :class:`NarrowBin` (``miga/NarrowBin-v0``): a box stands in a bin that is tight across one
  axis and roomy along the other; a suction cup lifts it from above, finger grippers turn their
  closing axis along the bin's long axis and reach down into the end gaps.
- :class:`LowShelf` (``miga/LowShelf-v0``): a box sits under a low shelf board; there is no
  room above it, so every gripper comes in from the side (tcp horizontal), draws the object out
  from under the board and then lifts it.

Every task here and in :mod:`miga_envs.tasks.semantic` uses :class:`LiftHoldTask`: success is
the object lifted by the task's height above its rest pose, touched by the gripper, for
``hold_steps`` consecutive control steps, with the task's constraint holding throughout the
episode. Fixtures (walls, bins, shelves) are STATIC geometry (:mod:`miga_envs.collision`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import ClassVar

import mujoco
import numpy as np

from miga_envs.collision import DYNAMIC_CONAFFINITY, DYNAMIC_CONTYPE, STATIC_CONAFFINITY, STATIC_CONTYPE
from miga_envs.registration import register_task
from miga_envs.tasks.base import (
    CONTACT_SOLIMP,
    CONTACT_SOLREF,
    SceneLayout,
    Task,
    box_inertia,
    set_box_half_size,
)

FIXTURE_RGBA = (0.62, 0.66, 0.72, 1.0)


# --- shared helpers (also used by the semantic tasks) --------------------------------------------
def yaw_quat(yaw: float) -> np.ndarray:
    return np.array([math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)])


def rot2(yaw: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s], [s, c]])


def add_static_box(
    body: mujoco.MjsBody,
    name: str,
    half_size: Sequence[float],
    pos: Sequence[float],
    rgba: Sequence[float] = FIXTURE_RGBA,
    friction: Sequence[float] = (1.0, 0.005, 0.0001),
):
    """A fixture box (STATIC collision bits: touches objects and grippers, never other fixtures)."""
    return body.add_geom(
        name=name,
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=list(half_size),
        pos=list(pos),
        rgba=list(rgba),
        friction=list(friction),
        contype=STATIC_CONTYPE,
        conaffinity=STATIC_CONAFFINITY,
        solref=list(CONTACT_SOLREF),
        solimp=list(CONTACT_SOLIMP),
    )


def add_dynamic_geom(
    body: mujoco.MjsBody,
    name: str,
    gtype,
    size: Sequence[float],
    pos: Sequence[float],
    mass: float,
    rgba: Sequence[float],
    friction: Sequence[float] = (1.0, 0.005, 0.0001),
):
    """A geom of a free object (DYNAMIC collision bits, the tasks' stiff contact parameters)."""
    return body.add_geom(
        name=name,
        type=gtype,
        size=list(size),
        pos=list(pos),
        mass=mass,
        rgba=list(rgba),
        friction=list(friction),
        contype=DYNAMIC_CONTYPE,
        conaffinity=DYNAMIC_CONAFFINITY,
        condim=4,
        solref=list(CONTACT_SOLREF),
        solimp=list(CONTACT_SOLIMP),
    )


def set_cylinder_size(model: mujoco.MjModel, geom_id: int, radius: float, half_height: float) -> None:
    """Resize a cylinder geom in the compiled model (size, bounding sphere and box)."""
    model.geom_size[geom_id, :2] = (radius, half_height)
    model.geom_rbound[geom_id] = math.hypot(radius, half_height)
    model.geom_aabb[geom_id] = (0.0, 0.0, 0.0, radius, radius, half_height)


def cylinder_inertia(mass: float, radius: float, half_height: float) -> np.ndarray:
    h = 2 * half_height
    ixx = mass * (3 * radius**2 + h**2) / 12.0
    return np.array([ixx, ixx, 0.5 * mass * radius**2])


def set_body_inertia(
    model: mujoco.MjModel, body_id: int, parts: Sequence[tuple[float, Sequence[float], np.ndarray]]
) -> None:
    """Mass, centre of mass and principal inertia of a rigid body made of axis-aligned parts.

    ``parts``: ``(mass, centre in the body frame, diagonal inertia about the part's centre)``.
    """
    masses = np.array([p[0] for p in parts], dtype=float)
    centres = np.array([p[1] for p in parts], dtype=float)
    total = float(masses.sum())
    com = (masses[:, None] * centres).sum(axis=0) / total
    tensor = np.zeros((3, 3))
    for m, c, diag in parts:
        d = np.asarray(c, float) - com
        tensor += np.diag(diag) + m * (np.dot(d, d) * np.eye(3) - np.outer(d, d))
    evals, evecs = np.linalg.eigh(tensor)
    if np.linalg.det(evecs) < 0:
        evecs[:, 0] = -evecs[:, 0]
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, evecs.flatten())
    model.body_mass[body_id] = total
    model.body_ipos[body_id] = com
    model.body_inertia[body_id] = np.maximum(evals, 1e-9)
    model.body_iquat[body_id] = quat


def gripper_contact(scene, data: mujoco.MjData, geom_ids) -> bool:
    """Whether any gripper geom touches one of ``geom_ids`` (active contacts only: a suction
    lip's margin contacts within its gap do not touch)."""
    if data.ncon == 0:
        return False
    n = data.ncon
    g1, g2 = data.contact.geom1[:n], data.contact.geom2[:n]
    active = data.contact.exclude[:n] == 0
    mine1 = np.isin(g1, scene.gripper_geom_ids)
    mine2 = np.isin(g2, scene.gripper_geom_ids)
    hit = (mine1 & np.isin(g2, geom_ids)) | (mine2 & np.isin(g1, geom_ids))
    return bool(np.any(hit & active))


def gripper_normal_force(scene, model: mujoco.MjModel, data: mujoco.MjData, body_id: int) -> float:
    """Sum of the normal forces (N) of the active contacts between the gripper and body ``body_id``."""
    total = 0.0
    f6 = np.zeros(6)
    gg = scene.gripper_geom_ids
    for i in range(data.ncon):
        c = data.contact[i]
        if c.exclude != 0 or c.efc_address < 0:
            continue
        g1, g2 = int(c.geom1), int(c.geom2)
        if (g1 in gg and model.geom_bodyid[g2] == body_id) or (g2 in gg and model.geom_bodyid[g1] == body_id):
            mujoco.mj_contactForce(model, data, i, f6)
            total += abs(float(f6[0]))
    return total


def tilt_deg(quat: np.ndarray) -> float:
    """Angle (degrees) between a body's z axis and the world vertical."""
    _, x, y, _ = np.asarray(quat, float) / np.linalg.norm(quat)
    zz = 1.0 - 2.0 * (x * x + y * y)
    return math.degrees(math.acos(float(np.clip(zz, -1.0, 1.0))))


# --- the success-rule base class ----------------------------------------------------------------
class LiftHoldTask(Task):
    """A task whose rule is "lift the target, hold it for ``hold_steps`` control steps, and keep
    the task's constraint throughout the episode".

    ``info`` (from :meth:`evaluate`) carries ``is_success`` and the rule's parts: ``lift`` (m
    above the rest height), ``lifted`` (``lift >= success_height``), ``held`` (the gripper
    touches the part of the target the task allows), ``held_steps`` (consecutive control steps
    with lifted and held and the constraint holding), ``hold_steps`` (how many are needed),
    ``constraint_ok`` (the task's constraint has held since the reset), plus the task's own
    parts (:meth:`constraint_parts`).

    The counters advance once per control step (when ``data.time`` moved since the last call),
    so evaluating the same state twice does not count twice. They restart in :meth:`on_settled`.
    """

    #: name of the object the rule is about
    target: ClassVar[str] = "object"
    #: consecutive control steps the object must stay lifted and held
    hold_steps: ClassVar[int] = 10

    def __init__(self, **options) -> None:
        super().__init__(**options)
        self._streak = 0
        self._last_time = -1.0
        self._scratch: mujoco.MjData | None = None

    def bind(self, model: mujoco.MjModel, scene) -> None:
        super().bind(model, scene)
        self._scratch = mujoco.MjData(model)

    def commit_model_edits(self, model: mujoco.MjModel) -> None:
        """Recompute the model's derived constants after size / mass edits (on a scratch data)."""
        mujoco.mj_setConst(model, self._scratch)

    # --- hooks for subclasses ----------------------------------------------------------------
    def reset_trackers(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Start the episode's "throughout" records (called after settling)."""

    def update_trackers(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Advance the "throughout" records by one control step."""

    def constraint_parts(self, model: mujoco.MjModel, data: mujoco.MjData) -> dict:
        """The task's constraint: must contain ``constraint_ok`` (bool, throughout)."""
        return {"constraint_ok": True}

    def held_parts(self, model: mujoco.MjModel, data: mujoco.MjData) -> dict:
        """``held``: the gripper touches the target (a task may restrict where)."""
        obj = self.objects[self.target]
        return {"held": bool(self.scene is not None and self.scene.gripper_touches(data, obj.body_id))}

    #: name of the static fixture body whose pose :meth:`environment_state` appends (or "")
    fixture_body: ClassVar[str] = ""

    def environment_state(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        """Object poses (position, wxyz quaternion each), then the fixture's pose if the task has
        one (its position and orientation are randomized per episode)."""
        state = super().environment_state(model, data)
        if not self.fixture_body:
            return state
        b = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, self.fixture_body)
        return np.concatenate([state, data.xpos[b], data.xquat[b]]).astype(np.float32)

    # --- the rule ----------------------------------------------------------------------------
    def on_settled(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        super().on_settled(model, data)
        self._streak = 0
        self._last_time = float(data.time)
        self.reset_trackers(model, data)

    def evaluate(self, model: mujoco.MjModel, data: mujoco.MjData) -> dict:
        advanced = float(data.time) > self._last_time + 1e-9
        if advanced:
            self.update_trackers(model, data)
        obj = self.objects[self.target]
        lift = float(obj.pos(data)[2] - obj.rest_pos[2])
        parts = {"lift": lift, "lifted": lift >= self.success_height}
        parts.update(self.held_parts(model, data))
        cons = self.constraint_parts(model, data)
        ok_now = bool(parts["lifted"] and parts["held"] and cons["constraint_ok"])
        if advanced:
            self._streak = self._streak + 1 if ok_now else 0
            self._last_time = float(data.time)
        success = bool(self._streak >= self.hold_steps and cons["constraint_ok"])
        return {
            "is_success": success,
            **parts,
            "held_steps": int(self._streak),
            "hold_steps": int(self.hold_steps),
            **cons,
        }


# --- WallSlot -----------------------------------------------------------------------------------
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
    fixture_body = "slot"
    category = "constrained"
    gripper_types = ("parallel_jaw", "three_finger", "suction")
    success_height = 0.10
    max_episode_steps = 300
    hold_steps = 10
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
            rgba=(0.9, 0.55, 0.1, 1.0),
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
        half = np.array([rng.uniform(0.025, 0.030), rng.uniform(0.080, 0.090), rng.uniform(0.020, 0.025)])
        mass = rng.uniform(0.10, 0.25)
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

    def constraint_parts(self, model, data) -> dict:
        p = self.objects["object"].pos(data)[:2] - self.slot_center
        along = float(np.dot(p, self.slot_axis()))
        return {"constraint_ok": True, "in_slot": bool(abs(along) < self.wall_half_len)}


# --- NarrowBin ----------------------------------------------------------------------------------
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
    fixture_body = "bin"
    category = "constrained"
    gripper_types = ("parallel_jaw", "soft", "suction")
    success_height = 0.12
    max_episode_steps = 250
    hold_steps = 10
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
            rgba=(0.85, 0.2, 0.15, 1.0),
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
        half = np.array([rng.uniform(0.028, 0.032), rng.uniform(0.030, 0.034), rng.uniform(0.030, 0.040)])
        mass = rng.uniform(0.08, 0.22)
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

    def constraint_parts(self, model, data) -> dict:
        p = self.objects["object"].pos(data)
        local = rot2(self.bin_yaw).T @ (p[:2] - self.bin_center)
        inside = bool(np.all(np.abs(local) < self.bin_inner) and p[2] - self.top_z < self.wall_height)
        return {"constraint_ok": True, "in_bin": inside}


# --- LowShelf -----------------------------------------------------------------------------------
@register_task
class LowShelf(LiftHoldTask):
    """Lift a box that sits under a low shelf (``miga/LowShelf-v0``).

    **Scene.** A static shelf board (20 cm deep, 30 cm wide, on two side posts) hangs 2.5-3.5 cm
    above a box (4-5 cm wide and deep, 6-7 cm high) standing 2-4 cm behind the board's front
    edge. The shelf opens to one side of the table (its front edge faces -y or +y, at random).
    Nothing fits between the board and the box top, so no gripper can come from above.

    **Strategies.** Every gripper turns its approach axis horizontal and comes in from the open
    front: fingers close across the box's sides (closing axis horizontal), a suction cup seals on
    its front face; then the gripper draws the box out from under the board and lifts it. (The
    three-finger gripper's 11 x 14 cm palm does not fit under the board: not supported.)

    **Randomization.** Opening side (-y or +y), shelf yaw +-0.15 rad about that, box centre x in
    0.47-0.53 m, front edge 1-5 cm from the table's centre line; box half sizes (0.020-0.025,
    0.020-0.025, 0.030-0.035 m), mass 0.08-0.22 kg, yaw +-0.15 rad relative to the shelf, depth
    under the board 2-4 cm, lateral offset -1..1 cm; headroom 2.5-3.5 cm.

    **Success rule** (reported in ``info``): ``lifted`` (box centre 0.10 m above its rest height)
    and ``held`` for ``hold_steps`` = 10 consecutive control steps; ``under_shelf`` reports whether
    the box centre is still below the board.
    """

    name = "LowShelf"
    fixture_body = "shelf"
    category = "constrained"
    gripper_types = ("parallel_jaw", "soft", "suction")
    success_height = 0.10
    max_episode_steps = 300
    hold_steps = 10
    instruction_templates = (
        "pull the box out from under the low shelf and lift it",
        "retrieve the box from under the shelf",
    )
    gripper_instructions = {
        **dict.fromkeys(
            ("parallel_jaw", "soft"),
            "come in from the side with the tcp horizontal, grasp across the box, draw it out from under the shelf and lift it",
        ),
        "suction": "seal on the box's front face from the side with the tcp horizontal, draw it out from under the shelf and lift it",
    }

    BOARD_HALF = (0.10, 0.15, 0.008)
    POST_HALF = (0.02, 0.01)

    def build(self, spec: mujoco.MjSpec, layout: SceneLayout) -> None:
        self.top_z = layout.table_top_z
        c = layout.workspace_center
        self.fixture = spec.worldbody.add_body(name="shelf", pos=[c[0], c[1], self.top_z])
        add_static_box(
            self.fixture, "shelf_board", self.BOARD_HALF, (0.0, 0.0, 0.1), rgba=(0.7, 0.55, 0.35, 0.55)
        )
        for sign, n in ((1.0, "shelf_post_pos"), (-1.0, "shelf_post_neg")):
            add_static_box(
                self.fixture, n, (*self.POST_HALF, 0.05), (0.0, sign * 0.14, 0.05), rgba=(0.6, 0.47, 0.3, 1.0)
            )
        self.add_free_box(
            spec,
            "object",
            (0.022, 0.022, 0.032),
            0.2,
            (c[0], c[1], self.top_z + 0.04),
            rgba=(0.2, 0.6, 0.3, 1.0),
        )

    def bind(self, model: mujoco.MjModel, scene) -> None:
        super().bind(model, scene)
        self.fixture_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "shelf")
        self.board_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "shelf_board")
        self.post_ids = [
            mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, n)
            for n in ("shelf_post_pos", "shelf_post_neg")
        ]

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        side = 1.0 if rng.uniform() < 0.5 else -1.0  # +1: the shelf opens towards -y (approach +y)
        shelf_yaw = side * math.pi / 2 + rng.uniform(-0.15, 0.15)
        obj_x = rng.uniform(0.47, 0.53)
        front_off = rng.uniform(0.01, 0.05)
        half = np.array([rng.uniform(0.020, 0.025), rng.uniform(0.020, 0.025), rng.uniform(0.030, 0.035)])
        mass = rng.uniform(0.08, 0.22)
        yaw = shelf_yaw + rng.uniform(-0.15, 0.15)
        depth = rng.uniform(0.02, 0.04)
        lateral = rng.uniform(-0.01, 0.01)
        headroom = rng.uniform(0.025, 0.035)
        bx, by, bz = self.BOARD_HALF
        underside = 2 * half[2] + headroom
        axis = np.array([math.cos(shelf_yaw), math.sin(shelf_yaw)])  # into the shelf
        perp = np.array([-axis[1], axis[0]])
        rel = yaw - shelf_yaw
        reach = abs(math.cos(rel)) * half[0] + abs(math.sin(rel)) * half[1]  # half extent along the axis
        # front edge centre: a little past the table's centre line, on the approach side
        front = np.array([obj_x, -side * front_off])
        self.shelf_axis, self.shelf_yaw, self.front_point = axis, shelf_yaw, front
        self.underside_z, self.box_half, self.headroom = self.top_z + underside, half, headroom
        model.body_pos[self.fixture_id] = (*(front + axis * bx), self.top_z)
        model.body_quat[self.fixture_id] = yaw_quat(shelf_yaw)
        model.geom_pos[self.board_id] = (0.0, 0.0, underside + bz)
        for sign, g in zip((1.0, -1.0), self.post_ids, strict=True):
            model.geom_pos[g] = (0.0, sign * (by - self.POST_HALF[1]), underside / 2)
            set_box_half_size(model, g, (*self.POST_HALF, underside / 2))
        obj = self.objects["object"]
        set_box_half_size(model, obj.geom_ids[0], half)
        model.body_mass[obj.body_id] = mass
        model.body_inertia[obj.body_id] = box_inertia(mass, half)
        self.commit_model_edits(model)
        xy = front + axis * (depth + reach) + perp * lateral
        obj.set_pose(data, (*xy, self.top_z + half[2] + 0.0005), yaw_quat(yaw))

    def constraint_parts(self, model, data) -> dict:
        p = self.objects["object"].pos(data)
        bx, by, _ = self.BOARD_HALF
        d = p[:2] - self.front_point
        along = float(np.dot(d, self.shelf_axis))
        across = float(np.dot(d, np.array([-self.shelf_axis[1], self.shelf_axis[0]])))
        under = bool(0.0 < along < 2 * bx and abs(across) < by and p[2] < self.underside_z)
        return {"constraint_ok": True, "under_shelf": under}
