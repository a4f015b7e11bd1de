"""``miga/FlatCase-v0``: lift a thin flat box (a DVD case) off a low stand: the task and its expert
strategies.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from miga_envs.contact import body_touches
from miga_envs.experts.base import Actuate, Call, Expert, MoveTo, register_strategy
from miga_envs.experts.primitives import (
    PUSH_STEP,
    closing_yaw_for_box,
    down_mat,
    lift_hold_phases,
    plate_overhang,
    push_to_edge_side_grasp_phases,
    suction_plate_phases,
    top_pick_phases,
    yaw_of_mat,
    yaw_of_quat,
)
from miga_envs.gripper_types import FINGERED_TYPES
from miga_envs.registration import register_task
from miga_envs.tasks.base import LiftHoldTask, SceneLayout
from miga_envs.tasks.helpers import (
    SOFT_SOLREF,
    add_free_geom,
    add_stand,
    set_box,
    yaw_quat,
)


@register_task
class FlatCase(LiftHoldTask):
    """Lift a thin flat box (a DVD case) off a low stand.

    **Scene.** A stand (a static block 15 cm high, 30 x 22 cm top, centred at x = 0.46 m, y = 0)
    on the table; the case lies flat on it, its long side roughly along x.

    **Randomization** (per episode, from the env's seeded generator): case half sizes
    (9.7 +- 0.5, 8.1 +- 0.25, 0.75 +- 0.1) cm, mass 0.10-0.18 kg, yaw +-10 deg; it lies
    shifted toward one of the stand's two long edges (side drawn at random), its near edge
    1.5-4 cm inside that edge; x offset +-2 cm. (A DVD case is 13.5 cm wide; this one is 15.7-16.7
    cm, wider than the Robotiq 3F's 15.5 cm opening, which would otherwise straddle it from above.)

    **Success rule.** The case's centre rises ``success_height`` = 0.10 m above its rest height
    while a gripper geom touches it, for ``hold_steps`` = 10 consecutive control steps, and the
    constraint ``not_dropped`` holds throughout: the case never touches the table top or the
    floor (it must not be pushed off the stand). ``info`` reports ``is_success``, ``lift``,
    ``lifted``, ``held``, ``held_steps``, ``constraint_ok``, ``not_dropped``.

    **Gripper strategies.** suction: seal on the top face and lift (``suction_top``);
    parallel jaw, three finger, dexterous: the plate is too thin to pinch from above and too wide
    for an aperture across it, so push it over the stand's edge and pinch the overhang from the
    side (``push_to_edge_side_grasp``). Not supported: soft (its compliant fingers curl away from
    a 1.5 cm plate edge and cannot hold the cantilevered case).
    """

    name = "FlatCase"
    # tabletop arms: not the SO-101: its jaw cannot do the side pinch (the 5 joints cannot hold
    # the tcp horizontal), its cup seals but does not lift the case (0/20 each)
    # (`bench/bench_expert_success.py --tasks FlatCase --platforms so101 --episodes 20`, tasks
    # opened to so101 for the measurement)
    category = "flat"
    gripper_types = ("parallel_jaw", "three_finger", "suction", "dexterous")
    instruction_templates = (
        "pick up the flat case lying on the stand",
        "lift the DVD case off the stand",
        "take the thin case from the stand",
    )
    gripper_instructions = {
        "suction": "seal on the case's top face and lift it straight up off the stand",
        **dict.fromkeys(
            ("parallel_jaw", "three_finger", "dexterous"),
            "push the case over the stand's edge, then pinch the overhang from the side and lift it",
        ),
    }
    success_height = 0.10
    max_episode_steps = 300
    home_tcp = (0.45, 0.0, 0.38)
    target = "case"

    #: stand: centre (x, y), half sizes (x, y), height
    STAND_CENTER = (0.46, 0.0)
    STAND_HALF = (0.15, 0.11)
    STAND_HEIGHT = 0.15
    #: object parameters (the ``novel`` variant overrides them): mean half sizes, mass range,
    #: colour, friction
    CASE_HALF = (0.097, 0.081, 0.0075)
    CASE_MASS = (0.10, 0.18)
    CASE_RGBA = (0.15, 0.3, 0.75, 1.0)
    CASE_FRICTION = (0.8, 0.005, 0.0001)
    variants = {
        "novel": {
            "CASE_HALF": (0.0915, 0.0805, 0.0085),
            "CASE_MASS": (0.16, 0.26),
            "CASE_RGBA": (0.1, 0.1, 0.12, 1.0),
            "CASE_FRICTION": (0.65, 0.005, 0.0001),
        }
    }
    variant_descriptions = {
        "train": "a blue DVD case: 18.4-20.4 x 15.7-16.7 x 1.3-1.7 cm, 0.10-0.18 kg, friction 0.8",
        "novel": "a black game case: 17.3-19.3 x 15.6-16.6 x 1.5-1.9 cm, 0.16-0.26 kg, friction 0.65",
    }

    def build(self, spec: mujoco.MjSpec, layout: SceneLayout) -> None:
        self.layout = layout
        top = add_stand(spec, layout.table_top_z, self.STAND_CENTER, self.STAND_HALF, self.STAND_HEIGHT)
        self.stand_top_z = top
        add_free_geom(
            self,
            spec,
            "case",
            mujoco.mjtGeom.mjGEOM_BOX,
            self.CASE_HALF,
            0.18,
            (*self.STAND_CENTER, top + self.CASE_HALF[2]),
            rgba=self.CASE_RGBA,
            friction=self.CASE_FRICTION,
            solref=SOFT_SOLREF,
        )
        self.half_size = np.array(self.CASE_HALF)
        self.edge_side = 1.0

    def bind(self, model: mujoco.MjModel, scene) -> None:
        super().bind(model, scene)
        names = ("table_top", "floor")
        self.ground_geoms = np.array([mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, n) for n in names])
        self.stand_geom = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "stand_geom")

    def stand_edge_y(self, side: float | None = None) -> float:
        """y of the stand's long edge on ``side`` (+1 / -1; default: the episode's side)."""
        s = self.edge_side if side is None else side
        return self.STAND_CENTER[1] + s * self.STAND_HALF[1]

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        half = np.array(self.CASE_HALF) + rng.uniform(-1, 1, 3) * np.array([0.005, 0.0025, 0.001])
        mass = float(rng.uniform(*self.CASE_MASS))
        yaw = float(rng.uniform(-1, 1) * math.radians(10))
        side = 1.0 if rng.uniform() < 0.5 else -1.0
        inset = float(rng.uniform(0.015, 0.04))
        dx = float(rng.uniform(-0.02, 0.02))
        obj = self.objects["case"]
        set_box(model, obj, half, mass)
        self.commit_model_edits(model)
        self.half_size, self.edge_side = half, side
        # the case's extent across y at this yaw
        ext_y = abs(half[0] * math.sin(yaw)) + abs(half[1] * math.cos(yaw))
        y = self.stand_edge_y(side) - side * (inset + ext_y)
        obj.set_pose(data, (self.STAND_CENTER[0] + dx, y, self.stand_top_z + half[2] + 0.0005), yaw_quat(yaw))

    def constraint_parts(self, model: mujoco.MjModel, data: mujoco.MjData) -> dict[str, bool]:
        return {"not_dropped": not body_touches(model, data, self.objects["case"].body_id, self.ground_geoms)}

    def environment_state(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        """Case position (3), quaternion (4, wxyz), half sizes (3)."""
        o = self.objects["case"]
        return np.concatenate([o.pos(data), o.quat(data), self.half_size]).astype(np.float32)


@register_strategy("FlatCase", "suction_top", ("suction",), "seal the cup on the case's top face and lift it")
def flatcase_suction(ex: Expert):
    return suction_plate_phases(ex, "case", ex.task.stand_top_z)


@register_strategy(
    "FlatCase",
    "push_to_edge_side_grasp",
    ("parallel_jaw", "three_finger", "soft"),
    "push the case over the stand's edge, then pinch the overhang from the side (closing axis vertical)",
)
def flatcase_push_side(ex: Expert):
    return push_to_edge_side_grasp_phases(ex, "case", ex.task.stand_top_z, noun="case")


#: overhang (m) a hand's hook grasp needs: its curled fingers take about 4 cm of the case's edge
HOOK_OVERHANG = 0.05
#: where the hook grasp puts the tcp: this far inside the case's outer edge and above its
#: centre plane (m), so that the open fingers lie flat over the edge and curl round and under it
HOOK_INSET, HOOK_RISE = 0.005, 0.005
#: how far the hooked case is raised (m): it hangs a little below level from the fingertips
HOOK_LIFT = 0.20


def push_to_edge_hook_phases(ex: Expert, obj: str, surface_z: float, noun: str = "plate") -> list:
    """Push a plate over its support's edge (as :func:`push_to_edge_side_grasp_phases`, kept
    going until it overhangs by :data:`HOOK_OVERHANG`), then hook it: the hand palm down, its
    fingers pointing out over the overhang's edge, curls them round the edge and under the plate
    (the palm and the proximal phalanges above it, the fingertips below) and lifts it.

    A power-synergy hand (the Shadow hand: the four fingers curl, the thumb closes under the
    palm) has no two-sided pinch for a 1.5 cm edge, but its curling fingers make a hook."""
    t = ex.task
    pr = ex.profile
    s = t.edge_side
    phases = push_to_edge_side_grasp_phases(ex, obj, surface_z, overhang=HOOK_OVERHANG, noun=noun)
    labels = [ph.label for ph in phases]
    k_push, k_retreat = labels.index("push_to_edge"), labels.index("retreat")
    R_push = phases[k_push].rot

    def push_on(e: Expert) -> np.ndarray:
        # the recipe's push is bounded in time; on a slow arm it may stop short: go on
        start = e.memory.setdefault("push_on_start", e.tcp_pos.copy())
        need = max(HOOK_OVERHANG - plate_overhang(e, obj), 0.0)
        return np.array([start[0], e.tcp_pos[1] + s * min(need + 0.002, PUSH_STEP), start[2]])

    more = MoveTo(
        "push_to_edge",
        push_on,
        R_push,
        grip=phases[k_push].grip,
        speed=PUSH_STEP,
        tol=0.0005,  # ends on the overhang (or the step bound), not on reaching a moving target
        track=True,
        max_steps=60,
        until=lambda e: plate_overhang(e, obj) >= HOOK_OVERHANG - 0.002,
        description=f"keep sliding the {noun} until it overhangs by the hook's width",
    )
    R = down_mat(math.atan2(s, 0.0))  # fingers (tcp x) pointing out over the edge

    def hook_pos(e: Expert) -> np.ndarray:
        p = e.obj_pos(obj)
        edge_y = t.stand_edge_y() + s * plate_overhang(e, obj)
        centre_z = surface_z + float(t.half_size[2])
        return np.array([p[0], edge_y - s * HOOK_INSET, centre_z + HOOK_RISE])

    hook = [
        MoveTo(
            "approach",
            lambda e: hook_pos(e) + np.array([0.0, 0.0, 0.08]),
            R,
            grip=pr.open_cmd,
            free=True,
            tol=0.006,
            max_steps=80,
            description=f"move the open hand above the {noun}'s overhang, fingers pointing out over its edge",
        ),
        MoveTo(
            "descend",
            hook_pos,
            R,
            grip=pr.open_cmd,
            speed=0.01,
            tol=0.003,
            settle=2,
            max_steps=80,
            role="reach",
            description="lower the palm onto the overhang, the fingers reaching past its edge",
        ),
        Call("remember_grasp", lambda e: e.memory.__setitem__("grasp_tcp", e.tcp_pos)),
        Actuate("grasp", pr.close_cmd, description=f"curl the fingers round the edge and under the {noun}"),
        *lift_hold_phases(
            lambda e: e.memory["grasp_tcp"] + np.array([0.0, 0.0, HOOK_LIFT]),
            R,
            pr.close_cmd,
            pr.lift_speed,
            lift_description=f"lift the hooked {noun}",
            hold_description=f"hold the {noun} still",
        ),
    ]
    return [*phases[: k_push + 1], more, *phases[k_push + 1 : k_retreat + 1], *hook]


@register_strategy(
    "FlatCase",
    "push_to_edge_hand",
    ("dexterous",),
    "push the case over the stand's edge, then take the overhang the hand's way: a fingertip pinch "
    "from the side (thumb against the fingertips) or a hook of the curled fingers round the edge "
    "(thumb under the palm)",
)
def flatcase_push_hand(ex: Expert):
    # a hand whose thumb opposes the fingertips (opposition along tcp x: the Inspire hand)
    # pinches the overhang from the side like a jaw; one whose thumb closes under the palm
    # (opposition along tcp y: the Shadow hand's power synergy) has no such pinch for a 1.5 cm
    # edge (0/20 on every arm) and hooks its curled fingers round the edge instead
    if ex.profile.opposition_axis == "x":
        return push_to_edge_side_grasp_phases(ex, "case", ex.task.stand_top_z, noun="case")
    return push_to_edge_hook_phases(ex, "case", ex.task.stand_top_z, noun="case")


@register_strategy(
    "FlatCase",
    "push_to_edge_hook",
    ("dexterous",),
    "push the case over the stand's edge, then hook the curled fingers round the overhang's edge and under it",
    default=False,
)
def flatcase_push_hook(ex: Expert):
    return push_to_edge_hook_phases(ex, "case", ex.task.stand_top_z, noun="case")


@register_strategy(
    "FlatCase",
    "pinch_top",
    FINGERED_TYPES,
    "naive baseline: a top-down pinch across the case's short side (the plate is too thin and too wide)",
    default=False,
)
def flatcase_pinch_top(ex: Expert):
    t = ex.task
    p = ex.obj_pos("case")
    half = np.asarray(t.half_size, dtype=float)
    yaw, _ = closing_yaw_for_box(yaw_of_quat(ex.obj_quat("case")), half, yaw_of_mat(ex.tcp_mat))
    z = max(p[2], t.stand_top_z + ex.profile.reach_depth + 0.002)
    return top_pick_phases(ex, np.array([p[0], p[1], z]), down_mat(yaw), lift=0.14, approach_height=0.08)
