"""Suction grippers: a vacuum cup driven by MuJoCo's ``adhesion`` actuator.

The cup body carries only the lip pads (``PAD`` collision bits, so they touch free objects and
never the table); the adhesion actuator pulls on every contact of that body, active or within the
pads' 3 mm gap. A separate non-adhesive rim on the base body rests on the table. See
docs/grippers.md.
"""

from __future__ import annotations

import mujoco
import numpy as np

from miga_envs.grippers.base import PROVISIONAL_GRASP, Gripper

LIP_SEGMENTS = 8


class SuctionCup(Gripper):
    """A vacuum cup. ``ctrl`` 1 = vacuum on (command > 0), 0 = vented (command <= 0).

    State: ``[suction, seal]``: whether the vacuum is on (0/1) and the seal fraction, the share of
    the cup's 8 lip pads that sit on (within 3 mm of) an object, 1 for a cup flat on a box top.
    """

    grasp_target = "top"
    grasp_z_offset = -0.002  # press 2 mm into the bellows' compliance so the lip touches
    actuation_time = 0.2
    #: a cup has no fingers: the finger values are what a finger strategy plans with when it
    #: runs on a cup (the cross-strategy experiment)
    grasp = PROVISIONAL_GRASP.replace(lift_speed=0.02)
    asset = ""

    @property
    def dof(self) -> int:
        return 1

    def build_spec(self) -> mujoco.MjSpec:
        return self._load(self.asset)

    def contact_geom_names(self):
        return tuple(f"lip{i}" for i in range(LIP_SEGMENTS))

    def format_action(self, command: float) -> np.ndarray:
        return np.array([1.0 if float(command) > 0.0 else 0.0])

    def _bind_extra(self, model: mujoco.MjModel) -> None:
        self.cup_body_id = self._id(mujoco.mjtObj.mjOBJ_BODY, "cup")
        act = self.actuator_ids[0]
        if (
            model.actuator_trntype[act] != mujoco.mjtTrn.mjTRN_BODY
            or model.actuator_trnid[act, 0] != self.cup_body_id
        ):
            raise ValueError(f"gripper {self.name!r}: the vacuum actuator must act on the cup body")
        self.holding_force = float(model.actuator_gainprm[act, 0])

    def lip_contacts(self, data: mujoco.MjData, body_id: int | None = None) -> set[int]:
        """Lip pads with a contact (active or in the gap) against a non-gripper geom."""
        m, lips = self.model, set()
        for i in range(data.ncon):
            g1, g2 = int(data.contact.geom1[i]), int(data.contact.geom2[i])
            for mine, other in ((g1, g2), (g2, g1)):
                mine_lip = self._contact_mask[mine] and not self._gripper_geom_mask[other]
                if mine_lip and (body_id is None or m.geom_bodyid[other] == body_id):
                    lips.add(mine)
        return lips

    def seal(self, data: mujoco.MjData, body_id: int | None = None) -> float:
        return len(self.lip_contacts(data, body_id)) / LIP_SEGMENTS

    def suction_on(self, data: mujoco.MjData) -> bool:
        return bool(data.ctrl[self.actuator_ids[0]] > 0.5)

    def state(self, data: mujoco.MjData) -> np.ndarray:
        return np.array([float(self.suction_on(data)), self.seal(data)], dtype=np.float32)

    def is_grasping(self, data: mujoco.MjData, body_id: int) -> bool:
        """Vacuum on and at least half of the lip sealed on ``body_id``."""
        return self.suction_on(data) and self.seal(data, body_id) >= 0.5


class UR10SuctionCup(SuctionCup):
    """Single 50 mm vacuum cup (80 N) on an ejector block and a 120 mm stem."""

    name = "ur10_suction_cup"
    asset = "ur10_suction_cup.xml"


class CobotPump(SuctionCup):
    """Compact electric vacuum-pump gripper with a 32 mm cup (40 N)."""

    name = "cobot_pump"
    asset = "cobot_pump.xml"
