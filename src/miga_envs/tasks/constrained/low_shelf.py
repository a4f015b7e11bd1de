"""``miga/LowShelf-v0``: lift a box that sits under a low shelf: the task and its expert strategies."""

from __future__ import annotations

import math

import mujoco
import numpy as np

from miga_envs.experts.base import Expert, register_strategy
from miga_envs.experts.primitives import command_for_half_gap, side_orientations, side_pick_phases, tip_reach
from miga_envs.registration import register_task
from miga_envs.tasks.base import LiftHoldTask, SceneLayout, box_inertia, set_box_half_size
from miga_envs.tasks.constrained.shared import FINGERS_2, SIDE_SUCTION_PRESS, _pick_box_in_open, _z
from miga_envs.tasks.helpers import add_static_box, yaw_quat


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


def _shelf_side_plan(ex: Expert, suction: bool):
    t = ex.task
    prof = ex.profile
    p = ex.obj_pos("object")
    Rb = ex.obj_mat("object")
    half = t.box_half
    # the box face that looks out of the shelf's opening
    axes = [Rb[:, 0], -Rb[:, 0], Rb[:, 1], -Rb[:, 1]]
    halves = [half[0], half[0], half[1], half[1]]
    k = int(np.argmin([np.dot(a[:2], t.shelf_axis) for a in axes]))
    normal, depth_half = axes[k][:2] / np.linalg.norm(axes[k][:2]), halves[k]
    across_half = halves[(k + 2) % 4] if k < 2 else halves[k - 2]
    approach = -normal
    R, R_down = side_orientations(ex, approach)
    keep_low = max(prof.half_y, 0.02) + 0.003  # lowest gripper point below the tcp (horizontal)
    z = max(p[2] - ex.table_top_z, keep_low)
    if suction:
        # press a few millimetres past the face: the box slides a little and stays on the lip
        target_xy = p[:2] + normal * depth_half + approach * SIDE_SUCTION_PRESS
    else:
        target_xy = p[:2] - approach * min(0.004, depth_half * 0.2)
    grasp = np.array([target_xy[0], target_xy[1], _z(ex, z)])
    # stand off in front of the board's front edge: the fingertips (or cup) clear of it by 2.5 cm
    inside = float(np.dot(grasp[:2] - t.front_point, t.shelf_axis))
    standoff = max(0.06, inside + tip_reach(ex) + 0.025)
    front = grasp - np.r_[approach * standoff, 0.0]
    # draw out until the box's far side is 3 cm in front of the board's front edge
    far = float(np.dot(p[:2] - t.front_point, t.shelf_axis)) + depth_half
    draw = max(0.0, far) + 0.035
    return R, R_down, grasp, front, approach, draw, across_half


#: what the LowShelf side grasps do after the grasp (fingers and cup alike)
SHELF_EXTRACTION = {
    "extract": "draw the box out from under the shelf",
    "lift": "lift the box clear of the table",
    "hold": "hold the box in front of the shelf",
}


@register_strategy(
    "LowShelf",
    "side_grasp_draw_out",
    FINGERS_2,
    "come in from the side with the tcp horizontal, grasp across the box, draw it out, lift",
)
def lowshelf_fingers(ex: Expert):
    prof = ex.profile
    R, R_down, grasp, front, approach, draw, across_half = _shelf_side_plan(ex, suction=False)
    pre = command_for_half_gap(prof, across_half + 0.015)
    high_front = front + np.array([0, 0, 0.08])
    pulled = grasp - np.r_[approach * draw, 0.0]
    return side_pick_phases(
        ex,
        R,
        R_down,
        grasp,
        front,
        high_front,
        pulled + np.array([0, 0, 0.15]),
        open_cmd=pre,
        insert_cmd=pre,
        close_cmd=prof.close_cmd,
        lift_speed=prof.lift_speed,
        turn_rise=0.04,
        turn_max_steps=140,
        extract_to=pulled + np.array([0, 0, 0.004]),
        descriptions={
            "orient": "turn the tcp horizontal in front of the shelf, fingers pre-shaped",
            "approach_side": "lower to the box's height in front of the shelf",
            "insert": "slide in under the board around the box",
            "grasp": "close across the box",
            **SHELF_EXTRACTION,
        },
    )


@register_strategy(
    "LowShelf",
    "side_suction_draw_out",
    ("suction",),
    "seal the cup on the box's front face with the tcp horizontal, draw it out, lift",
)
def lowshelf_suction(ex: Expert):
    prof = ex.profile
    R, R_down, grasp, front, approach, draw, _ = _shelf_side_plan(ex, suction=True)
    high_front = front + np.array([0, 0, 0.08])
    pulled = grasp - np.r_[approach * draw, 0.0]
    return side_pick_phases(
        ex,
        R,
        R_down,
        grasp,
        front,
        high_front,
        pulled + np.array([0, 0, 0.18]),
        open_cmd=-1.0,
        insert_cmd=prof.close_cmd,
        close_cmd=prof.close_cmd,
        lift_speed=prof.lift_speed,
        turn_rise=0.04,
        turn_max_steps=140,
        insert_speed=0.004,
        insert_tol=0.002,
        insert_settle=3,
        extract_to=pulled + np.array([0, 0, 0.004]),
        labels={"insert": "press_on_face", "grasp": "seal"},
        descriptions={
            "turn": "turn the wrist so the cup can pitch up towards the shelf",
            "orient": "turn the cup horizontal in front of the shelf",
            "approach_side": "lower to the box's height in front of the shelf",
            "insert": "vacuum on, press the cup onto the box's front face",
            "grasp": "wait for the seal",
            **SHELF_EXTRACTION,
        },
    )


@register_strategy(
    "LowShelf",
    "naive_top_pick",
    ("parallel_jaw", "soft", "suction"),
    "baseline: pick the box from above (the shelf board is in the way)",
    default=False,
)
def lowshelf_naive(ex: Expert):
    return _pick_box_in_open(ex, "object", lift=0.15)
