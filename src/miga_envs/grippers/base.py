"""The gripper contract: every gripper instance is one :class:`Gripper` subclass.

A gripper builds its own ``mujoco.MjSpec`` (one root body named ``base`` whose +z axis points
out of the arm's flange, a site ``tcp`` at the tool centre point), is attached at the arm's
flange site with ``MjSpec`` attachment under a name prefix, and then binds to the compiled model
to resolve its ids. The env only talks to a gripper through this class.

Conventions shared by every gripper (docs/grippers.md has the per-gripper details):

- ``tcp`` site: its +z axis is the approach direction (the base +z axis), its origin the point
  that goes to the grasp point: the centre of the object between the fingers for finger grippers,
  the cup face for suction cups. For two-finger grippers its +x axis is the closing direction.
- collision bits from :mod:`miga_envs.collision`: gripper links use contype ``DYNAMIC`` and
  conaffinity ``STATIC`` (:data:`GRIPPER_CONTYPE`, :data:`GRIPPER_CONAFFINITY`): they touch the
  table, every free object (whose conaffinity has the ``DYNAMIC`` bit) and suction pads, but never
  another gripper link, so closed fingers cannot jam on themselves. Suction pads use ``PAD`` bits;
  purely visual geoms use ``VISUAL`` bits.
- the scene must be compiled without ``fusestatic`` (the joint-less ``base`` body must survive).

A subclass that sets its own ``name`` registers itself under it (:mod:`miga_envs.grippers.registry`).
"""

from __future__ import annotations

import abc
import dataclasses
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

import mujoco
import numpy as np

from miga_envs.collision import (
    DYNAMIC_CONAFFINITY,
    DYNAMIC_CONTYPE,
    PAD_CONAFFINITY,
    PAD_CONTYPE,
    STATIC_CONTYPE,
    VISUAL_CONAFFINITY,
    VISUAL_CONTYPE,
)
from miga_envs.grippers import registry
from miga_taxonomy import GripperInstance, default_taxonomy

#: where the gripper MJCF files live
ASSET_DIR = Path(__file__).resolve().parents[1] / "assets" / "grippers"

#: collision bits of gripper links (see the module docstring)
GRIPPER_CONTYPE, GRIPPER_CONAFFINITY = DYNAMIC_CONTYPE, STATIC_CONTYPE
#: every (contype, conaffinity) a gripper geom may carry
ALLOWED_COLLISION_BITS = frozenset(
    {
        (GRIPPER_CONTYPE, GRIPPER_CONAFFINITY),
        (DYNAMIC_CONTYPE, DYNAMIC_CONAFFINITY),
        (PAD_CONTYPE, PAD_CONAFFINITY),
        (VISUAL_CONTYPE, VISUAL_CONAFFINITY),
    }
)


class GripperError(ValueError):
    """A gripper model that does not fit the contract (bad spec, failed bind)."""


@dataclass(frozen=True)
class PushConfig:
    """How the closed gripper pushes an object along a narrow channel (a slot between walls)."""

    #: yaw (rad) of the closing axis relative to the channel axis
    yaw: float
    #: gripper command while pushing
    grip: float
    #: m from the tcp to the pushing face, along the channel
    lead: float
    #: m the lowest point lies past the tcp
    tip: float
    #: how far below the walls' top the tips may go before a wide part meets them (None: no limit)
    dip: float | None
    #: m from the tcp back to the wide housing / palm / manifold
    body_gap: float


@dataclass(frozen=True)
class GraspParams:
    """Gripper geometry and grasp parameters the scripted experts read (through
    :class:`miga_envs.experts.primitives.GripperProfile`). Lengths in metres in the tcp frame
    (z: approach axis, x: closing axis).

    ``None`` means "not known for this gripper": an expert that needs it raises
    :class:`GripperError` naming the gripper and the value (there is no fallback).
    """

    #: lift speed (m per control step) a grasp of this gripper holds through
    lift_speed: float | None = None
    #: free-air half gap between the opposing contact surfaces for gripper commands
    #: -1.0, -0.8, ..., 1.0 (11 values, decreasing); ``()``: no measured table, a pre-shape
    #: command is then the fully open one (-1)
    aperture_half_gaps: tuple[float, ...] | None = None
    #: how far the fingertips reach past the tcp at any point of their closing stroke, beyond
    #: the open tip depth (a parallelogram or curling finger dips lower while it closes)
    tip_reach: float | None = None
    #: tcp to the lowest wide part (housing / manifold) that must stay above a bin's walls
    body_gap: float | None = None
    #: pad extent above the tcp (towards the flange) while the fingers close
    pad_up: float | None = None
    #: half width of a finger along a handle (three fingers: half distance of B and C plus width)
    finger_half_width: float | None = None
    #: total grip force (N) per unit of gripper command past first contact
    grip_stiffness: float | None = None
    #: grip force (N) a force-limited ("gentle") close aims for
    gentle_force: float | None = None
    #: how the closed gripper pushes along a channel
    push: PushConfig | None = None
    #: offset of a hand's power grasp from the object's centre: (along tcp x, up)
    power_offset: tuple[float, float] | None = None
    #: tcp axis ("x" or "y") along which the gripper pinches (the thumb opposes the fingers)
    opposition_axis: str = "x"
    #: push with the open gripper (a flat palm and straight fingers) rather than the closed one
    push_open: bool = False
    #: grippers with one fixed jaw (the other rotates onto it): signed distance (m, along tcp x)
    #: from the tcp to the fixed pad's face; ``None``: both fingers close symmetrically on the tcp
    fixed_pad_offset: float | None = None

    def replace(self, **changes) -> GraspParams:
        """A copy with ``changes`` (for a gripper that shares most values with another)."""
        return dataclasses.replace(self, **changes)


#: how the Franka Hand pushes along a channel (fingers closed, pushing face 16 mm ahead of the tcp)
FRANKA_HAND_PUSH = PushConfig(yaw=0.0, grip=1.0, lead=0.016, tip=0.011, dip=None, body_gap=0.040)

#: finger-grasp values not measured on a gripper's own model: the Franka Hand's pusher and
#: generic finger sizes, what the experts have planned with for such grippers so far (a gripper
#: uses them only by naming them; measure its own and replace them)
PROVISIONAL_GRASP = GraspParams(
    aperture_half_gaps=(),
    tip_reach=0.0,
    body_gap=0.06,
    pad_up=0.015,
    finger_half_width=0.02,
    grip_stiffness=1000.0,
    gentle_force=8.0,
    push=FRANKA_HAND_PUSH,
    power_offset=(0.0, 0.0),
)


class Gripper(abc.ABC):
    """Base class for a gripper instance (a name in the taxonomy).

    A subclass that sets ``name`` in its own class body registers itself under that name when it
    is defined (:data:`miga_envs.grippers.GRIPPERS`, :func:`miga_envs.grippers.make_gripper`); it
    must then implement every abstract method. A subclass without its own ``name`` (an
    intermediate base such as :class:`~miga_envs.grippers.suction.SuctionCup`, or a variant of a
    registered gripper, which the env takes as a ``Gripper`` object) does not register.
    """

    #: instance name in the taxonomy, e.g. ``"franka_hand"`` (set: the class registers under it)
    name: str = ""
    #: where the tcp goes for a grasp: ``"center"`` of the object, or its ``"top"`` face (suction)
    grasp_target: str = "center"
    #: extra offset (m, world up) of the tcp from :attr:`grasp_target` for a top-down grasp
    grasp_z_offset: float = 0.0
    #: seconds a full close (or a seal) takes after the command switches; what an expert waits
    actuation_time: float = 0.5
    #: geometry and grasp parameters the scripted experts read (see :class:`GraspParams`); a
    #: subclass sets its own (values it does not know stay ``None``)
    grasp: ClassVar[GraspParams] = GraspParams()
    #: wrist camera position and look-at target in the base frame (``None``: placed from the
    #: gripper's geometry, see :func:`miga_envs.scene.wrist_camera_placement`)
    wrist_camera_pos: ClassVar[tuple[float, float, float] | None] = None
    wrist_camera_target: ClassVar[tuple[float, float, float] | None] = None

    def __init__(self) -> None:
        self.prefix = ""
        self.model: mujoco.MjModel | None = None
        self.actuator_ids: np.ndarray = np.zeros(0, dtype=int)
        self.contact_geom_ids: np.ndarray = np.zeros(0, dtype=int)
        self.tcp_site_id = -1
        self.base_body_id = -1
        self.body_ids: np.ndarray = np.zeros(0, dtype=int)
        self.geom_ids: np.ndarray = np.zeros(0, dtype=int)

    def __init_subclass__(cls, **kwargs) -> None:
        super().__init_subclass__(**kwargs)
        if "name" not in vars(cls):
            return  # an intermediate base or a variant: not a gripper instance of its own
        name = vars(cls)["name"]
        where = registry.class_path(cls)
        if not isinstance(name, str) or not name:
            raise GripperError(f"{where}: `name` must be a non-empty instance name, got {name!r}")
        missing = _abstract_methods(cls)
        if missing:
            raise GripperError(
                f"{where} sets name {name!r} but does not implement {', '.join(missing)}: a named "
                f"gripper must be complete (an intermediate base sets no `name`)"
            )
        registry.add(cls, name)

    def __repr__(self) -> str:
        return f"{type(self).__name__}(name={self.name!r}, type={self.type!r}, dof={self.dof})"

    # --- identity ------------------------------------------------------------------------------
    @property
    def instance(self) -> GripperInstance:
        return default_taxonomy().instance(self.name)

    @property
    def type(self) -> str:
        return self.instance.type

    @property
    def descriptor(self) -> tuple[float, ...]:
        return self.instance.descriptor()

    @property
    @abc.abstractmethod
    def dof(self) -> int:
        """Number of actuators the gripper drives (the length of :meth:`format_action`)."""

    # --- model building ------------------------------------------------------------------------
    @abc.abstractmethod
    def build_spec(self) -> mujoco.MjSpec:
        """A fresh spec with a root body ``base`` (mount frame) and a site ``tcp``."""

    @abc.abstractmethod
    def contact_geom_names(self) -> Sequence[str]:
        """Unprefixed names of the geoms that touch a grasped object (pads, fingertips, cup)."""

    def bind(self, model: mujoco.MjModel, prefix: str) -> None:
        """Resolve ids in the compiled scene; ``prefix`` is the attachment prefix."""
        self.prefix, self.model = prefix, model
        self.base_body_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, prefix + "base")
        if self.base_body_id < 0:
            raise GripperError(
                f"gripper {self.name!r}: no body {prefix + 'base'!r} in the model; attach "
                f"build_spec() with prefix {prefix!r} and compile without fusestatic"
            )
        names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, i) or "" for i in range(model.nu)]
        self.actuator_ids = np.array([i for i, n in enumerate(names) if n.startswith(prefix)], dtype=int)
        if len(self.actuator_ids) != self.dof:
            raise GripperError(
                f"gripper {self.name!r}: found {len(self.actuator_ids)} actuators named {prefix!r}*, "
                f"expected {self.dof} (is another model element using the same prefix?)"
            )
        self.contact_geom_ids = np.array(
            [self._id(mujoco.mjtObj.mjOBJ_GEOM, n) for n in self.contact_geom_names()]
        )
        self.tcp_site_id = self._id(mujoco.mjtObj.mjOBJ_SITE, "tcp")
        # every body in the subtree of base (the gripper's own bodies)
        inside = np.zeros(model.nbody, dtype=bool)
        for b in range(model.nbody):
            p = b
            while p > 0 and p != self.base_body_id:
                p = model.body_parentid[p]
            inside[b] = p == self.base_body_id
        self.body_ids = np.flatnonzero(inside)
        self.geom_ids = np.flatnonzero(inside[model.geom_bodyid])
        self._contact_mask = np.zeros(model.ngeom, dtype=bool)
        self._contact_mask[self.contact_geom_ids] = True
        self._gripper_geom_mask = np.zeros(model.ngeom, dtype=bool)
        self._gripper_geom_mask[self.geom_ids] = True
        self._bind_extra(model)

    def _bind_extra(self, model: mujoco.MjModel) -> None:
        """Hook for subclasses: resolve further ids after :meth:`bind`."""
        return None

    # --- control and sensing -------------------------------------------------------------------
    @abc.abstractmethod
    def format_action(self, command: float) -> np.ndarray:
        """Map the gripper command in [-1, 1] (-1 open / release, +1 close / suction on) to
        ``ctrl`` values for :attr:`actuator_ids`, shape ``(dof,)``."""

    @abc.abstractmethod
    def state(self, data: mujoco.MjData) -> np.ndarray:
        """The 2-D gripper state that ends ``agent_pos``: float32 ``(2,)``."""

    def is_grasping(self, data: mujoco.MjData, body_id: int) -> bool:
        """Whether the gripper holds body ``body_id`` (default: two or more contact geoms touch it)."""
        return len(self.touching_geoms(data, body_id)) >= 2

    # --- helpers -------------------------------------------------------------------------------
    def apply(self, data: mujoco.MjData, command: float) -> None:
        """Write :meth:`format_action` of ``command`` into ``data.ctrl``."""
        data.ctrl[self.actuator_ids] = self.format_action(command)

    def touching_geoms(self, data: mujoco.MjData, body_id: int) -> set[int]:
        """Ids of this gripper's contact geoms that touch a geom of body ``body_id``."""
        m = self.model
        touching: set[int] = set()
        for i in range(data.ncon):
            g1, g2 = int(data.contact.geom1[i]), int(data.contact.geom2[i])
            if data.contact.exclude[i] != 0:  # an inactive (gap) contact does not touch
                continue
            if self._contact_mask[g1] and m.geom_bodyid[g2] == body_id:
                touching.add(g1)
            elif self._contact_mask[g2] and m.geom_bodyid[g1] == body_id:
                touching.add(g2)
        return touching

    def mass(self, model: mujoco.MjModel | None = None) -> float:
        """Total mass of the gripper's bodies in the bound model."""
        model = model or self.model
        return float(model.body_mass[self.body_ids].sum())

    def tcp_pose(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        """World position (3,) and rotation matrix (3, 3) of the tcp site."""
        return data.site_xpos[self.tcp_site_id].copy(), data.site_xmat[self.tcp_site_id].reshape(3, 3).copy()

    def _id(self, objtype: mujoco.mjtObj, name: str) -> int:
        i = mujoco.mj_name2id(self.model, objtype, self.prefix + name)
        if i < 0:
            raise GripperError(f"gripper {self.name!r}: no {objtype.name[6:].lower()} {self.prefix + name!r}")
        return i

    @staticmethod
    def _load(filename: str | os.PathLike) -> mujoco.MjSpec:
        """Load an MJCF file and check its collision bits: a file name in :data:`ASSET_DIR`, or
        the absolute path of a file elsewhere (a user's gripper: ``Path(__file__).with_name(...)``)."""
        spec = mujoco.MjSpec.from_file(str(ASSET_DIR / filename))
        check_collision_bits(spec, str(filename))
        return spec


def _abstract_methods(cls: type) -> list[str]:
    """Abstract methods ``cls`` leaves unimplemented, computed as ``ABCMeta`` does (which only sets
    ``__abstractmethods__`` after ``__init_subclass__`` has run)."""
    names = {n for n, v in vars(cls).items() if getattr(v, "__isabstractmethod__", False)}
    for base in cls.__bases__:
        for n in getattr(base, "__abstractmethods__", ()):
            if getattr(getattr(cls, n, None), "__isabstractmethod__", False):
                names.add(n)
    return sorted(names)


def check_collision_bits(spec: mujoco.MjSpec, source: str = "spec") -> None:
    """Raise :class:`GripperError` when a geom of ``spec`` carries bits outside the conventions."""
    for g in spec.geoms:
        if (g.contype, g.conaffinity) not in ALLOWED_COLLISION_BITS:
            raise GripperError(
                f"{source}: geom {g.name or '<unnamed>'!r} has contype/conaffinity "
                f"{g.contype}/{g.conaffinity}; allowed: {sorted(ALLOWED_COLLISION_BITS)}"
            )
