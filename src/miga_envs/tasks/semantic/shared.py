"""What several ``semantic`` tasks share: scene parts, constants and expert phase recipes."""

from __future__ import annotations

import math

import mujoco
import numpy as np

from miga_envs.experts.base import Expert, Hold, MoveTo, Phase
from miga_envs.experts.primitives import (
    approach_descend_phases,
    down_mat,
    lift_hold_phases,
    side_orientations,
    side_pick_phases,
    top_pick_phases,
    yaw_near,
)

BOX = mujoco.mjtGeom.mjGEOM_BOX
CYLINDER = mujoco.mjtGeom.mjGEOM_CYLINDER
#: contact time constant and damping of a flat-faced part pinched between two stiff pads (the
#: WetPaintBox box, the knife's handle): with the tasks' stiffer CONTACT_SOLREF it chatters and its
#: contacts drop out for a control step now and then
PINCHED_SOLREF = (0.01, 1.0)
SPHERE = mujoco.mjtGeom.mjGEOM_SPHERE


def _z(ex: Expert, height: float) -> float:
    return ex.table_top_z + height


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


#: lift speed (m per control step) the light grip holds through
GENTLE_LIFT_SPEED = 0.006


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


def _naive_top(ex: Expert, name: str, pos, yaw: float, lift: float = 0.15):
    return top_pick_phases(ex, pos, down_mat(yaw_near(ex, yaw, math.pi)), lift)


def _approach_descend(
    ex: Expert, grasp: np.ndarray, R: np.ndarray, grip: float, what: str, speed: float = 0.012
):
    return approach_descend_phases(
        grasp + np.array([0, 0, 0.10]),
        grasp,
        R,
        grip,
        approach_description=f"move above the {what}",
        descend_description=f"lower the gripper onto the {what}",
        descend_speed=speed,
    )


def _lift_hold(grasp: np.ndarray, R: np.ndarray, grip: float, speed: float, noun: str) -> list[Phase]:
    return lift_hold_phases(
        grasp + np.array([0, 0, 0.15]),
        R,
        grip,
        speed,
        lift_description=f"lift the {noun}",
        hold_description=f"hold the {noun} still",
    )


#: suction cup pressed this far past the vertical face it seals on (m)
SIDE_SEAL_PRESS = 0.006
#: how far (m) in front of the face the cup turns horizontal before moving in
SIDE_SEAL_STANDOFF = 0.05


def _toward_centre_line(ex: Expert, obj: str) -> np.ndarray:
    """Horizontal approach direction from the table's centre line (y = 0) towards the object."""
    return np.array([0.0, 1.0 if ex.obj_pos(obj)[1] >= 0 else -1.0])


def side_seal_phases(
    ex: Expert, centre, normal, face_dist: float, z: float, noun: str, lift: float = 0.15
) -> list[Phase]:
    """Seal a suction cup, tcp horizontal, on a vertical face: the face's outward ``normal`` (xy),
    ``face_dist`` from the object's ``centre`` (xy) along it, at height ``z`` above the table;
    vacuum on while pressing on, wait for the seal, lift."""
    prof = ex.profile
    n = np.asarray(normal, dtype=float)[:2]
    n = n / np.linalg.norm(n)
    approach = -n
    R, R_down = side_orientations(ex, approach)
    z = max(z, max(prof.half_y, 0.02) + 0.003)  # the cup's lowest point clear of the table
    xy = np.asarray(centre, dtype=float)[:2] + n * face_dist + approach * SIDE_SEAL_PRESS
    grasp = np.array([xy[0], xy[1], ex.table_top_z + z])
    # a short stand-off: from 7 cm the UR5's wrist stalls on the way in for some placements
    standoff = grasp - np.r_[approach * SIDE_SEAL_STANDOFF, 0.0]
    return side_pick_phases(
        ex,
        R,
        R_down,
        grasp,
        standoff,
        standoff + np.array([0, 0, 0.08]),
        grasp + np.array([0, 0, lift]),
        open_cmd=-1.0,
        insert_cmd=prof.close_cmd,
        close_cmd=prof.close_cmd,
        lift_speed=0.010,
        turn_rise=0.04,
        turn_max_steps=140,
        insert_speed=0.004,
        insert_tol=0.002,
        insert_settle=3,
        labels={"insert": "press_on_face", "grasp": "seal"},
        descriptions={
            "turn": "turn the wrist so the cup can pitch up towards the side face",
            "orient": f"turn the cup horizontal beside the {noun}",
            "approach_side": f"lower to the {noun}'s side face",
            "insert": f"vacuum on, press the cup onto the {noun}'s side face",
            "grasp": "wait for the seal",
            "lift": f"lift the {noun}",
            "hold": f"hold the {noun} still",
        },
    )
