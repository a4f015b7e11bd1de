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

Six more constrained tasks (CupHolder, FoamInsert, BoardStand, EggCup, BottleRack, BallChannel)
live in :mod:`miga_envs.tasks.constrained_holders` (:data:`miga_envs.tasks.TASK_MODULES` loads both).

Every task here and in :mod:`miga_envs.tasks.semantic` uses
:class:`~miga_envs.tasks.base.LiftHoldTask`: success is
the object lifted by the task's height above its rest pose, touched by the gripper, for
``hold_steps`` consecutive control steps, with the task's constraint holding throughout the
episode. Fixtures (walls, bins, shelves) are STATIC geometry (:mod:`miga_envs.collision`).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from miga_envs.registration import register_task
from miga_envs.tasks.base import LiftHoldTask, SceneLayout, box_inertia, set_box_half_size
from miga_envs.tasks.helpers import add_static_box, rot2, yaw_quat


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
    # tabletop arms: not the SO-101: its cup succeeds (20/20) but its jaws do not hold the box
    # after the slide-out (0/20) (`bench/bench_expert_success.py --tasks WallSlot --platforms so101
    # --episodes 20`, tasks opened to so101 for the measurement)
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
    # tabletop arms: not the SO-101: its cup and soft fingers succeed (20/20) but its jaws do
    # not (5/20) (`bench/bench_expert_success.py --tasks NarrowBin --platforms so101 --episodes
    # 20`, tasks opened to so101 for the measurement)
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
    # tabletop arms: not the SO-101: every strategy comes in with the tcp horizontal, which the
    # 5 joints cannot hold (0/20 with every SO-101 gripper) (`bench/bench_expert_success.py
    # --tasks LowShelf --platforms so101 --episodes 20`, tasks opened to so101 for the
    # measurement)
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
    #: object parameters (the ``novel`` variant overrides them): the box's half-size ranges
    #: (x, y, height), mass range, colour, friction
    BOX_HALF = ((0.020, 0.025), (0.020, 0.025), (0.030, 0.035))
    BOX_MASS = (0.08, 0.22)
    BOX_RGBA = (0.2, 0.6, 0.3, 1.0)
    BOX_FRICTION = (1.0, 0.005, 0.0001)
    variants = {
        "novel": {
            "BOX_HALF": ((0.018, 0.021), (0.018, 0.021), (0.036, 0.041)),
            "BOX_MASS": (0.15, 0.28),
            "BOX_RGBA": (0.75, 0.3, 0.65, 1.0),
            "BOX_FRICTION": (0.8, 0.005, 0.0001),
        }
    }
    variant_descriptions = {
        "train": "a green box: 4-5 x 4-5 x 6-7 cm, 0.08-0.22 kg, friction 1.0",
        "novel": "a slimmer, taller purple box: 3.6-4.2 x 3.6-4.2 x 7.2-8.2 cm, 0.15-0.28 kg, friction 0.8",
    }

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
            rgba=self.BOX_RGBA,
            friction=self.BOX_FRICTION,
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
        half = np.array([rng.uniform(*r) for r in self.BOX_HALF])
        mass = rng.uniform(*self.BOX_MASS)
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

    def report_parts(self, model, data) -> dict:
        p = self.objects["object"].pos(data)
        bx, by, _ = self.BOARD_HALF
        d = p[:2] - self.front_point
        along = float(np.dot(d, self.shelf_axis))
        across = float(np.dot(d, np.array([-self.shelf_axis[1], self.shelf_axis[0]])))
        under = bool(0.0 < along < 2 * bx and abs(across) < by and p[2] < self.underside_z)
        return {"under_shelf": under}
