"""Soft grippers: a two-finger PneuNet-style gripper made of spring-hinge chains."""

from __future__ import annotations

import mujoco
import numpy as np

from miga_envs.grippers.base import PROVISIONAL_GRASP, GraspParams, Gripper, PushConfig

_SEGMENTS = 5


class Soft2F(Gripper):
    """Two compliant fingers (5 spring hinges each) bent by one pressure line.

    ``ctrl`` is the normalized pressure set point: 0 (command -1, vented) .. 1 (+1, full
    pressure), linear in the command; the chamber pressure follows it with a 0.15 s lag.

    State: ``[opening, contact]``: the opening is 1 minus the mean bend over the free bend at
    full pressure; contact is how much the fingers are held back from the bend
    the current pressure would give in free air (0 free, 1 fully blocked), the reading a bend
    sensor next to a pressure sensor gives.
    """

    name = "soft_2f"
    actuation_time = 0.6
    grasp = GraspParams(
        lift_speed=0.005,
        aperture_half_gaps=(0.050, 0.042, 0.034, 0.027, 0.020, 0.014, 0.008, 0.003, -0.002, -0.005, -0.008),
        tip_reach=0.021,
        body_gap=0.080,
        pad_up=0.012,
        finger_half_width=0.011,
        grip_stiffness=PROVISIONAL_GRASP.grip_stiffness,
        gentle_force=8.0,
        push=PushConfig(yaw=0.0, grip=-1.0, lead=0.063, tip=0.021, dip=None, body_gap=0.080),
        power_offset=(0.0, 0.0),
    )

    @property
    def dof(self) -> int:
        return 1

    def build_spec(self) -> mujoco.MjSpec:
        return self._load("soft_2f.xml")

    def contact_geom_names(self):
        return tuple(f"{side}_seg{i}" for side in ("right", "left") for i in range(_SEGMENTS))

    def format_action(self, command: float) -> np.ndarray:
        return np.array([(float(np.clip(command, -1.0, 1.0)) + 1.0) / 2.0])

    def _bind_extra(self, model: mujoco.MjModel) -> None:
        jids = [
            self._id(mujoco.mjtObj.mjOBJ_JOINT, f"{s}_j{i}")
            for s in ("right", "left")
            for i in range(_SEGMENTS)
        ]
        self._qadr = model.jnt_qposadr[jids]
        act = self.actuator_ids[0]
        self._act_adr = int(model.actuator_actadr[act])  # the chamber pressure (filter state)
        # free bend per hinge at pressure p: p * gain / stiffness
        gain = model.actuator_gainprm[act, 0] * model.actuator_gear[act, 0]
        self._bend_full = float(gain / model.jnt_stiffness[jids[0]])

    def state(self, data: mujoco.MjData) -> np.ndarray:
        bend = float(np.mean(data.qpos[self._qadr]))
        p = float(data.act[self._act_adr]) if self._act_adr >= 0 else float(data.ctrl[self.actuator_ids[0]])
        opening = float(np.clip(1.0 - bend / self._bend_full, 0.0, 1.0))
        free = p * self._bend_full
        contact = float(np.clip(1.0 - bend / free, 0.0, 1.0)) if p > 0.05 else 0.0
        return np.array([opening, contact], dtype=np.float32)
