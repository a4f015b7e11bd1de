"""Grippers of the arms LeRobot drives: the SO-100 / SO-101 jaw and models for the other stock
and add-on grippers of the taxonomy (Koch jaw, OpenArm gripper, SO-101 suction cup and soft
fingers).

The SO-101 jaw is its own model (``so101_jaw.xml``). The others reuse the geometry of a model of
the same type and kind (the SO jaw for the Koch jaw, the Franka Hand's rack-and-pinion for the
OpenArm gripper, the cobot pump's cup for the SO-101 suction cup, the two-finger soft gripper for
the SO-101 soft fingers) with their own mass: the base body's mass is set so that the gripper
weighs what its taxonomy entry says.
"""

from __future__ import annotations

import mujoco

from miga_envs.grippers._servo import ServoGripper
from miga_envs.grippers.base import PROVISIONAL_GRASP, GripperError
from miga_envs.grippers.parallel import FrankaHand
from miga_envs.grippers.soft import Soft2F
from miga_envs.grippers.suction import CobotPump


def set_total_mass(spec: mujoco.MjSpec, mass: float, source: str) -> mujoco.MjSpec:
    """Set the explicit mass of ``spec``'s ``base`` body so that the whole spec weighs ``mass``."""
    model = spec.compile()
    base = spec.body("base")
    base_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "base")
    rest = float(model.body_mass.sum() - model.body_mass[base_id])
    if base is None or mass - rest <= 0:
        raise GripperError(
            f"{source}: cannot reach a mass of {mass} kg (the other bodies weigh {rest:.3f} kg)"
        )
    scale = (mass - rest) / float(model.body_mass[base_id])
    base.mass = mass - rest
    base.inertia = [float(v) * scale for v in base.inertia]
    base.explicitinertial = True
    return spec


class SO101Jaw(ServoGripper):
    """SO-100 / SO-101 stock jaw: a fixed jaw and a servo-driven jaw rotating about a pivot.

    One position servo on the pivot; ``ctrl`` is the pivot angle (rad) measured from the open
    pose the model is authored in: 0 open (command -1), -1.42 closed (+1, a target past the
    pads' contact at -1.25 so the jaw squeezes). The tcp sits 32 mm from the fixed pad's face, 84 mm out
    of the flange: the centre of a 5 cm object with 7 mm to spare on the fixed side (room for the
    expert's approach error; the rotating jaw then pushes the object onto the fixed pad).
    """

    name = "so101_jaw"
    actuation_time = 0.5
    #: finger values provisional (not measured on this model); the fixed pad's face lies 32 mm
    #: on the tcp's -x side (so101_jaw.xml: pad face at x = -0.004, tcp at x = 0.028)
    grasp = PROVISIONAL_GRASP.replace(lift_speed=0.02, fixed_pad_offset=-0.032)
    ctrl_open, ctrl_closed = (0.0,), (-1.42,)
    opening_joints = (("jaw", 0.0, -1.25),)

    def build_spec(self) -> mujoco.MjSpec:
        spec = self._load("so101_jaw.xml")
        return set_total_mass(spec, self.instance.mass_kg, self.name) if self.name != "so101_jaw" else spec

    def contact_geom_names(self):
        return ("fixed_pad", "moving_pad", "fixed_jaw", "jaw_link")


class KochJaw(SO101Jaw):
    """Koch v1.1 jaw: the SO jaw's geometry (the same fixed + rotating jaw design), its own mass."""

    name = "koch_jaw"


class OpenArmGripper(FrankaHand):
    """OpenArm two-finger gripper: the Franka Hand's rack-and-pinion model with its own mass."""

    name = "openarm_gripper"
    #: not the Franka Hand's measured values: provisional ones (not measured on this model)
    grasp = PROVISIONAL_GRASP.replace(lift_speed=0.02)

    def build_spec(self) -> mujoco.MjSpec:
        return set_total_mass(super().build_spec(), self.instance.mass_kg, self.name)


class SO101SuctionCup(CobotPump):
    """SO-101 add-on suction cup: the cobot pump's 32 mm cup model with its own mass."""

    name = "so101_suction_cup"

    def build_spec(self) -> mujoco.MjSpec:
        return set_total_mass(super().build_spec(), self.instance.mass_kg, self.name)


class SO101SoftFingers(Soft2F):
    """SO-101 add-on soft fingers: the two-finger soft gripper model with its own mass."""

    name = "so101_soft_fingers"
    #: not the soft gripper's measured values: provisional ones (not measured on this model)
    grasp = PROVISIONAL_GRASP.replace(lift_speed=0.005)

    def build_spec(self) -> mujoco.MjSpec:
        return set_total_mass(super().build_spec(), self.instance.mass_kg, self.name)
