"""``miga/UprightCup-v0``: lift a filled cup by its body and keep it upright: the task and its expert
strategies.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from miga_envs.experts.base import Actuate, Expert, register_strategy
from miga_envs.experts.primitives import (
    approach_descend_phases,
    down_mat,
    lift_hold_phases,
    side_orientations,
    side_pick_phases,
    yaw_near,
    yaw_of_mat,
)
from miga_envs.registration import register_task
from miga_envs.tasks.base import LiftHoldTask, SceneLayout
from miga_envs.tasks.helpers import (
    add_free_body,
    add_object_geom,
    cylinder_inertia,
    find_geom,
    set_body_inertia,
    set_cylinder_size,
    tilt_deg,
    yaw_quat,
)
from miga_envs.tasks.semantic.shared import CYLINDER, _naive_top, _z


@register_task
class UprightCup(LiftHoldTask):
    """Lift a filled cup by its body and keep it upright (``miga/UprightCup-v0``).

    **Scene.** A cylindrical cup (radius 2.8-3.2 cm, 9.5-11 cm tall) full of liquid stands on the
    table. Its top 2.5 cm is the rim band (a separate geom, white: where lips touch), the rest is
    the body (blue).

    **Strategies.** A parallel jaw's fingers are shorter than the rim band: from above, its
    housing lands on the rim before its pads reach the body, so it comes in from the side (tcp
    horizontal) and closes across the body at the centre-of-mass height. The three-finger
    gripper and the soft gripper have long fingers: they straddle the cup from above and close
    on the body, palm / manifold high above the rim. All lift slowly. Suction is not supported
    (the cup's top is open).

    **Randomization.** Position x in 0.46-0.54 m, y in -0.05..0.05 m, yaw; radius, body height
    7-8.5 cm, filled mass 0.20-0.35 kg.

    **Success rule** (reported in ``info``): ``lifted`` (cup 0.10 m above its rest height) and
    ``held`` (the gripper touches the cup's body) for ``hold_steps`` = 10 consecutive control steps,
    and the constraint holds throughout the episode: ``max_tilt_deg`` (largest tilt of the cup axis
    from vertical since the reset) stays at or below ``tilt_limit_deg`` = 15 and ``rim_contact``
    (the gripper touched the rim at some step since the reset) stays False. ``tilt_deg`` is the
    current tilt, ``upright`` whether the tilt record is within the limit.
    """

    name = "UprightCup"
    # tabletop arms: not the SO-101: its soft fingers succeed (20/20) but its jaws' side pinch
    # needs a horizontal tcp the 5 joints cannot hold (0/20) (`bench/bench_expert_success.py
    # --tasks UprightCup --platforms so101 --episodes 20`, tasks opened to so101 for the
    # measurement)
    category = "semantic"
    gripper_types = ("parallel_jaw", "three_finger", "soft")
    success_height = 0.10
    max_episode_steps = 250
    target = "cup"
    tilt_limit_deg = 15.0
    RIM_HALF = 0.0125
    #: object parameters (the ``novel`` variant overrides them): radius, body-height and filled
    #: mass ranges, body colour, friction of body and rim
    RADIUS = (0.028, 0.032)
    BODY_HEIGHT = (0.070, 0.085)
    MASS = (0.20, 0.35)
    BODY_RGBA = (0.2, 0.45, 0.8, 1.0)
    CUP_FRICTION = (1.0, 0.005, 0.0001)
    variants = {
        "novel": {
            "RADIUS": (0.025, 0.0275),
            "BODY_HEIGHT": (0.064, 0.072),
            "MASS": (0.15, 0.25),
            "BODY_RGBA": (0.8, 0.35, 0.2, 1.0),
            "CUP_FRICTION": (0.8, 0.005, 0.0001),
        }
    }
    variant_descriptions = {
        "train": "a blue mug: radius 2.8-3.2 cm, body 7-8.5 cm + 2.5 cm rim, filled 0.20-0.35 kg, friction 1.0",
        "novel": "a slimmer, shorter terracotta mug: radius 2.5-2.75 cm, body 6.4-7.2 cm + 2.5 cm rim, "
        "filled 0.15-0.25 kg, friction 0.8",
    }
    instruction_templates = (
        "lift the full mug by its body, keeping it upright and away from the rim",
        "pick up the filled mug without spilling and without touching its rim",
    )
    gripper_instructions = {
        "parallel_jaw": "come in from the side with the tcp horizontal, close across the mug's body and lift it slowly, upright",
        "three_finger": "wrap the three fingers round the mug's body with the palm high above the rim and lift it slowly",
        "soft": "straddle the mug from above, close the long soft fingers on its lower body and lift it slowly",
    }

    def build(self, spec: mujoco.MjSpec, layout: SceneLayout) -> None:
        self.top_z = layout.table_top_z
        c = layout.workspace_center
        body = add_free_body(self, spec, "cup", (c[0], c[1], self.top_z))
        add_object_geom(
            body, "cup_body", CYLINDER, (0.03, 0.04), (0, 0, 0.04), 0.2, self.BODY_RGBA, self.CUP_FRICTION
        )
        add_object_geom(
            body,
            "cup_rim",
            CYLINDER,
            (0.03, self.RIM_HALF),
            (0, 0, 0.08 + self.RIM_HALF),
            0.02,
            (0.95, 0.95, 0.95, 1.0),
            self.CUP_FRICTION,
        )
        body.add_geom(
            name="cup_liquid",
            type=CYLINDER,
            size=[0.026, 0.001],
            pos=[0, 0, 0.096],
            rgba=[0.45, 0.25, 0.1, 1],
            contype=0,
            conaffinity=0,
            density=0,
            group=2,
        )

    def bind(self, model: mujoco.MjModel, scene) -> None:
        super().bind(model, scene)
        self.body_geom = find_geom(model, "cup_body")
        self.rim_geom = find_geom(model, "cup_rim")
        self.liquid_geom = find_geom(model, "cup_liquid")

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        xy = np.array([0.5 + rng.uniform(-0.04, 0.04), rng.uniform(-0.05, 0.05)])
        yaw = rng.uniform(-math.pi, math.pi)
        r = rng.uniform(*self.RADIUS)
        hb = rng.uniform(*self.BODY_HEIGHT) / 2  # body half height
        mass = rng.uniform(*self.MASS)
        rh = self.RIM_HALF
        self.radius, self.body_half_height, self.height = r, hb, 2 * hb + 2 * rh
        set_cylinder_size(model, self.body_geom, r, hb)
        model.geom_pos[self.body_geom] = (0, 0, hb)
        set_cylinder_size(model, self.rim_geom, r, rh)
        model.geom_pos[self.rim_geom] = (0, 0, 2 * hb + rh)
        set_cylinder_size(model, self.liquid_geom, r - 0.004, 0.001)
        model.geom_pos[self.liquid_geom] = (0, 0, 2 * hb + 2 * rh + 0.0005)
        # the liquid fills the body: mass split by height
        m_body = mass * (2 * hb) / (2 * hb + 2 * rh)
        m_rim = mass - m_body
        cup = self.objects["cup"]
        set_body_inertia(
            model,
            cup.body_id,
            [
                (m_body, (0, 0, hb), cylinder_inertia(m_body, r, hb)),
                (m_rim, (0, 0, 2 * hb + rh), cylinder_inertia(m_rim, r, rh)),
            ],
        )
        self.commit_model_edits(model)
        cup.set_pose(data, (*xy, self.top_z + 0.0005), yaw_quat(yaw))

    def reset_trackers(self, model, data) -> None:
        self.max_tilt = tilt_deg(self.objects["cup"].quat(data))
        self.rim_contact = self.contacts.touches_geoms(data, [self.rim_geom])

    def update_trackers(self, model, data) -> None:
        self.max_tilt = max(self.max_tilt, tilt_deg(self.objects["cup"].quat(data)))
        self.rim_contact = self.rim_contact or self.contacts.touches_geoms(data, [self.rim_geom])

    def is_held(self, model, data) -> bool:
        return self.contacts.touches_geoms(data, [self.body_geom])

    def constraint_parts(self, model, data) -> dict[str, bool]:
        return {"upright": bool(self.max_tilt <= self.tilt_limit_deg), "rim_untouched": not self.rim_contact}

    def report_parts(self, model, data) -> dict:
        return {
            "tilt_deg": tilt_deg(self.objects["cup"].quat(data)),
            "max_tilt_deg": float(self.max_tilt),
            "tilt_limit_deg": float(self.tilt_limit_deg),
            "rim_contact": bool(self.rim_contact),
        }


def _cup_plan(ex: Expert):
    t = ex.task
    prof = ex.profile
    p = ex.obj_pos("cup")
    com = ex.env.data.xipos[t.objects["cup"].body_id].copy()
    rim_bottom = 2 * t.body_half_height  # above the table
    com_h = com[2] - ex.table_top_z
    pad_up = prof.pad_up
    z_hi = rim_bottom - pad_up - 0.008  # pads (and the finger bodies above them) stay below the rim
    z = min(com_h + 0.005, z_hi)
    z = max(z, prof.tip_depth + 0.004)
    if prof.gripper_type == "soft":
        z = min(max(com_h - 0.005, prof.tip_depth + 0.002), z_hi)
    yaw = yaw_near(ex, yaw_of_mat(ex.tcp_mat), math.pi)
    R = down_mat(yaw)
    grasp = np.array([p[0], p[1], _z(ex, z)])
    above = np.array([p[0], p[1], _z(ex, t.height + prof.tip_depth + 0.04)])
    return R, grasp, above


def _cup_phases(ex: Expert, lift_speed: float):
    prof = ex.profile
    R, grasp, above = _cup_plan(ex)
    return [
        *approach_descend_phases(
            above,
            grasp,
            R,
            prof.open_cmd,
            approach_description="move above the cup, fingers open, clear of the rim",
            descend_description="lower the fingers down around the cup's body, straddling the rim",
            jitter=0.002,
            approach_tol=0.004,
        ),
        Actuate("grasp_body", prof.close_cmd, description="close on the body, below the rim"),
        *lift_hold_phases(
            grasp + np.array([0, 0, 0.15]),
            R,
            prof.close_cmd,
            lift_speed,
            lift_description="lift slowly, keeping the cup upright",
            hold_description="hold the cup still and upright",
            label="lift_upright",
            max_steps=120,
        ),
    ]


@register_strategy(
    "UprightCup",
    "side_pinch_body",
    ("parallel_jaw",),
    "come in from the side with the tcp horizontal, close across the body, lift slowly upright",
)
def cup_side_pinch(ex: Expert):
    """A parallel jaw's fingers are shorter than the cup: from above, its housing would land on
    the rim. It turns horizontal and closes across the body at the centre-of-mass height."""
    t = ex.task
    prof = ex.profile
    p = ex.obj_pos("cup")
    com_h = ex.env.data.xipos[t.objects["cup"].body_id][2] - ex.table_top_z
    s = 1.0 if p[1] >= 0 else -1.0  # come in from the table's centre line
    approach = np.array([0.0, s])
    R, R_down = side_orientations(ex, approach)
    z = min(max(com_h, prof.half_y + 0.004), 2 * t.body_half_height - 0.02)
    grasp = np.array([p[0], p[1], _z(ex, z)])
    standoff = grasp - np.r_[approach * (t.radius + 0.06), 0.0]
    high = standoff + np.array([0, 0, 0.10])
    return side_pick_phases(
        ex,
        R,
        R_down,
        grasp,
        standoff,
        high,
        grasp + np.array([0, 0, 0.15]),
        open_cmd=prof.open_cmd,
        insert_cmd=prof.open_cmd,
        close_cmd=prof.close_cmd,
        lift_speed=0.010,
        turn_rise=0.03,
        turn_max_steps=120,
        lift_max_steps=120,
        labels={"grasp": "grasp_body", "lift": "lift_upright"},
        descriptions={
            "orient": "pitch the tcp horizontal beside the cup",
            "approach_side": "lower to the cup's centre-of-mass height beside it",
            "insert": "move in so the fingers straddle the body",
            "grasp": "close across the body, below the rim",
            "lift": "lift slowly, keeping the cup upright",
            "hold": "hold the cup still and upright",
        },
    )


@register_strategy(
    "UprightCup",
    "body_pinch_upright",
    ("soft",),
    "straddle the cup from above, close the long soft fingers on its lower body, lift slowly",
)
def cup_pinch(ex: Expert):
    return _cup_phases(ex, lift_speed=0.008)


@register_strategy(
    "UprightCup",
    "body_wrap_upright",
    ("three_finger",),
    "wrap three fingers round the cup's body with the palm high above the rim, lift slowly",
)
def cup_wrap(ex: Expert):
    return _cup_phases(ex, lift_speed=0.010)


@register_strategy(
    "UprightCup",
    "naive_rim_pinch",
    ("parallel_jaw", "three_finger", "soft"),
    "baseline: grab the cup from above by its rim",
    default=False,
)
def cup_naive(ex: Expert):
    t = ex.task
    p = ex.obj_pos("cup")
    z = ex.table_top_z + t.height - 0.010
    return _naive_top(ex, "cup", np.array([p[0], p[1], z]), yaw_of_mat(ex.tcp_mat))
