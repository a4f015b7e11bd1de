"""``miga/BallChannel-v0``: lift a ball out of a narrow channel: the task and its expert strategies."""

from __future__ import annotations

import math

import mujoco
import numpy as np

from miga_envs.experts.base import Expert, register_strategy
from miga_envs.experts.primitives import down_mat, fixed_jaw_shift, most_reachable, top_pick_phases
from miga_envs.gripper_types import FINGERED_TYPES
from miga_envs.registration import register_task
from miga_envs.tasks.base import LiftHoldTask, SceneLayout, set_box_half_size
from miga_envs.tasks.constrained.shared import HOLDER_BALL_VARIANTS, HOLDER_RGBA, UP
from miga_envs.tasks.helpers import add_static_box, rot2, set_sphere, yaw_quat
from miga_envs.tasks.objects import FeltBall, felt_ball_novel


@register_task
class BallChannel(FeltBall, LiftHoldTask):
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
    BALL_RGBA = (0.85, 0.85, 0.2, 1.0)
    variants = {"novel": felt_ball_novel((0.9, 0.35, 0.1, 1.0))}
    variant_descriptions = HOLDER_BALL_VARIANTS

    def build(self, spec: mujoco.MjSpec, layout: SceneLayout) -> None:
        self.top_z = layout.table_top_z
        c = layout.workspace_center
        self.fixture = spec.worldbody.add_body(name="channel", pos=[c[0], c[1], self.top_z])
        for n in ("channel_rail_pos", "channel_rail_neg"):
            add_static_box(self.fixture, n, (0.01, 0.01, 0.01), (0.0, 0.0, 0.01), rgba=HOLDER_RGBA)
        self.add_ball(spec, 0.032, (c[0], c[1], self.top_z + 0.04))

    def bind(self, model: mujoco.MjModel, scene) -> None:
        super().bind(model, scene)
        self.fixture_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "channel")
        self.rail_ids = [
            mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, n)
            for n in ("channel_rail_pos", "channel_rail_neg")
        ]
        self.resist_rolling(model)

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        center = np.array([0.5 + rng.uniform(-0.03, 0.03), rng.uniform(-0.05, 0.05)])
        yaw = float(rng.uniform(-0.6, 0.6))  # channel frame: y along the channel
        r, mass = self.draw_ball(rng)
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


#: a hand's grasp centre moves this much further along its fingers for a ball that can roll (m)
ROLLING_BALL_SHIFT = 0.0125


def _channel_ball_grasp(ex: Expert, above_center: float, along: float = 0.0, across: bool = False) -> list:
    """Top-down grasp of the ball in the channel: the tcp x axis (a gripper's closing axis, a
    hand's finger direction) along the channel (``across``: across it), ``above_center`` over the
    ball's centre, ``along`` that axis."""
    t = ex.task
    p = ex.obj_pos("ball")
    along = along + fixed_jaw_shift(ex.profile, t.radius)
    a = t.channel_axis()
    yaw = math.atan2(a[1], a[0]) + (math.pi / 2 if across else 0.0)
    cands = [down_mat(yaw + k * math.pi) for k in (0, 1, -1)]
    gs = [np.array([p[0], p[1], p[2] + above_center]) + along * R[:, 0] for R in cands]
    k = most_reachable(ex.env, gs[0] + 0.08 * UP, cands)
    return top_pick_phases(ex, gs[k], cands[k], lift=0.15, approach_height=0.08)


@register_strategy(
    "BallChannel",
    "pinch_equator_along",
    ("parallel_jaw",),
    "turn the closing axis along the channel and pinch the ball at its equator",
)
def channel_pinch(ex: Expert):
    return _channel_ball_grasp(ex, 0.0)


@register_strategy(
    "BallChannel",
    "envelop_along",
    ("three_finger", "soft"),
    "close the fingers around the ball along the channel, from just above its equator",
)
def channel_envelop(ex: Expert):
    return _channel_ball_grasp(ex, 0.004)


@register_strategy(
    "BallChannel",
    "cup_along_channel",
    ("dexterous",),
    "point the fingers along the channel and cup the ball from above, palm over the rails",
)
def channel_hand(ex: Expert):
    # the hand's power-grasp offset, shifted towards the fingertips: a ball free to roll along
    # the channel is drawn back towards the thumb as the fingers curl (on the offset alone the
    # Inspire hand lost it in 8 of 15 episodes on the xarm7, ur10 and ur5)
    dx, dz = ex.profile.power_offset
    return _channel_ball_grasp(ex, dz, along=dx + ROLLING_BALL_SHIFT)


@register_strategy(
    "BallChannel",
    "pinch_across_channel",
    ("parallel_jaw", "three_finger", "soft"),
    "baseline: close across the channel (the fingers land on the rails)",
    default=False,
)
def channel_naive(ex: Expert):
    return _channel_ball_grasp(ex, 0.0, across=True)
