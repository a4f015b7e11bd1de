"""``miga/FlatBottle-v0``: lift a tall bottle standing on the table and keep it upright: the task and
its expert strategies.
"""

from __future__ import annotations

import mujoco
import numpy as np

from miga_envs.experts.base import Expert, register_strategy
from miga_envs.experts.primitives import (
    down_mat,
    fixed_jaw_shift,
    nearest_equivalent_yaw,
    top_pick_phases,
    yaw_of_mat,
)
from miga_envs.registration import register_task
from miga_envs.tasks.base import FULL_SIZE_ARMS, LiftHoldTask, SceneLayout, refuse_cells
from miga_envs.tasks.helpers import SOFT_SOLREF, add_free_geom, set_cylinder, tilt_deg


@register_task
class FlatBottle(LiftHoldTask):
    """Lift a tall bottle standing on the table and keep it upright.

    **Scene.** A bottle (a tall cylinder, cap up) stands on the table near the workspace
    centre.

    **Randomization.** Radius 3.1-3.4 cm, half height 9-10.5 cm (18-21 cm tall), mass
    0.25-0.45 kg, position +-4 cm (x, y) around (0.5, 0).

    **Success rule.** The bottle's centre rises ``success_height`` = 0.10 m above its rest
    height while a gripper geom touches it, for ``hold_steps`` = 10 consecutive control steps;
    constraint ``stays_upright``: its axis never tilts more than 20 deg (it would spill).
    ``info``: ``is_success``, ``lift``, ``lifted``, ``held``, ``held_steps``, ``constraint_ok``,
    ``stays_upright``.

    **Gripper strategies.** suction: seal on the flat cap (``suction_cap``): the cup holds it
    on its axis, so it hangs plumb; parallel jaw, three finger, soft: close across the body from
    above, as deep below the cap as the housing allows (``pinch_upper_body``, the gripper's
    ``body_gap``): a pinch at the cap's rim lets a 0.25-0.45 kg bottle pivot about the grip
    and tip past 20 deg. Not supported: dexterous: the Shadow hand lifts it but tips or drops it
    (at most 1/3 over 9 grasp offsets tried; the Inspire hand: 5/5).
    """

    name = "FlatBottle"
    category = "flat"
    gripper_types = ("parallel_jaw", "three_finger", "soft", "suction")
    instruction_templates = (
        "pick up the bottle and keep it upright",
        "lift the standing bottle without tipping it",
    )
    gripper_instructions = {
        **dict.fromkeys(
            ("parallel_jaw", "three_finger", "soft"),
            "close across the bottle's body from above, as far down as the fingers reach, and lift it upright",
        ),
        "suction": "seal on the bottle's cap and lift it upright",
    }
    success_height = 0.10
    max_episode_steps = 180
    target = "bottle"
    # bench_expert_success.py --tasks FlatBottle --episodes 20 (franka_panda) / 5 (the others)
    unsupported_cells = refuse_cells(
        ("so101_jaw", "koch_jaw"),
        FULL_SIZE_ARMS,
        "the bottle slips out of the one-fixed-jaw pinch in the lift (franka_panda 0/20, other arms 1-4/5)",
    )
    RADIUS = (0.031, 0.034)
    HALF_HEIGHT = (0.090, 0.105)
    MASS = (0.25, 0.45)
    RGBA = (0.2, 0.6, 0.35, 1.0)
    FRICTION = (1.0, 0.005, 0.0001)
    variants = {
        "novel": {
            "RADIUS": (0.029, 0.032),
            "HALF_HEIGHT": (0.100, 0.112),
            "MASS": (0.30, 0.50),
            "RGBA": (0.6, 0.8, 0.95, 1.0),
            "FRICTION": (0.8, 0.005, 0.0001),
        }
    }
    variant_descriptions = {
        "train": "a green bottle: 6.2-6.8 cm across, 18-21 cm tall, 0.25-0.45 kg, friction 1.0",
        "novel": "a light-blue water bottle: 5.8-6.4 cm across, 20-22.4 cm tall, 0.30-0.50 kg, friction 0.8",
    }

    def build(self, spec: mujoco.MjSpec, layout: SceneLayout) -> None:
        self.center = layout.workspace_center
        self.table_z = layout.table_top_z
        self.radius, self.half_height = self.RADIUS[1], self.HALF_HEIGHT[1]
        add_free_geom(
            self,
            spec,
            "bottle",
            mujoco.mjtGeom.mjGEOM_CYLINDER,
            (self.radius, self.half_height, 0),
            0.3,
            self.center + np.array([0, 0, self.half_height]),
            rgba=self.RGBA,
            friction=self.FRICTION,
            solref=SOFT_SOLREF,
        )

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        r = float(rng.uniform(*self.RADIUS))
        hh = float(rng.uniform(*self.HALF_HEIGHT))
        mass = float(rng.uniform(*self.MASS))
        xy = self.center[:2] + rng.uniform(-0.04, 0.04, 2)
        bottle = self.objects["bottle"]
        set_cylinder(model, bottle, r, hh, mass)
        self.commit_model_edits(model)
        self.radius, self.half_height = r, hh
        bottle.set_pose(data, (*xy, self.table_z + hh + 0.0005))

    def constraint_parts(self, model: mujoco.MjModel, data: mujoco.MjData) -> dict[str, bool]:
        return {"stays_upright": tilt_deg(self.objects["bottle"].quat(data)) <= 20.0}

    def environment_state(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        """Bottle pose (7), radius, half height."""
        o = self.objects["bottle"]
        return np.concatenate([o.pos(data), o.quat(data), [self.radius, self.half_height]]).astype(np.float32)


def _bottle_pick(ex: Expert, cap: bool) -> list:
    """Top-down grasp of the standing bottle: a cup on the cap (``cap``), or fingers closing
    across the body as deep below the cap as the gripper's housing allows (it stops 1 cm above
    the cap: :attr:`~miga_envs.grippers.base.GraspParams.body_gap`)."""
    t = ex.task
    p = ex.obj_pos("bottle")
    pr = ex.profile
    top = p[2] + t.half_height
    R = down_mat(nearest_equivalent_yaw(0.0, yaw_of_mat(ex.tcp_mat), pr.yaw_period))
    if cap:
        g = np.array([p[0], p[1], top + pr.grasp_z_offset])
    else:
        g = np.array([p[0], p[1], max(top - pr.need("body_gap") + 0.01, p[2])])
        g = g + fixed_jaw_shift(pr, t.radius) * R[:, 0]
    return top_pick_phases(ex, g, R, lift=0.14, approach_height=0.08)


@register_strategy("FlatBottle", "suction_cap", ("suction",), "seal the cup on the bottle's cap")
def flatbottle_suction(ex: Expert):
    return _bottle_pick(ex, cap=True)


@register_strategy(
    "FlatBottle",
    "pinch_upper_body",
    ("parallel_jaw", "three_finger", "soft"),
    "close across the bottle's body from above, as far below the cap as the fingers reach",
)
def flatbottle_pinch(ex: Expert):
    return _bottle_pick(ex, cap=False)
