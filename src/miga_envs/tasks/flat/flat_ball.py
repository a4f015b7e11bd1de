"""``miga/FlatBall-v0``: lift a felt-covered ball (a tennis ball) from the table: the task and its
expert strategies.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from miga_envs.collision import POROUS_CONAFFINITY, POROUS_CONTYPE
from miga_envs.experts.base import Expert, register_strategy
from miga_envs.experts.primitives import down_mat, nearest_equivalent_yaw, top_pick_phases, yaw_of_mat
from miga_envs.gripper_types import FINGERED_TYPES
from miga_envs.registration import register_task
from miga_envs.tasks.base import LiftHoldTask, SceneLayout, refuse_cells
from miga_envs.tasks.helpers import add_free_geom, set_cylinder, set_sphere
from miga_envs.tasks.objects import FeltBall


@register_task
class FlatBall(FeltBall, LiftHoldTask):
    """Lift a felt-covered ball (a tennis ball) from the table.

    **Scene.** A felt-covered ball (tennis-ball sized) rests on the table near the workspace
    centre (rolling friction keeps it from drifting); three flat coasters lie around it as
    distractors.

    **Randomization.** Radius 3.1-3.4 cm, mass 0.04-0.09 kg, position +-4 cm (x, y) around
    (0.5, 0); the three coasters (3-4 cm discs, 4 mm thick, not graspable targets) at random
    angles 10-14 cm from the ball.

    **Success rule.** The ball's centre rises ``success_height`` = 0.12 m above its rest height
    while a gripper geom touches it, for ``hold_steps`` = 10 consecutive control steps; constraint
    ``coasters_still``: no coaster is moved more than 3 cm (the grasp must not sweep the table).
    ``info``: ``is_success``, ``lift``, ``lifted``, ``held``, ``held_steps``, ``constraint_ok``,
    ``coasters_still``.

    **Gripper strategies.** parallel jaw: pinch at the equator (``pinch_equator``); three finger
    and soft: close the fingers around it from slightly above the equator (``envelop``);
    dexterous: cup it in the hand (``power_grasp``). Not supported: suction. The felt cover is
    porous, so a vacuum cup cannot hold a pressure difference on it; the model: the ball's
    collision bits (:data:`POROUS_CONTYPE`) never meet a suction pad's, so the cup's rim touches
    it but the adhesion lip has nothing to pull (``tests/tasks/test_flat_tasks.py`` runs a cup on
    it: no seal, no lift).
    """

    name = "FlatBall"
    # tabletop arms: the SO-101 (its jaw, the Koch jaw, its soft fingers) lifts the ball: 20/20
    # each (`bench/bench_expert_success.py --tasks FlatBall --platforms so101 --episodes 20`,
    # tasks opened to so101 for the measurement)
    tabletop_platforms = ("so101",)
    category = "flat"
    gripper_types = FINGERED_TYPES
    instruction_templates = (
        "pick up the tennis ball",
        "lift the ball off the table",
        "grasp the ball and raise it",
    )
    gripper_instructions = {
        "parallel_jaw": "pinch the ball between the jaws at its equator and lift it",
        **dict.fromkeys(
            ("three_finger", "soft"),
            "close the fingers around the ball from just above its equator and lift it",
        ),
        "dexterous": "cup the ball in the hand, palm above and fingers around it, and lift it",
    }
    success_height = 0.12
    max_episode_steps = 160
    # the one-fixed-jaw tabletop jaws on the xArm7: the ball rolls out of the pinch in the lift
    # (bench_expert_success.py --tasks FlatBall --platforms xarm7 --episodes 20: 14/20 each)
    unsupported_cells = refuse_cells(
        ("so101_jaw", "koch_jaw"),
        ("xarm7",),
        "the ball rolls out of the one-fixed-jaw pinch in the lift (14/20)",
    )
    N_COASTERS = 3
    BALL_RGBA = (0.95, 0.85, 0.2, 1.0)
    variants = {
        "novel": {
            "RADIUS": (0.0275, 0.030),
            "MASS": (0.08, 0.13),
            "BALL_RGBA": (0.9, 0.35, 0.55, 1.0),
            "BALL_FRICTION": (0.8, 0.005, 0.0005),
        }
    }
    variant_descriptions = {
        "train": "a yellow felt tennis ball: radius 3.1-3.4 cm, 0.04-0.09 kg, friction 1.0",
        "novel": "a smaller, heavier pink felt ball: radius 2.75-3.0 cm, 0.08-0.13 kg, friction 0.8",
    }

    def build(self, spec: mujoco.MjSpec, layout: SceneLayout) -> None:
        self.center = layout.workspace_center
        self.table_z = layout.table_top_z
        r = self.RADIUS[1]
        self.add_ball(spec, r, self.center + np.array([0, 0, r]))
        for i in range(self.N_COASTERS):
            add_free_geom(
                self,
                spec,
                f"coaster{i}",
                mujoco.mjtGeom.mjGEOM_CYLINDER,
                (0.02, 0.002, 0),
                0.01,
                self.center + np.array([0.12, 0.04 * i, 0.002]),
                rgba=(0.3, 0.55, 0.35, 1.0),
            )
        self.radius = r

    def bind(self, model: mujoco.MjModel, scene) -> None:
        super().bind(model, scene)
        g = self.resist_rolling(model)
        # the felt cover is porous: no suction pad can seal on it (see POROUS_CONTYPE)
        model.geom_contype[g] = POROUS_CONTYPE
        model.geom_conaffinity[g] = POROUS_CONAFFINITY

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        r, mass = self.draw_ball(rng)
        xy = self.center[:2] + rng.uniform(-0.04, 0.04, 2)
        ball = self.objects["ball"]
        set_sphere(model, ball, r, mass)
        self.radius = r
        ball.set_pose(data, (*xy, self.table_z + r + 0.0005))
        angles = rng.uniform(0, 2 * math.pi) + np.arange(self.N_COASTERS) * 2 * math.pi / self.N_COASTERS
        angles = angles + rng.uniform(-0.4, 0.4, self.N_COASTERS)
        for i, a in enumerate(angles):
            d = float(rng.uniform(0.10, 0.14))
            cr = float(rng.uniform(0.015, 0.02))
            c = self.objects[f"coaster{i}"]
            set_cylinder(model, c, cr, 0.002, 0.01)
            c.set_pose(data, (xy[0] + d * math.cos(a), xy[1] + d * math.sin(a), self.table_z + 0.0025))
        self.commit_model_edits(model)

    def constraint_parts(self, model: mujoco.MjModel, data: mujoco.MjData) -> dict[str, bool]:
        moved = max(
            float(
                np.linalg.norm(
                    self.objects[f"coaster{i}"].pos(data)[:2] - self.objects[f"coaster{i}"].rest_pos[:2]
                )
            )
            for i in range(self.N_COASTERS)
        )
        return {"coasters_still": moved <= 0.03}

    def environment_state(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        """Ball pose (7) and radius (1), then each coaster's pose (7)."""
        parts = [self.objects["ball"].pos(data), self.objects["ball"].quat(data), [self.radius]]
        for i in range(self.N_COASTERS):
            o = self.objects[f"coaster{i}"]
            parts += [o.pos(data), o.quat(data)]
        return np.concatenate(parts).astype(np.float32)


def _ball_pick(
    ex: Expert, above_center: float, lift: float = 0.16, clearance: float = 0.004, along: float = 0.0
) -> list:
    t = ex.task
    p = ex.obj_pos("ball")
    yaw = nearest_equivalent_yaw(0.0, yaw_of_mat(ex.tcp_mat), ex.profile.yaw_period)
    R = down_mat(yaw)
    z = max(p[2] + above_center, t.table_z + ex.profile.reach_depth + clearance)
    g = np.array([p[0], p[1], z]) + along * R[:, 0]
    return top_pick_phases(ex, g, R, lift=lift, approach_height=0.08)


@register_strategy(
    "FlatBall", "pinch_equator", ("parallel_jaw",), "pinch the ball between the jaws at its equator"
)
def flatball_pinch(ex: Expert):
    return _ball_pick(ex, 0.0)


@register_strategy(
    "FlatBall",
    "envelop",
    ("three_finger", "soft"),
    "close the fingers around the ball from just above its equator",
)
def flatball_envelop(ex: Expert):
    return _ball_pick(ex, 0.004)


@register_strategy(
    "FlatBall", "power_grasp", ("dexterous",), "cup the ball in the hand: palm above, fingers around"
)
def flatball_power(ex: Expert):
    # the hand's power-grasp offset (GripperProfile.power_offset): for the Inspire hand the palm
    # as low as the fingertips allow (the target lies below the table's virtual floor, which
    # clamps it), so the fingers curl under the ball's equator
    dx, dz = ex.profile.power_offset
    return _ball_pick(ex, dz, clearance=-0.01, along=dx)
