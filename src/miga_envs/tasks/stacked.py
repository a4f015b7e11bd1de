"""``stacked`` tasks: the target sits on, or under, other objects that must stay as they are.

- :class:`StackTop` (``miga/StackTop-v0``): a pyramid of three boxes; take the top one without
  moving the two below. Fingers must stop above the middle box's top face (a grasp high on the
  top box, closing axis across its narrow side); a suction cup takes it from above.
- :class:`StackedBooks` (``miga/StackedBooks-v0``): a thin, wide book lies on two others on a
  low stand. A suction cup lifts it from above; fingers cannot pinch a 2.5 cm, 15 cm wide book
  from above, so they slide it until it overhangs the stack and pinch the overhang from the side,
  without dragging the books below.
- :class:`CoveredBox` (``miga/CoveredBox-v0``): a board lies on top of the target box and hides
  it from above. A suction cup lifts the board away by its centre, then takes the box from
  above; finger grippers cannot pinch the wide board from above, so they pinch its overhanging
  edge from the side, draw it away, then pick the box.

Six more (StackedCans, BallOnGlass, PizzaBoxOnBox, RodAcrossBlocks, PotLid, StackedPlates) live in
:mod:`miga_envs.tasks.stacked_household` (:data:`miga_envs.tasks.TASK_MODULES` loads both).

Success rules follow :class:`miga_envs.tasks.base.LiftHoldTask` (lifted by the task's height,
held, for ``hold_steps`` steps, the constraint holding throughout).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from miga_envs.contact import body_touches
from miga_envs.gripper_types import ALL_TYPES, FINGERED_TYPES
from miga_envs.registration import register_task
from miga_envs.tasks.base import LiftHoldTask, SceneLayout, refuse_cells
from miga_envs.tasks.flat import SOFT_SOLREF
from miga_envs.tasks.helpers import (
    STAND_RGBA,
    add_free_geom,
    add_static_box,
    set_box,
    tilt_angle,
    yaw_quat,
)

#: a box below the target may drift this far (m) / tilt this much (deg) and still "stay put"
STAY_DIST = 0.015
STAY_TILT = 10.0


class _StaysPut:
    """Helper: the listed objects stay within :data:`STAY_DIST` / :data:`STAY_TILT` of their rest."""

    def stays_put(self, data: mujoco.MjData, names) -> bool:
        for n in names:
            o = self.objects[n]
            if np.linalg.norm(o.pos(data) - o.rest_pos) > STAY_DIST:
                return False
            if math.degrees(tilt_angle(o.quat(data))) > STAY_TILT:
                return False
        return True


# --- StackTop ------------------------------------------------------------------------------------
@register_task
class StackTop(_StaysPut, LiftHoldTask):
    """Take the top box off a pyramid of three boxes without moving the other two.

    **Scene.** On the table near (0.5, 0): a bottom box (14 x 14 x 5 cm), a middle box
    (10 x 10 x 5 cm) on it, and the target on top (a box 4.4-5.2 x 6.5-7.5 x 4.5-5.5 cm).

    **Randomization.** Target sizes as above, mass 0.08-0.2 kg, yaw +-45 deg; the stack's
    position +-4 cm; each lower box's yaw +-15 deg and offset +-1 cm on the one below.

    **Success rule.** The top box rises ``success_height`` = 0.12 m above its rest height while a
    gripper geom touches it, for ``hold_steps`` = 10 consecutive steps; constraint
    ``rest_stays_put``: the middle and bottom boxes never move more than 1.5 cm from their rest
    positions nor tilt more than 10 deg. ``info``: ``is_success``, ``lift``, ``lifted``, ``held``,
    ``held_steps``, ``constraint_ok``, ``rest_stays_put``.

    **Gripper strategies.** suction: seal on the top face (``suction_top``); parallel jaw, three
    finger, soft, dexterous: close across the target's narrow side high up, the fingertips
    stopping above the middle box's top face (``pinch_high``).
    """

    name = "StackTop"
    # tabletop arms: not the SO-101: its jaws succeed (20/20) but its soft fingers (the box
    # slips in the lift) and its cup (it does not finish the descent onto the pyramid) do not (0/20 each)
    # (`bench/bench_expert_success.py --tasks StackTop --platforms so101 --episodes 20`, tasks
    # opened to so101 for the measurement)
    category = "stacked"
    gripper_types = ALL_TYPES
    instruction_templates = (
        "take the top box off the stack without moving the others",
        "lift the top box from the pile and leave the rest in place",
    )
    gripper_instructions = {
        "suction": "seal on the top box's top face and lift it off the stack",
        **dict.fromkeys(
            FINGERED_TYPES,
            "close across the top box's narrow side, fingertips stopping above the middle box, and lift it off",
        ),
    }
    success_height = 0.12
    hold_steps = 10
    max_episode_steps = 160
    target = "top"
    BOTTOM = (0.07, 0.07, 0.025)
    MIDDLE = (0.05, 0.05, 0.025)
    #: object parameters (the ``novel`` variant overrides them): the top box's half-size ranges
    #: (narrow, long, height), mass range, colour, friction
    TOP_HALF = ((0.022, 0.026), (0.0325, 0.0375), (0.0225, 0.0275))
    TOP_MASS = (0.08, 0.2)
    TOP_RGBA = (0.85, 0.25, 0.15, 1.0)
    TOP_FRICTION = (1.0, 0.005, 0.0001)
    variants = {
        "novel": {
            "TOP_HALF": ((0.019, 0.0215), (0.028, 0.032), (0.028, 0.032)),
            "TOP_MASS": (0.05, 0.12),
            "TOP_RGBA": (0.2, 0.65, 0.35, 1.0),
            "TOP_FRICTION": (0.8, 0.005, 0.0001),
        }
    }
    variant_descriptions = {
        "train": "a red top box: 4.4-5.2 x 6.5-7.5 x 4.5-5.5 cm, 0.08-0.2 kg, friction 1.0",
        "novel": "a taller, narrower green top box: 3.8-4.3 x 5.6-6.4 x 5.6-6.4 cm, 0.05-0.12 kg, friction 0.8",
    }

    def build(self, spec: mujoco.MjSpec, layout: SceneLayout) -> None:
        self.center = layout.workspace_center
        self.table_z = layout.table_top_z
        z = self.table_z
        add_free_geom(
            self,
            spec,
            "bottom",
            mujoco.mjtGeom.mjGEOM_BOX,
            self.BOTTOM,
            0.6,
            self.center + np.array([0, 0, self.BOTTOM[2]]),
            rgba=(0.45, 0.35, 0.25, 1.0),
        )
        add_free_geom(
            self,
            spec,
            "middle",
            mujoco.mjtGeom.mjGEOM_BOX,
            self.MIDDLE,
            0.4,
            self.center + np.array([0, 0, 2 * self.BOTTOM[2] + self.MIDDLE[2]]),
            rgba=(0.55, 0.45, 0.3, 1.0),
        )
        self.top_half = np.array([0.024, 0.035, 0.025])
        add_free_geom(
            self,
            spec,
            "top",
            mujoco.mjtGeom.mjGEOM_BOX,
            self.top_half,
            0.15,
            self.center + np.array([0, 0, 0.1 + self.top_half[2]]),
            rgba=self.TOP_RGBA,
            friction=self.TOP_FRICTION,
        )
        self.middle_top_z = z + 2 * self.BOTTOM[2] + 2 * self.MIDDLE[2]

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        xy = self.center[:2] + rng.uniform(-0.04, 0.04, 2)
        z = self.table_z
        yb = float(rng.uniform(-1, 1) * math.radians(15))
        self.objects["bottom"].set_pose(data, (*xy, z + self.BOTTOM[2] + 0.0005), yaw_quat(yb))
        z += 2 * self.BOTTOM[2]
        xy = xy + rng.uniform(-0.01, 0.01, 2)
        ym = float(rng.uniform(-1, 1) * math.radians(15))
        self.objects["middle"].set_pose(data, (*xy, z + self.MIDDLE[2] + 0.001), yaw_quat(ym))
        z += 2 * self.MIDDLE[2]
        self.middle_top_z = z
        half = np.array([rng.uniform(*r) for r in self.TOP_HALF])
        mass = float(rng.uniform(*self.TOP_MASS))
        top = self.objects["top"]
        set_box(model, top, half, mass)
        self.top_half = half
        xy = xy + rng.uniform(-0.008, 0.008, 2)
        yt = float(rng.uniform(-1, 1) * math.radians(45))
        top.set_pose(data, (*xy, z + half[2] + 0.0015), yaw_quat(yt))
        self.commit_model_edits(model)

    def constraint_parts(self, model: mujoco.MjModel, data: mujoco.MjData) -> dict[str, bool]:
        return {"rest_stays_put": self.stays_put(data, ("middle", "bottom"))}

    def environment_state(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        """Pose (7) of top, middle, bottom box, then the top box's half sizes (3)."""
        parts = []
        for n in ("top", "middle", "bottom"):
            o = self.objects[n]
            parts += [o.pos(data), o.quat(data)]
        return np.concatenate([*parts, self.top_half]).astype(np.float32)


# --- StackedBooks --------------------------------------------------------------------------------
@register_task
class StackedBooks(_StaysPut, LiftHoldTask):
    """Take the top book off a stack of three books on a low stand, leaving the others in place.

    **Scene.** A stand (static block, 10 cm high, 24 x 12 cm top, narrower than the books) at
    (0.46, 0); on it two books (21 x 15 x 3 cm, 0.35 kg each) and the target book on top.

    **Randomization.** Target book half sizes (10 +- 0.5, 7.25 +- 0.35, 1.25 +- 0.15) cm, mass
    0.12-0.22 kg, yaw +-8 deg; it lies shifted toward one long edge of the stack (side drawn at
    random), its edge 0.5-3 cm inside the lower books' edge; the lower books' yaw +-4 deg and
    offsets +-6 mm.

    **Success rule.** The top book rises ``success_height`` = 0.10 m above its rest height while
    a gripper geom touches it, for ``hold_steps`` = 10 consecutive steps; constraint
    ``rest_stays_put``: the two lower books never move more than 1.5 cm nor tilt more than 10 deg
    (a push that drags the stack, or a finger that knocks it, fails). ``info``: ``is_success``,
    ``lift``, ``lifted``, ``held``, ``held_steps``, ``constraint_ok``, ``rest_stays_put``.

    **Gripper strategies.** suction: seal on the top face and lift (``suction_top``); parallel
    jaw, three finger, soft, dexterous: slide the top book over the stack's edge and pinch the
    overhang from the side (``slide_to_edge_side_grasp``; the 2.5 cm book gives the soft fingers
    enough to wrap, unlike the 1.5 cm case of ``FlatCase``).
    """

    name = "StackedBooks"
    # tabletop arms: not the SO-101: the side pinch needs a horizontal tcp the 5 joints cannot
    # hold, and its cup does not lift the book (0/20 with every SO-101 gripper)
    # (`bench/bench_expert_success.py --tasks StackedBooks --platforms so101 --episodes 20`,
    # tasks opened to so101 for the measurement)
    category = "stacked"
    gripper_types = ALL_TYPES
    instruction_templates = (
        "take the top book off the stack",
        "lift the thin book from the top of the pile, leaving the rest",
    )
    gripper_instructions = {
        "suction": "seal on the top book's cover and lift it",
        **dict.fromkeys(
            FINGERED_TYPES,
            "slide the top book over the stack's edge, then pinch the overhang from the side and lift it",
        ),
    }
    success_height = 0.10
    hold_steps = 10
    max_episode_steps = 300
    home_tcp = (0.45, 0.0, 0.38)
    target = "book"
    # measured with bench/bench_expert_success.py (20 episodes on franka_panda, 5 on the others);
    # the Inspire hand keeps the dexterous type here
    unsupported_cells = refuse_cells(
        ("shadow_hand",),
        ("*",),
        "its one power synergy curls the fingers against the book's edge and pushes it back onto the stack instead of pinching the overhang (0/20 on every arm; a palm-down hook 2/5)",
    )
    STAND_CENTER = (0.46, 0.0)
    #: narrower (y) than the books: the fingers reach below the stack's edge without meeting it
    STAND_HALF = (0.12, 0.06)
    STAND_HEIGHT = 0.10
    LOWER_HALF = (0.105, 0.075, 0.015)
    #: object parameters (the ``novel`` variant overrides them): the top book's mean half sizes,
    #: mass range, colour, friction
    BOOK_HALF = (0.10, 0.0725, 0.0125)
    BOOK_MASS = (0.12, 0.22)
    BOOK_RGBA = (0.8, 0.55, 0.15, 1.0)
    BOOK_FRICTION = (0.5, 0.005, 0.0001)
    variants = {
        "novel": {
            "BOOK_HALF": (0.094, 0.070, 0.0145),
            "BOOK_MASS": (0.20, 0.30),
            "BOOK_RGBA": (0.55, 0.15, 0.2, 1.0),
            "BOOK_FRICTION": (0.45, 0.005, 0.0001),
        }
    }
    variant_descriptions = {
        "train": "an ochre book: 19-21 x 13.8-15.2 x 2.2-2.8 cm, 0.12-0.22 kg, friction 0.5",
        "novel": "a thicker, heavier dark-red book: 17.8-19.8 x 13.3-14.7 x 2.6-3.2 cm, 0.20-0.30 kg, friction 0.45",
    }

    def build(self, spec: mujoco.MjSpec, layout: SceneLayout) -> None:
        top = layout.table_top_z + self.STAND_HEIGHT
        self.stand_top_z = top
        stand = spec.worldbody.add_body(name="stand", pos=[*self.STAND_CENTER, top - self.STAND_HEIGHT / 2])
        add_static_box(stand, "stand_geom", (*self.STAND_HALF, self.STAND_HEIGHT / 2), (0, 0, 0), STAND_RGBA)
        z = top
        for i in range(2):
            add_free_geom(
                self,
                spec,
                f"lower{i}",
                mujoco.mjtGeom.mjGEOM_BOX,
                self.LOWER_HALF,
                0.35,
                (*self.STAND_CENTER, z + self.LOWER_HALF[2]),
                rgba=(0.3 + 0.2 * i, 0.4, 0.55, 1.0),
                friction=(0.9, 0.005, 0.0001),
            )
            z += 2 * self.LOWER_HALF[2]
        self.support_top_z = z
        add_free_geom(
            self,
            spec,
            "book",
            mujoco.mjtGeom.mjGEOM_BOX,
            self.BOOK_HALF,
            0.18,
            (*self.STAND_CENTER, z + self.BOOK_HALF[2]),
            rgba=self.BOOK_RGBA,
            friction=self.BOOK_FRICTION,
            solref=SOFT_SOLREF,
        )
        self.half_size = np.array(self.BOOK_HALF)
        self.edge_side = 1.0

    def bind(self, model: mujoco.MjModel, scene) -> None:
        super().bind(model, scene)
        self.ground_geoms = np.array(
            [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, n) for n in ("table_top", "floor")]
        )

    def stand_edge_y(self, side: float | None = None) -> float:
        """y of the lower books' outer long edge on ``side`` (the edge the book is slid over), at
        the episode's start (see :attr:`support_edge`)."""
        s = self.edge_side if side is None else side
        return self.support_edge[1 if s > 0 else 0]

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        z = self.stand_top_z
        edges = []
        for i in range(2):
            o = self.objects[f"lower{i}"]
            yaw = float(rng.uniform(-1, 1) * math.radians(4))
            off = rng.uniform(-0.006, 0.006, 2)
            o.set_pose(
                data,
                (
                    self.STAND_CENTER[0] + off[0],
                    self.STAND_CENTER[1] + off[1],
                    z + self.LOWER_HALF[2] + 0.0005,
                ),
                yaw_quat(yaw),
            )
            ext = abs(self.LOWER_HALF[0] * math.sin(yaw)) + abs(self.LOWER_HALF[1] * math.cos(yaw))
            edges.append((self.STAND_CENTER[1] + off[1] - ext, self.STAND_CENTER[1] + off[1] + ext))
            z += 2 * self.LOWER_HALF[2] + 0.0005
        # the stack's outer edges (the fingers must stay outside both lower books)
        self.support_edge = (min(e[0] for e in edges), max(e[1] for e in edges))
        self.support_top_z = z
        half = np.array(self.BOOK_HALF) + rng.uniform(-1, 1, 3) * np.array([0.005, 0.0035, 0.0015])
        mass = float(rng.uniform(*self.BOOK_MASS))
        yaw = float(rng.uniform(-1, 1) * math.radians(8))
        side = 1.0 if rng.uniform() < 0.5 else -1.0
        inset = float(rng.uniform(0.005, 0.03))
        dx = float(rng.uniform(-0.015, 0.015))
        book = self.objects["book"]
        set_box(model, book, half, mass)
        self.half_size, self.edge_side = half, side
        ext_y = abs(half[0] * math.sin(yaw)) + abs(half[1] * math.cos(yaw))
        y = self.stand_edge_y(side) - side * (inset + ext_y)
        book.set_pose(data, (self.STAND_CENTER[0] + dx, y, z + half[2] + 0.0005), yaw_quat(yaw))
        self.commit_model_edits(model)

    def constraint_parts(self, model: mujoco.MjModel, data: mujoco.MjData) -> dict[str, bool]:
        return {"rest_stays_put": self.stays_put(data, ("lower0", "lower1"))}

    def environment_state(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        """Pose (7) of the book and of the two lower books, then the book's half sizes (3)."""
        parts = []
        for n in ("book", "lower0", "lower1"):
            o = self.objects[n]
            parts += [o.pos(data), o.quat(data)]
        return np.concatenate([*parts, self.half_size]).astype(np.float32)


# --- CoveredBox ----------------------------------------------------------------------------------
@register_task
class CoveredBox(LiftHoldTask):
    """Take a box that a board lying on top of it hides from above.

    **Scene.** A stand (a static block, 15 cm high, 30 x 22 cm top) at (0.46, 0); the target (a
    5 cm box) stands on it near one of its long edges, and a board (20 x 16 x 1 cm) lies flat on
    the box, overhanging it on every side and the stand's edge by 3.5-6 cm.

    **Randomization.** Box half sizes 2.3-2.7 cm (x, y), 2.2-2.8 cm (z), mass 0.15-0.3 kg, yaw
    +-20 deg, x +-3 cm, its centre 3.5-5 cm inside the stand's edge on a random side; board mass
    0.06-0.12 kg, yaw +-10 deg, its centre +-1 cm (x) and 0.5-1.5 cm outward (y) of the box's.

    **Success rule.** The box rises ``success_height`` = 0.12 m above its rest height while a
    gripper geom touches it, for ``hold_steps`` = 10 consecutive steps, with the board not
    touching the box during those steps (``uncovered``); constraint ``box_stays_on_stand``: the
    box never touches the table or the floor (it must not be knocked off while the board is
    removed). ``info``: ``is_success``, ``lift``, ``lifted``, ``held``, ``held_steps``,
    ``constraint_ok``, ``box_stays_on_stand``, ``uncovered``.

    **Gripper strategies.** suction: lift the board away from above by its centre, drop it
    beside the stand, then take the box from above (``lift_cover_then_suction``); parallel jaw,
    three finger, soft, dexterous: the board is too wide to pinch from above, so pinch its overhanging
    edge from the side (closing axis vertical), draw it off and drop it beside the stand, then pick
    the box from above (``side_pinch_cover_then_pick``; soft fingers included: the board is held
    only while it is drawn off).
    """

    name = "CoveredBox"
    # tabletop arms: not the SO-101: the board is never put aside (0/20 with every SO-101
    # gripper) (`bench/bench_expert_success.py --tasks CoveredBox --platforms so101 --episodes
    # 20`, tasks opened to so101 for the measurement)
    category = "stacked"
    gripper_types = ALL_TYPES
    instruction_templates = (
        "uncover the box hidden under the board and pick it up",
        "get the box out from under the board",
    )
    gripper_instructions = {
        "suction": "lift the board off by its centre, drop it beside the stand, then seal on the box's top and lift it",
        **dict.fromkeys(
            FINGERED_TYPES,
            "pinch the board's overhanging edge from the side, draw it off, then pick the box from above",
        ),
    }
    success_height = 0.12
    hold_steps = 10
    max_episode_steps = 320
    home_tcp = (0.45, 0.0, 0.38)
    target = "box"
    # measured with bench/bench_expert_success.py (20 episodes on franka_panda, 5 on the others);
    # the Inspire hand keeps the dexterous type here
    unsupported_cells = refuse_cells(
        ("shadow_hand",),
        ("*",),
        "its side pinch of the board's edge holds about half the time (8-12/20 on the arms; 4/10 in a rerun), the board falls back onto the box",
    )
    STAND_CENTER = (0.46, 0.0)
    STAND_HALF = (0.15, 0.11)
    STAND_HEIGHT = 0.15
    BOARD_HALF = (0.10, 0.08, 0.005)
    #: object parameters (the ``novel`` variant overrides them): the box's half-size ranges
    #: (x, y, z) and mass range, its colour; the board's mass range, colour and friction
    BOX_HALF = ((0.023, 0.027), (0.023, 0.027), (0.022, 0.028))
    BOX_MASS = (0.15, 0.3)
    BOX_RGBA = (0.85, 0.3, 0.1, 1.0)
    BOARD_MASS = (0.06, 0.12)
    BOARD_RGBA = (0.55, 0.6, 0.65, 1.0)
    BOARD_FRICTION = (0.6, 0.005, 0.0001)
    variants = {
        "novel": {
            "BOX_HALF": ((0.020, 0.023), (0.020, 0.023), (0.026, 0.031)),
            "BOX_MASS": (0.10, 0.22),
            "BOX_RGBA": (0.3, 0.3, 0.8, 1.0),
            "BOARD_MASS": (0.10, 0.16),
            "BOARD_RGBA": (0.7, 0.55, 0.35, 1.0),
            "BOARD_FRICTION": (0.7, 0.005, 0.0001),
        }
    }
    variant_descriptions = {
        "train": "an orange box 4.6-5.4 x 4.6-5.4 x 4.4-5.6 cm (0.15-0.3 kg) under a grey board "
        "(0.06-0.12 kg, friction 0.6)",
        "novel": "a taller, slimmer blue box 4.0-4.6 x 4.0-4.6 x 5.2-6.2 cm (0.10-0.22 kg) under a "
        "heavier wooden board (0.10-0.16 kg, friction 0.7)",
    }

    def build(self, spec: mujoco.MjSpec, layout: SceneLayout) -> None:
        top = layout.table_top_z + self.STAND_HEIGHT
        self.stand_top_z = top
        self.table_z = layout.table_top_z
        stand = spec.worldbody.add_body(name="stand", pos=[*self.STAND_CENTER, top - self.STAND_HEIGHT / 2])
        add_static_box(stand, "stand_geom", (*self.STAND_HALF, self.STAND_HEIGHT / 2), (0, 0, 0), STAND_RGBA)
        self.box_half = np.array([0.025, 0.025, 0.025])
        add_free_geom(
            self,
            spec,
            "box",
            mujoco.mjtGeom.mjGEOM_BOX,
            self.box_half,
            0.2,
            (*self.STAND_CENTER, top + 0.025),
            rgba=self.BOX_RGBA,
        )
        add_free_geom(
            self,
            spec,
            "board",
            mujoco.mjtGeom.mjGEOM_BOX,
            self.BOARD_HALF,
            0.1,
            (*self.STAND_CENTER, top + 0.055),
            rgba=self.BOARD_RGBA,
            friction=self.BOARD_FRICTION,
            solref=SOFT_SOLREF,
        )
        self.half_size = np.array(self.BOARD_HALF)  # the plate the side grasp handles
        self.edge_side = 1.0

    def bind(self, model: mujoco.MjModel, scene) -> None:
        super().bind(model, scene)
        self.ground_geoms = np.array(
            [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, n) for n in ("table_top", "floor")]
        )

    def stand_edge_y(self, side: float | None = None) -> float:
        s = self.edge_side if side is None else side
        return self.STAND_CENTER[1] + s * self.STAND_HALF[1]

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        half = np.array([rng.uniform(*r) for r in self.BOX_HALF])
        box = self.objects["box"]
        set_box(model, box, half, float(rng.uniform(*self.BOX_MASS)))
        self.box_half = half
        side = 1.0 if rng.uniform() < 0.5 else -1.0
        self.edge_side = side
        inset = float(rng.uniform(0.035, 0.05))
        xy = np.array(
            [self.STAND_CENTER[0] + rng.uniform(-0.03, 0.03), self.stand_edge_y(side) - side * inset]
        )
        box.set_pose(
            data,
            (*xy, self.stand_top_z + half[2] + 0.0005),
            yaw_quat(float(rng.uniform(-1, 1) * math.radians(20))),
        )
        board = self.objects["board"]
        set_box(model, board, self.BOARD_HALF, float(rng.uniform(*self.BOARD_MASS)))
        bxy = xy + np.array([rng.uniform(-0.01, 0.01), side * rng.uniform(0.005, 0.015)])
        board.set_pose(
            data,
            (*bxy, self.stand_top_z + 2 * half[2] + self.BOARD_HALF[2] + 0.0015),
            yaw_quat(float(rng.uniform(-1, 1) * math.radians(10))),
        )
        self.commit_model_edits(model)

    def constraint_parts(self, model: mujoco.MjModel, data: mujoco.MjData) -> dict[str, bool]:
        return {
            "box_stays_on_stand": not body_touches(
                model, data, self.objects["box"].body_id, self.ground_geoms
            )
        }

    def hold_conditions(self, model: mujoco.MjModel, data: mujoco.MjData) -> dict[str, bool]:
        # a board still lying on the lifted box does not count
        board, box = self.objects["board"], self.objects["box"]
        return {"uncovered": not body_touches(model, data, board.body_id, box.geom_ids)}

    def environment_state(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        """Pose (7) of the box and of the board, then the box's half sizes (3)."""
        b, c = self.objects["box"], self.objects["board"]
        return np.concatenate([b.pos(data), b.quat(data), c.pos(data), c.quat(data), self.box_half]).astype(
            np.float32
        )
