"""``miga/CoveredBox-v0``: take a box that a board lying on top of it hides from above: the task and
its expert strategies.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from miga_envs.contact import body_touches
from miga_envs.experts.base import Actuate, Expert, Later, MoveTo, register_strategy
from miga_envs.experts.primitives import down_mat, push_to_edge_side_grasp_phases, yaw_of_mat
from miga_envs.gripper_types import ALL_TYPES, FINGERED_TYPES
from miga_envs.registration import register_task
from miga_envs.tasks.base import LiftHoldTask, SceneLayout, refuse_cells
from miga_envs.tasks.helpers import (
    SOFT_SOLREF,
    add_free_geom,
    add_stand,
    set_box,
    yaw_quat,
)
from miga_envs.tasks.stacked.shared import _box_top_pick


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
        top = add_stand(spec, layout.table_top_z, self.STAND_CENTER, self.STAND_HALF, self.STAND_HEIGHT)
        self.stand_top_z = top
        self.table_z = layout.table_top_z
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


def _box_pick_later(ex: Expert):
    labels = {"grasp": "seal"} if ex.profile.is_suction else None

    def build(e: Expert) -> list:
        pick = _box_top_pick(e, "box", e.task.box_half, e.task.stand_top_z, labels=labels)
        # back to the home pose first, turning slowly (a side grasp left the wrist horizontal and
        # the arm far from its home posture): the approach then starts as in a fresh episode
        return [
            MoveTo(
                "return_home",
                e.env.home_tcp_pos,
                down_mat(0.0),
                grip=e.profile.open_cmd,
                speed=0.02,
                rot_speed=0.12,
                tol=0.01,
                rot_tol=0.06,
                max_steps=60,
                description="return to the home pose, pointing down",
            ),
            *pick,
        ]

    return Later(build, ex)


@register_strategy(
    "CoveredBox",
    "lift_cover_then_suction",
    ("suction",),
    "lift the board off by its centre, drop it beside the stand, then seal on the box's top",
)
def covered_suction(ex: Expert):
    t = ex.task
    pr = ex.profile
    b = ex.obj_pos("board")
    s = t.edge_side
    R = down_mat(yaw_of_mat(ex.tcp_mat))
    grasp = np.array([b[0], b[1], b[2] + t.BOARD_HALF[2] + pr.grasp_z_offset])
    up = grasp + np.array([0, 0, 0.07])
    aside = np.array([b[0], t.stand_edge_y() + s * 0.17, up[2]])
    return [
        MoveTo(
            "approach_cover",
            grasp + np.array([0, 0, 0.08]),
            R,
            grip=pr.open_cmd,
            free=True,
            jitter=0.004,
            tol=0.006,
            description="move above the board's centre",
        ),
        MoveTo(
            "descend_cover",
            grasp,
            R,
            grip=pr.open_cmd,
            speed=0.012,
            tol=0.003,
            settle=2,
            stall=3,
            description="lower the cup onto the board",
        ),
        Actuate("seal_cover", pr.close_cmd, description="switch the vacuum on: the cup seals on the board"),
        MoveTo(
            "lift_cover",
            up,
            R,
            grip=pr.close_cmd,
            speed=0.008,
            tol=0.005,
            description="lift the board off the box",
        ),
        MoveTo(
            "move_cover_aside",
            aside,
            R,
            grip=pr.close_cmd,
            speed=0.012,
            tol=0.006,
            description="carry the board out past the stand's edge",
        ),
        Actuate(
            "release_cover",
            pr.open_cmd,
            steps=6,
            description="vent the cup: the board drops beside the stand",
        ),
        _box_pick_later(ex),
    ]


@register_strategy(
    "CoveredBox",
    "side_pinch_cover_then_pick",
    FINGERED_TYPES,
    "pinch the board's overhanging edge from the side, draw it off, then pick the box from above",
)
def covered_side_pinch(ex: Expert):
    t = ex.task
    pr = ex.profile
    s = t.edge_side
    box_top = float(ex.obj_pos("box")[2] + t.box_half[2])
    take = push_to_edge_side_grasp_phases(
        ex, "board", box_top, lift=0.05, noun="board", push=False, hold=False
    )
    R_side = take[0].rot
    return [
        *take,
        MoveTo(
            "move_cover_aside",
            lambda e: e.tcp_pos + np.array([0.0, s * 0.14, 0.02]),
            R_side,
            grip=pr.close_cmd,
            speed=0.01,
            tol=0.006,
            description="draw the board off the box, out past the stand's edge",
        ),
        Actuate("release_cover", pr.open_cmd, description="open: the board drops beside the stand"),
        MoveTo(
            "retreat",
            lambda e: e.tcp_pos + np.array([0.0, 0.0, 0.06]),
            R_side,
            grip=pr.open_cmd,
            speed=0.02,
            tol=0.008,
            max_steps=25,
            description="move the open gripper clear",
        ),
        _box_pick_later(ex),
    ]
