"""The arm (platform) contract and Denavit-Hartenberg helpers.

An :class:`Arm` builds a fresh ``mujoco.MjSpec`` whose root body is ``base`` (mounted by the scene),
with one hinge joint and one position servo per arm joint and a site ``flange`` at the tool flange
(``+z`` out of the flange), where any gripper attaches. Arm geoms are visual only (collision bits
from :mod:`miga_envs.collision`); the gripper is what touches the world.
"""

from __future__ import annotations

import abc
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

FLANGE_SITE = "flange"


@dataclass(frozen=True)
class DHRow:
    """One row of a Denavit-Hartenberg table (metres, radians)."""

    a: float
    d: float
    alpha: float
    offset: float = 0.0


def _rot_x(t: float) -> np.ndarray:
    c, s = np.cos(t), np.sin(t)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _rot_z(t: float) -> np.ndarray:
    c, s = np.cos(t), np.sin(t)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def _homog(R: np.ndarray, p: Sequence[float]) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, p
    return T


def dh_forward(rows: Sequence[DHRow], q: Sequence[float], convention: str) -> np.ndarray:
    """Flange pose (4x4) in the DH base frame.

    ``convention="standard"``: ``T_i = Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i)`` (UR).
    ``convention="modified"`` (Craig): ``T_i = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(q_i) Tz(d_i)``, where a
    row holds ``(a_{i-1}, d_i, alpha_{i-1})`` (Franka, UFACTORY). A trailing row beyond the joints
    is a fixed flange transform (its ``q`` is 0).
    """
    T = np.eye(4)
    qs = list(q) + [0.0] * (len(rows) - len(q))
    for row, qi in zip(rows, qs, strict=True):
        th = qi + row.offset
        if convention == "standard":
            T = (
                T
                @ _homog(_rot_z(th), (0, 0, 0))
                @ _homog(np.eye(3), (row.a, 0, row.d))
                @ _homog(_rot_x(row.alpha), (0, 0, 0))
            )
        elif convention == "modified":
            T = T @ _homog(_rot_x(row.alpha), (row.a, 0, 0)) @ _homog(_rot_z(th), (0, 0, row.d))
        else:
            raise ValueError(f"unknown DH convention {convention!r}; valid: 'standard', 'modified'")
    return T


class Arm(abc.ABC):
    """A platform arm: its spec, joint names, servo names, limits and home posture."""

    #: platform name in the taxonomy, e.g. ``"franka_panda"``
    name: str = ""
    #: unprefixed hinge joint names, base to flange
    joint_names: tuple[str, ...] = ()
    #: a nominal posture with the flange pointing down over the table (the env refines it per
    #: gripper with IK so every gripper starts with its tcp at the task's home point)
    nominal_home: tuple[float, ...] = ()
    #: DH table and convention of the manufacturer's published kinematics (used by the tests to
    #: check the MJCF against the published values); ``dh_base`` maps the DH base frame into the
    #: arm's ``base`` body frame.
    dh_rows: tuple[DHRow, ...] = ()
    dh_convention: str = "modified"
    dh_base: tuple[tuple[float, ...], ...] = ((1, 0, 0, 0), (0, 1, 0, 0), (0, 0, 1, 0), (0, 0, 0, 1))
    #: published joint velocity limits (rad/s); the controller bounds each step by them
    max_joint_velocity: tuple[float, ...] = ()
    #: where the kinematic parameters come from (documentation)
    source: str = ""
    #: the LeRobot robot type that drives this arm (``""``: none); its ``<motor>.pos`` names are
    #: the joint-position action / state layout (:attr:`joint_pos_names`)
    lerobot_robot: str = ""
    #: where the ``base`` body sits relative to the scene's robot base point (metres, world axes)
    mount_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    #: highest home tcp point above the table (``None``: the task's own home height) for a tool
    #: whose tcp is at most :attr:`home_tool_length` out of the flange; a longer tool homes lower
    #: by the excess length (the flange stays where the arm can still point the tool down)
    max_home_height: float | None = None
    home_tool_length: float = 0.0
    #: heaviest gripper (kg) the arm carries: its published payload for the small servo arms;
    #: ``None``: every gripper model (the full-size arms; the scene compensates the gripper's
    #: gravity like the real controllers' payload compensation)
    max_gripper_mass_kg: float | None = None
    #: a small arm mounted on the table near the workspace: a task supports it only by listing it
    #: in ``Task.tabletop_platforms`` (its reach is checked per task)
    tabletop: bool = False

    def __init__(self) -> None:
        self.prefix = ""
        self.model: mujoco.MjModel | None = None
        self.joint_ids = np.zeros(0, dtype=int)
        self.qpos_adr = np.zeros(0, dtype=int)
        self.dof_adr = np.zeros(0, dtype=int)
        self.actuator_ids = np.zeros(0, dtype=int)
        self.joint_range = np.zeros((0, 2))
        self.flange_site_id = -1
        self.base_body_id = -1

    @property
    def dof(self) -> int:
        return len(self.joint_names)

    @property
    def joint_pos_names(self) -> tuple[str, ...]:
        """The joint-position layout: ``<joint>.pos`` per arm joint, then ``gripper.pos`` (the
        feature names of LeRobot's robot class where the arm has one)."""
        return (*(f"{j}.pos" for j in self.joint_names), "gripper.pos")

    @abc.abstractmethod
    def build_spec(self) -> mujoco.MjSpec:
        """A fresh spec with root body ``base``, the joints, one position servo per joint named
        like its joint, and the ``flange`` site."""

    def bind(self, model: mujoco.MjModel, prefix: str) -> None:
        """Resolve ids in the compiled scene; ``prefix`` is the attachment prefix."""
        self.prefix, self.model = prefix, model
        jid = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, prefix + n) for n in self.joint_names]
        aid = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, prefix + n) for n in self.joint_names]
        if min(jid) < 0 or min(aid) < 0:
            raise RuntimeError(f"arm {self.name!r}: joints/actuators not found under prefix {prefix!r}")
        self.joint_ids = np.array(jid, dtype=int)
        self.actuator_ids = np.array(aid, dtype=int)
        self.qpos_adr = model.jnt_qposadr[self.joint_ids].copy()
        self.dof_adr = model.jnt_dofadr[self.joint_ids].copy()
        self.joint_range = model.jnt_range[self.joint_ids].copy()
        self.flange_site_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, prefix + FLANGE_SITE)
        self.base_body_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, prefix + "base")

    def dh_flange_pose(self, q: Sequence[float]) -> np.ndarray:
        """Flange pose (4x4) in the arm's ``base`` body frame from the published DH table."""
        return np.asarray(self.dh_base, dtype=float) @ dh_forward(self.dh_rows, q, self.dh_convention)


class MjcfArm(Arm):
    """An arm written as an MJCF file in ``miga_envs/assets/robots``."""

    xml_file: str = ""

    def build_spec(self) -> mujoco.MjSpec:
        from importlib import resources

        path = resources.files("miga_envs") / "assets" / "robots" / self.xml_file
        return mujoco.MjSpec.from_file(str(path))
