"""Experts of the ``semantic`` tasks (``UprightCup``, ``ToolHandle``, ``FragileBox``).

- ``UprightCup``: ``side_pinch_body`` (parallel jaw: its fingers are shorter than the rim band,
  so it comes in from the side with the tcp horizontal and closes across the body),
  ``body_wrap_upright`` (three fingers: wrap the body from above, palm high above the rim) and
  ``body_pinch_upright`` (soft: long fingers straddle the cup from above, close on the lower
  body); all lift slowly;
- ``ToolHandle``: ``pinch_handle_near_head`` (fingers across the handle, as close to the heavy
  head as the fingers' width allows) and ``suction_on_handle`` (cup on the handle's top face, its
  rim kept off the head);
- ``FragileBox``: ``soft_full_close`` (a soft gripper closes at full pressure),
  ``force_limited_close`` (rigid fingers close step by step until a light grip force is
  reached, then hold that command) and ``hand_gentle_cage`` (a dexterous hand cages the box and
  curls its synergy by force feedback alone, :class:`HandGentleClose`, to a light grip).

The household tasks' strategies (HotPan, RipeFruit, WetPaintBox, LooseLidJar, PaintBucket,
KitchenKnife) are in :mod:`miga_envs.experts.semantic_household`
(:func:`~miga_envs.experts.base.strategy_modules` loads it after this one).

Naive baselines (``default=False``): ``naive_rim_pinch`` (UprightCup), ``naive_balance_pick``
(ToolHandle: at the centre of mass, where the head meets the handle), ``naive_full_close``
(FragileBox).
"""

from __future__ import annotations

import math

import numpy as np

from miga_envs.experts.base import Actuate, Expert, Hold, MoveTo, Phase, register_strategy
from miga_envs.experts.primitives import (
    command_for_half_gap,
    down_mat,
    side_orientations,
    side_pick_phases,
    tip_reach,
    top_pick_phases,
    yaw_near,
    yaw_of_mat,
)


def _z(ex: Expert, height: float) -> float:
    return ex.table_top_z + height


# --- UprightCup -------------------------------------------------------------------------------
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
        MoveTo(
            "approach",
            above,
            R,
            grip=prof.open_cmd,
            free=True,
            jitter=0.002,
            tol=0.004,
            max_steps=120,
            description="move above the cup, fingers open, clear of the rim",
        ),
        MoveTo(
            "descend",
            grasp,
            R,
            grip=prof.open_cmd,
            speed=0.012,
            tol=0.003,
            settle=2,
            max_steps=80,
            role="reach",
            description="lower the fingers down around the cup's body, straddling the rim",
        ),
        Actuate("grasp_body", prof.close_cmd, description="close on the body, below the rim"),
        MoveTo(
            "lift_upright",
            grasp + np.array([0, 0, 0.15]),
            R,
            grip=prof.close_cmd,
            speed=lift_speed,
            tol=0.005,
            max_steps=120,
            role="lift",
            description="lift slowly, keeping the cup upright",
        ),
        Hold("hold", 14, grip=prof.close_cmd, description="hold the cup still and upright"),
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


# --- ToolHandle -------------------------------------------------------------------------------
def _handle_frame(ex: Expert):
    t = ex.task
    R = ex.obj_mat("tool")
    u = R[:2, 0] / np.linalg.norm(R[:2, 0])  # along the handle, towards the head
    v = np.array([-u[1], u[0]])
    return t, ex.obj_pos("tool"), u, v


@register_strategy(
    "ToolHandle",
    "pinch_handle_near_head",
    ("parallel_jaw", "three_finger"),
    "close the fingers across the handle just short of the heavy head, lift",
)
def tool_pinch(ex: Expert):
    prof = ex.profile
    t, p, u, v = _handle_frame(ex)
    hl = t.handle_half[0]
    s = hl - prof.finger_half_width - 0.012  # from the handle centre towards the head
    xy = p[:2] + s * u
    z = max(p[2] - ex.table_top_z, tip_reach(ex) + 0.004)
    yaw = yaw_near(ex, math.atan2(v[1], v[0]), math.pi)
    R = down_mat(yaw)
    grasp = np.array([xy[0], xy[1], _z(ex, z)])
    above = grasp + np.array([0, 0, 0.10])
    return [
        MoveTo(
            "approach_handle",
            above,
            R,
            grip=prof.open_cmd,
            free=True,
            jitter=0.003,
            tol=0.005,
            max_steps=120,
            description="move above the handle next to the head, closing axis across the handle",
        ),
        MoveTo(
            "descend",
            grasp,
            R,
            grip=prof.open_cmd,
            speed=0.015,
            tol=0.003,
            settle=2,
            max_steps=80,
            role="reach",
            description="lower the fingers beside the handle",
        ),
        Actuate("grasp_handle", prof.close_cmd, description="close across the handle"),
        MoveTo(
            "lift",
            grasp + np.array([0, 0, 0.15]),
            R,
            grip=prof.close_cmd,
            speed=0.012,
            tol=0.005,
            max_steps=80,
            role="lift",
            description="lift the tool by its handle",
        ),
        Hold("hold", 14, grip=prof.close_cmd, description="hold the tool by its handle"),
    ]


@register_strategy(
    "ToolHandle",
    "suction_on_handle",
    ("suction",),
    "seal the cup on the handle's top face near (but off) the head, lift",
)
def tool_suction(ex: Expert):
    prof = ex.profile
    t, p, u, v = _handle_frame(ex)
    hl = t.handle_half[0]
    cup_r = prof.aperture / 2
    s = hl - cup_r - 0.014  # the hanging head tilts the tool towards the cup: keep a margin
    xy = p[:2] + s * u
    z = p[2] - ex.table_top_z + t.handle_half[2] + prof.grasp_z_offset
    yaw = yaw_near(ex, math.atan2(v[1], v[0]), math.pi / 2)
    R = down_mat(yaw)
    grasp = np.array([xy[0], xy[1], _z(ex, z)])
    above = grasp + np.array([0, 0, 0.10])
    return [
        MoveTo(
            "approach_handle",
            above,
            R,
            grip=-1.0,
            free=True,
            jitter=0.003,
            tol=0.005,
            max_steps=120,
            description="move above the handle, the cup's rim clear of the head",
        ),
        MoveTo(
            "descend",
            grasp,
            R,
            grip=-1.0,
            speed=0.012,
            tol=0.002,
            settle=2,
            max_steps=80,
            role="reach",
            description="press the cup onto the handle's top face",
        ),
        Actuate("seal", prof.close_cmd, description="vacuum on"),
        MoveTo(
            "lift",
            grasp + np.array([0, 0, 0.15]),
            R,
            grip=prof.close_cmd,
            speed=0.012,
            tol=0.005,
            max_steps=80,
            role="lift",
            description="lift the tool by its handle",
        ),
        Hold("hold", 14, grip=prof.close_cmd, description="hold the tool by its handle"),
    ]


# --- FragileBox -------------------------------------------------------------------------------
#: grip force (N) that means both sides touch (one finger pushing the box across the table gives ~1 N)
CONTACT_FORCE = 2.0


class ForceLimitedClose(Phase):
    """The gentle grasp of a force-controlled gripper: close slowly from a pre-shape until the
    fingers touch, let the servo settle, read the grip force and correct the command towards
    ``target`` (N), a few times; the final command is kept for the rest of the episode
    (``ex.memory["gentle_cmd"]``). The force is the task's grip-force reading (the gripper's
    contact normal forces on the object)."""

    def __init__(
        self,
        label: str,
        start_cmd: float,
        target: float,
        contact_cmd: float | None = None,
        settle_steps: int = 6,
        corrections: int = 5,
        max_steps: int = 110,
        description: str = "",
    ) -> None:
        super().__init__(label, description, max_steps)
        self.start_cmd, self.target, self.contact_cmd = start_cmd, target, contact_cmd
        self.settle_steps, self.corrections = settle_steps, corrections

    def begin(self, ex: Expert) -> None:
        super().begin(ex)
        self.cmd = self.start_cmd
        self.k = ex.profile.grip_stiffness  # the regulator's gain
        self.mode, self.wait, self.done_corrections = "ramp", 0, 0
        ex.memory["gentle_cmd"] = self.cmd

    def step(self, ex: Expert):
        force = float(ex.task.grip_force(ex.env.model, ex.env.data))
        finished = False
        if self.mode == "ramp":
            if force > CONTACT_FORCE:
                self.mode, self.wait = "settle", 0
            else:
                # fast to just short of where the fingers should touch, then slowly (a few N a step)
                far = self.contact_cmd is not None and self.cmd < self.contact_cmd - 10.0 / self.k
                touching = force > 0.2  # one side pushes the box: close faster until both touch
                self.cmd += 0.012 if far else min(0.012, (8.0 if touching else 4.0) / self.k)
        elif force < 0.5 * CONTACT_FORCE:  # it was one finger bumping the box: keep closing
            self.mode = "ramp"
        else:
            self.wait += 1
            if self.wait >= self.settle_steps:
                err = self.target - force
                if abs(err) < 1.5 or self.done_corrections >= self.corrections:
                    finished = True
                else:
                    self.cmd += float(np.clip(err / self.k, -0.05, 0.05))
                    self.done_corrections += 1
                    self.wait = 0
        self.cmd = float(np.clip(self.cmd, -1.0, 1.0))
        ex.memory["gentle_cmd"] = self.cmd
        a = np.zeros(7, dtype=np.float32)
        a[6] = self.cmd
        return a, finished


class RampGrip(Phase):
    """Arm still, the gripper command ramped linearly from ``start`` to ``end`` over ``steps``
    control steps (a soft gripper inflated gently: no snap on the object)."""

    def __init__(self, label: str, start: float, end: float, steps: int, description: str = "") -> None:
        super().__init__(label, description, max_steps=steps)
        self.start, self.end, self.steps = start, end, int(steps)

    def step(self, ex: Expert):
        a = np.zeros(7, dtype=np.float32)
        a[6] = self.start + (self.end - self.start) * min(1.0, (self.t + 1) / self.steps)
        return a, self.t + 1 >= self.steps


def _fragile_plan(ex: Expert):
    t = ex.task
    prof = ex.profile
    p = ex.obj_pos("fragile")
    half = t.box_half
    yaw_b = math.atan2(ex.obj_mat("fragile")[1, 0], ex.obj_mat("fragile")[0, 0])
    # closing axis across the narrower horizontal side
    yaw, across = (yaw_b, half[0]) if half[0] <= half[1] else (yaw_b + math.pi / 2, half[1])
    yaw = yaw_near(ex, yaw, math.pi)
    z = max(p[2] - ex.table_top_z, tip_reach(ex) + 0.004)
    if prof.gripper_type == "soft":
        z = max(p[2] - ex.table_top_z, prof.tip_depth + 0.002)
    grasp = np.array([p[0], p[1], _z(ex, z)])
    above = grasp + np.array([0, 0, 0.10])
    return down_mat(yaw), grasp, above, across


@register_strategy(
    "FragileBox",
    "soft_full_close",
    ("soft",),
    "close the compliant fingers at full pressure: they cannot squeeze hard enough to crush",
)
def fragile_soft(ex: Expert):
    prof = ex.profile
    R, grasp, above, _ = _fragile_plan(ex)
    return [
        MoveTo(
            "approach",
            above,
            R,
            grip=prof.open_cmd,
            free=True,
            jitter=0.003,
            tol=0.005,
            max_steps=120,
            description="move above the fragile box, fingers vented",
        ),
        MoveTo(
            "descend",
            grasp,
            R,
            grip=prof.open_cmd,
            speed=0.015,
            tol=0.003,
            settle=2,
            max_steps=80,
            role="reach",
            description="lower the fingers around the box",
        ),
        RampGrip(
            "inflate", prof.open_cmd, prof.close_cmd, 10, description="raise the pressure over half a second"
        ),
        Actuate("grasp", prof.close_cmd, description="full pressure: the fingers wrap the box softly"),
        MoveTo(
            "lift",
            grasp + np.array([0, 0, 0.15]),
            R,
            grip=prof.close_cmd,
            speed=prof.lift_speed,
            tol=0.005,
            max_steps=80,
            role="lift",
            description="lift the box",
        ),
        Hold("hold", 14, grip=prof.close_cmd, description="hold the box without squeezing harder"),
    ]


#: lift speed (m per control step) the light grip holds through
GENTLE_LIFT_SPEED = 0.006


@register_strategy(
    "FragileBox",
    "force_limited_close",
    ("parallel_jaw", "three_finger"),
    "close step by step until a light grip force is reached, then hold that command and lift",
)
def fragile_gentle(ex: Expert):
    prof = ex.profile
    R, grasp, above, across = _fragile_plan(ex)
    pre = command_for_half_gap(prof, across + 0.004)

    def held_cmd(e: Expert) -> float:
        return float(e.memory.get("gentle_cmd", prof.close_cmd))

    class _HoldGentle(Hold):
        def step(self, e: Expert):
            self.keep = held_cmd(e)
            return super().step(e)

    class _LiftGentle(MoveTo):
        def step(self, e: Expert):
            self.grip = held_cmd(e)
            return super().step(e)

    return [
        MoveTo(
            "approach",
            above,
            R,
            grip=pre,
            free=True,
            jitter=0.003,
            tol=0.005,
            max_steps=120,
            description="move above the fragile box, fingers pre-shaped just wider than it",
        ),
        MoveTo(
            "descend",
            grasp,
            R,
            grip=pre,
            speed=0.015,
            tol=0.0015,
            settle=3,
            max_steps=80,
            role="reach",
            description="lower the fingers around the box, centred on it",
        ),
        ForceLimitedClose(
            "gentle_close",
            pre,
            prof.gentle_force,  # well under the smallest crush force (35 N)
            contact_cmd=command_for_half_gap(prof, across),
            description="close until a light grip force is reached",
        ),
        _LiftGentle(
            "lift",
            grasp + np.array([0, 0, 0.15]),
            R,
            grip=None,
            speed=GENTLE_LIFT_SPEED,
            tol=0.005,
            max_steps=80,
            role="lift",
            description="lift the box with the light grip",
        ),
        _HoldGentle("hold", 14, description="hold the box with the light grip"),
    ]


class HandGentleClose(Phase):
    """A hand's gentle grasp, by force feedback alone (a hand's synergy has no aperture table
    and no known stiffness): curl the synergy quickly until a finger touches, then in small steps
    until the grip force reaches ``target`` (N); the hand's position servos then keep that
    squeeze. The command reached stays in ``ex.memory["gentle_cmd"]``."""

    def __init__(
        self, label: str, target: float, fast: float = 0.03, slow: float = 0.01, settle_steps: int = 4,
        max_steps: int = 160, description: str = "",
    ) -> None:  # fmt: skip
        super().__init__(label, description, max_steps)
        self.target, self.fast, self.slow, self.settle_steps = target, fast, slow, settle_steps

    def begin(self, ex: Expert) -> None:
        super().begin(ex)
        self.cmd, self.wait = ex.profile.open_cmd, 0
        ex.memory["gentle_cmd"] = self.cmd

    def step(self, ex: Expert):
        force = float(ex.task.grip_force(ex.env.model, ex.env.data))
        finished = False
        if force >= self.target:
            self.wait += 1  # reached: hold the command while the servos settle
            finished = self.wait >= self.settle_steps
        else:
            self.wait = 0
            self.cmd += self.fast if force < 0.2 else self.slow
        self.cmd = float(np.clip(self.cmd, -1.0, 1.0))
        ex.memory["gentle_cmd"] = self.cmd
        a = np.zeros(7, dtype=np.float32)
        a[6] = self.cmd
        return a, finished


def gentle_lift_phases(
    ex: Expert, grasp: np.ndarray, R: np.ndarray, close: Phase, noun: str = "box"
) -> list[Phase]:
    """Close with ``close`` (a phase that leaves ``ex.memory["gentle_cmd"]``), then lift (slowly)
    and hold with that command."""

    def held_cmd(e: Expert) -> float:
        return float(e.memory.get("gentle_cmd", e.profile.close_cmd))

    class _HoldGentle(Hold):
        def step(self, e: Expert):
            self.keep = held_cmd(e)
            return super().step(e)

    class _LiftGentle(MoveTo):
        def step(self, e: Expert):
            self.grip = held_cmd(e)
            return super().step(e)

    return [
        close,
        _LiftGentle(
            "lift",
            grasp + np.array([0, 0, 0.15]),
            R,
            grip=None,
            speed=GENTLE_LIFT_SPEED,
            tol=0.005,
            max_steps=80,
            role="lift",
            description=f"lift the {noun} with the light grip",
        ),
        _HoldGentle("hold", 14, description=f"hold the {noun} with the light grip"),
    ]


#: grip force (N) a hand's gentle cage aims for (fingers and thumb round the box; the palm off it)
HAND_GENTLE_FORCE = 22.0


@register_strategy(
    "FragileBox",
    "hand_gentle_cage",
    ("dexterous",),
    "cage the box in the open hand, curl the fingers by force feedback to a light grip, lift",
)
def fragile_hand(ex: Expert):
    prof = ex.profile
    R, grasp, _, _ = _fragile_plan(ex)
    above = grasp + np.array([0, 0, 0.10])
    return [
        MoveTo(
            "approach",
            above,
            R,
            grip=prof.open_cmd,
            free=True,
            jitter=0.003,
            tol=0.005,
            max_steps=120,
            description="move above the fragile box, hand open",
        ),
        MoveTo(
            "descend",
            grasp,
            R,
            grip=prof.open_cmd,
            speed=0.012,
            tol=0.003,
            settle=3,
            max_steps=80,
            role="reach",
            description="lower the open hand round the box, the palm just clear of its top",
        ),
        *gentle_lift_phases(
            ex,
            grasp,
            R,
            HandGentleClose(
                "gentle_close", HAND_GENTLE_FORCE, description="curl the fingers to a light grip"
            ),
        ),
    ]


# --- naive baselines (default=False): the obvious grasp, which breaks the task's rule ---------------------
def _naive_top(ex: Expert, name: str, pos, yaw: float, lift: float = 0.15):
    return top_pick_phases(ex, pos, down_mat(yaw_near(ex, yaw, math.pi)), lift)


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


@register_strategy(
    "ToolHandle",
    "naive_balance_pick",
    ("parallel_jaw", "three_finger", "suction"),
    "baseline: pick the tool at its balance point (the centre of mass, where the head meets the handle)",
    default=False,
)
def tool_naive(ex: Expert):
    t, p, _, v = _handle_frame(ex)
    com = ex.env.data.xipos[t.objects["tool"].body_id]
    if ex.profile.is_suction:
        z = p[2] + t.handle_half[2] + ex.profile.grasp_z_offset
    else:
        z = max(p[2], ex.table_top_z + tip_reach(ex) + 0.004)
    return _naive_top(ex, "tool", np.array([com[0], com[1], z]), math.atan2(v[1], v[0]))


@register_strategy(
    "FragileBox",
    "naive_full_close",
    ("parallel_jaw", "three_finger"),
    "baseline: an ordinary top pinch at full grip force",
    default=False,
)
def fragile_naive(ex: Expert):
    R, grasp, _, _ = _fragile_plan(ex)
    return _naive_top(ex, "fragile", grasp, math.atan2(R[1, 0], R[0, 0]))
