"""``miga/BoardStand-v0``: lift a thin board out of the slot of its stand: the task and its expert
strategies.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from miga_envs.experts.base import Expert, register_strategy
from miga_envs.experts.primitives import (
    down_mat,
    fixed_jaw_shift,
    most_reachable,
    side_orientations,
    side_pick_phases,
    top_grasp_height,
    top_pick_phases,
    yaw_of_mat,
)
from miga_envs.registration import register_task
from miga_envs.tasks.base import LiftHoldTask, SceneLayout, box_inertia, set_box_half_size
from miga_envs.tasks.constrained.shared import FINGERS, HOLDER_RGBA, SIDE_SUCTION_PRESS, UP
from miga_envs.tasks.helpers import SOFT_SOLREF, add_free_geom, add_static_box, rot2, yaw_quat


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


#: the pads reach this far down the board's broad faces from its top edge (m)
EDGE_PINCH_DEPTH = 0.03


@register_strategy(
    "BoardStand",
    "pinch_top_edge",
    FINGERS,
    "come from above with the closing axis across the board's thickness and pinch its top edge",
)
def board_pinch(ex: Expert):
    t = ex.task
    p = ex.obj_pos("board")
    top = p[2] + t.board_half[2]
    z = top - EDGE_PINCH_DEPTH
    yaw = t.stand_yaw  # closing axis along the stand's x: across the board's thickness
    cands = [down_mat(yaw + k * math.pi) for k in (0, 1, -1)]
    g = np.array([p[0], p[1], z])
    k = most_reachable(ex.env, g + 0.1 * UP, cands)
    g = g + fixed_jaw_shift(ex.profile, t.board_half[0]) * cands[k][:, 0]
    return top_pick_phases(ex, g, cands[k], lift=0.16, approach_height=0.08)


@register_strategy(
    "BoardStand",
    "side_seal_on_face",
    ("suction",),
    "turn the cup horizontal, seal on the board's broad face above the rails and draw it straight up",
)
def board_suction(ex: Expert):
    t = ex.task
    pr = ex.profile
    p = ex.obj_pos("board")
    normal = t.face_normal()
    approach = -normal
    R, R_down = side_orientations(ex, approach)
    # seal centre: the upper half of the face, the cup's rim clear of the rails
    z = max(p[2] + 0.015, ex.table_top_z + t.rail_height + max(pr.half_y, pr.half_x) + 0.01)
    z = min(z, p[2] + t.board_half[2] - 0.03)
    face = p[:2] + normal * t.board_half[0]
    grasp = np.array([*(face + approach * SIDE_SUCTION_PRESS), z])
    standoff = grasp - np.r_[approach * 0.06, 0.0]
    high = standoff + np.array([0, 0, 0.06])
    return side_pick_phases(
        ex,
        R,
        R_down,
        grasp,
        standoff,
        high,
        grasp + np.array([0, 0, 0.16]),
        open_cmd=-1.0,
        insert_cmd=pr.close_cmd,
        close_cmd=pr.close_cmd,
        lift_speed=pr.lift_speed,
        turn_rise=0.04,
        turn_max_steps=140,
        insert_speed=0.004,
        insert_tol=0.002,
        insert_settle=3,
        labels={"insert": "press_on_face", "grasp": "seal"},
        descriptions={
            "orient": "turn the cup horizontal in front of the board",
            "approach_side": "move to the seal height in front of the board",
            "insert": "vacuum on, press the cup onto the board's broad face",
            "grasp": "wait for the seal",
            "lift": "draw the board straight up out of the stand",
            "hold": "hold the board above the stand",
        },
    )


@register_strategy(
    "BoardStand",
    "suction_on_top_edge",
    ("suction",),
    "baseline: seal the cup on the board's top edge from above (narrower than the cup)",
    default=False,
)
def board_naive_suction(ex: Expert):
    t = ex.task
    p = ex.obj_pos("board")
    z = top_grasp_height(ex.profile, p[2], p[2] + t.board_half[2], ex.table_top_z)
    return top_pick_phases(
        ex, np.array([p[0], p[1], z]), down_mat(yaw_of_mat(ex.tcp_mat)), lift=0.16, labels={"grasp": "seal"}
    )


@register_strategy(
    "BoardStand",
    "pinch_across_width",
    FINGERS,
    "baseline: pinch the board across its width from above (wider than a parallel gripper opens)",
    default=False,
)
def board_naive_pinch(ex: Expert):
    t = ex.task
    p = ex.obj_pos("board")
    z = p[2] + t.board_half[2] - EDGE_PINCH_DEPTH
    R = down_mat(t.stand_yaw + math.pi / 2)
    return top_pick_phases(ex, np.array([p[0], p[1], z]), R, lift=0.16, approach_height=0.08)
