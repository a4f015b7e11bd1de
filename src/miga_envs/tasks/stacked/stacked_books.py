"""``miga/StackedBooks-v0``: take the top book off a stack of three books on a low stand, leaving the
others in place: the task and its expert strategies.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from miga_envs.experts.base import Expert, register_strategy
from miga_envs.experts.primitives import push_to_edge_side_grasp_phases, suction_plate_phases
from miga_envs.gripper_types import ALL_TYPES, FINGERED_TYPES
from miga_envs.registration import register_task
from miga_envs.tasks.base import SceneLayout, refuse_cells
from miga_envs.tasks.helpers import SOFT_SOLREF, add_free_geom, set_box, yaw_quat
from miga_envs.tasks.stacked.shared import StackOnStand


@register_task
class StackedBooks(StackOnStand):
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
    target = "book"
    # measured with bench/bench_expert_success.py (20 episodes on franka_panda, 5 on the others);
    # the Inspire hand keeps the dexterous type here
    unsupported_cells = refuse_cells(
        ("shadow_hand",),
        ("*",),
        "its one power synergy curls the fingers against the book's edge and pushes it back onto the stack instead of pinching the overhang (0/20 on every arm; a palm-down hook 2/5)",
    )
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
        z = self.add_stand_and_lower(
            spec,
            layout,
            mujoco.mjtGeom.mjGEOM_BOX,
            self.LOWER_HALF,
            self.LOWER_HALF[2],
            0.35,
            lambda i: (0.3 + 0.2 * i, 0.4, 0.55, 1.0),
        )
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

    def environment_state(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        """Pose (7) of the book and of the two lower books, then the book's half sizes (3)."""
        parts = []
        for n in ("book", "lower0", "lower1"):
            o = self.objects[n]
            parts += [o.pos(data), o.quat(data)]
        return np.concatenate([*parts, self.half_size]).astype(np.float32)


@register_strategy("StackedBooks", "suction_top", ("suction",), "seal on the top book's cover and lift it")
def books_suction(ex: Expert):
    return suction_plate_phases(ex, "book", ex.task.support_top_z)


@register_strategy(
    "StackedBooks",
    "slide_to_edge_side_grasp",
    FINGERED_TYPES,
    "slide the top book over the stack's edge, then pinch the overhang from the side",
)
def books_slide_side(ex: Expert):
    return push_to_edge_side_grasp_phases(
        ex, "book", ex.task.support_top_z, push_label="slide_to_edge", noun="book"
    )
