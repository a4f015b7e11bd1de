"""``miga/EggCup-v0``: lift a ball off a narrow cup stand: the task and its expert strategies."""

from __future__ import annotations

import math

import mujoco
import numpy as np

from miga_envs.contact import body_touches
from miga_envs.experts.base import Expert, register_strategy
from miga_envs.experts.primitives import (
    down_mat,
    fixed_jaw_shift,
    most_reachable,
    pinch_mat,
    top_pick_phases,
    yaw_of_mat,
)
from miga_envs.gripper_types import FINGERED_TYPES
from miga_envs.registration import register_task
from miga_envs.tasks.base import LiftHoldTask, SceneLayout, set_box_half_size
from miga_envs.tasks.constrained.shared import HOLDER_BALL_VARIANTS, HOLDER_RGBA, UP
from miga_envs.tasks.helpers import add_static_box, set_sphere, yaw_quat
from miga_envs.tasks.objects import FeltBall, felt_ball_novel


@register_task
class EggCup(FeltBall, LiftHoldTask):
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
    BALL_RGBA = (0.8, 0.9, 0.2, 1.0)
    variants = {"novel": felt_ball_novel((0.95, 0.5, 0.1, 1.0))}
    variant_descriptions = HOLDER_BALL_VARIANTS

    def build(self, spec: mujoco.MjSpec, layout: SceneLayout) -> None:
        self.top_z = layout.table_top_z
        c = layout.workspace_center
        self.fixture = spec.worldbody.add_body(name="eggcup", pos=[c[0], c[1], self.top_z])
        add_static_box(self.fixture, "eggcup_post", (0.01, 0.01, 0.01), (0.0, 0.0, 0.01), rgba=HOLDER_RGBA)
        for i in range(self.CUP_BLOCKS):
            add_static_box(
                self.fixture, f"eggcup_block{i}", (0.01, 0.01, 0.01), (0.0, 0.0, 0.01), rgba=HOLDER_RGBA
            )
        self.add_ball(spec, 0.032, (c[0], c[1], self.top_z + 0.1))

    def bind(self, model: mujoco.MjModel, scene) -> None:
        super().bind(model, scene)
        self.fixture_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "eggcup")
        self.post_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "eggcup_post")
        self.block_ids = [
            mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"eggcup_block{i}")
            for i in range(self.CUP_BLOCKS)
        ]
        self.resist_rolling(model)  # the ball does not roll off the cup by itself
        self.ground_geoms = [
            mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, n) for n in ("table_top", "floor")
        ]

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        center = np.array([0.5 + rng.uniform(-0.03, 0.03), rng.uniform(-0.05, 0.05)])
        yaw = float(rng.uniform(-math.pi, math.pi))
        r, mass = self.draw_ball(rng)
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


def _ball_grasp(ex: Expert, above_center: float, along: float = 0.0, floor: float | None = None) -> list:
    """Top-down grasp of the ball on its cup: the tcp ``above_center`` over the ball's centre
    (``along`` the closing axis), never lower than ``floor`` (world z) when given."""
    p = ex.obj_pos("ball")
    along = along + fixed_jaw_shift(ex.profile, ex.task.radius)
    y0 = yaw_of_mat(ex.tcp_mat)
    cands = [pinch_mat(down_mat(y0 + k * math.pi / 2), ex.profile.opposition_axis) for k in (0, 1, -1)]
    z = p[2] + above_center if floor is None else max(p[2] + above_center, floor)
    gs = [np.array([p[0], p[1], z]) + along * R[:, 0] for R in cands]
    k = most_reachable(ex.env, gs[0] + 0.08 * UP, cands)
    return top_pick_phases(ex, gs[k], cands[k], lift=0.15, approach_height=0.08)


@register_strategy(
    "EggCup", "pinch_equator", ("parallel_jaw",), "pinch the ball between the jaws exactly at its equator"
)
def eggcup_pinch(ex: Expert):
    return _ball_grasp(ex, 0.0)


@register_strategy(
    "EggCup",
    "envelop_above_equator",
    ("three_finger", "soft"),
    "close the fingers around the ball from just above its equator",
)
def eggcup_envelop(ex: Expert):
    return _ball_grasp(ex, 0.004)


@register_strategy(
    "EggCup",
    "cup_around_stand",
    ("dexterous",),
    "cup the ball from above, the fingers curling under its equator around the stand",
)
def eggcup_hand(ex: Expert):
    dx, dz = ex.profile.power_offset
    return _ball_grasp(ex, dz, along=dx)


@register_strategy(
    "EggCup",
    "pinch_high",
    FINGERED_TYPES,
    "baseline: close on the ball's upper half, well above the equator (clear of the stand)",
    default=False,
)
def eggcup_naive(ex: Expert):
    return _ball_grasp(ex, 0.6 * ex.task.radius)
