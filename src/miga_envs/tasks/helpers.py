"""Scene helpers every task uses: rotations, fixture and object geoms, model edits for randomization.

- rotations: :func:`yaw_quat`, :func:`quat_mul`, :func:`rot2`, :func:`tilt_angle` /
  :func:`tilt_deg` (a body's z axis against the world vertical);
- building (before compile): :func:`add_static_box` (a fixture), :func:`add_free_body` (a body
  with a free joint, tracked by the task), :func:`add_object_geom` (a geom of a free object),
  :func:`add_free_geom` (both: a one-geom free object);
- model edits (after compile; commit them with :meth:`~miga_envs.tasks.base.Task.commit_model_edits`):
  :func:`set_box`, :func:`set_sphere`, :func:`set_cylinder`, :func:`set_cylinder_size`,
  :func:`set_body_inertia`, :func:`cylinder_inertia`, and :func:`find_geom` to resolve a geom.

Fixtures carry STATIC collision bits, objects DYNAMIC ones (:mod:`miga_envs.collision`); both use
the tasks' stiff contact parameters (:data:`CONTACT_SOLREF`). The task base
(:mod:`miga_envs.tasks.base`) builds on this module, never the other way round.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Protocol

import mujoco
import numpy as np

from miga_envs.collision import DYNAMIC_CONAFFINITY, DYNAMIC_CONTYPE, STATIC_CONAFFINITY, STATIC_CONTYPE

#: contact parameters of the table, the floor and the task objects: stiffer than MuJoCo's
#: defaults (light objects squeezed between a stiff arm and the table would otherwise sink
#: centimetres into it); the timeconst stays above 2 physics timesteps
CONTACT_SOLREF = (0.005, 1.0)
CONTACT_SOLIMP = (0.95, 0.99, 0.001, 0.5, 2.0)
#: contact time constant of thin objects pinched between two fingers: with the stiffer
#: CONTACT_SOLREF (0.005 s, 2.5 physics steps) a 1.5 cm plate squeezed from both sides chatters
#: and can be ejected; MuJoCo's default 0.02 s holds it still
SOFT_SOLREF = (0.02, 1.0)


@dataclass
class FreeObject:
    """A body with a free joint, resolved after compile (see :func:`add_free_body`)."""

    name: str
    body_id: int = -1
    qpos_adr: int = -1
    dof_adr: int = -1
    geom_ids: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    rest_pos: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def bind(self, model: mujoco.MjModel) -> None:
        self.body_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, self.name)
        if self.body_id < 0:
            raise RuntimeError(f"object body {self.name!r} is not in the compiled model")
        jnt = model.body_jntadr[self.body_id]
        if jnt < 0 or model.jnt_type[jnt] != mujoco.mjtJoint.mjJNT_FREE:
            raise RuntimeError(f"object body {self.name!r} has no free joint")
        self.qpos_adr, self.dof_adr = int(model.jnt_qposadr[jnt]), int(model.jnt_dofadr[jnt])
        self.geom_ids = np.flatnonzero(model.geom_bodyid == self.body_id)

    def set_pose(
        self, data: mujoco.MjData, pos: Sequence[float], quat: Sequence[float] = (1, 0, 0, 0)
    ) -> None:
        data.qpos[self.qpos_adr : self.qpos_adr + 3] = pos
        data.qpos[self.qpos_adr + 3 : self.qpos_adr + 7] = np.asarray(quat) / np.linalg.norm(quat)
        data.qvel[self.dof_adr : self.dof_adr + 6] = 0.0

    def pos(self, data: mujoco.MjData) -> np.ndarray:
        return data.qpos[self.qpos_adr : self.qpos_adr + 3].copy()

    def quat(self, data: mujoco.MjData) -> np.ndarray:
        return data.qpos[self.qpos_adr + 3 : self.qpos_adr + 7].copy()


class TracksObjects(Protocol):
    """What the builders need of a task: its free objects by name (every
    :class:`~miga_envs.tasks.base.Task` has them)."""

    objects: dict[str, FreeObject]


#: colour of fixtures (walls, bins, shelves)
FIXTURE_RGBA = (0.62, 0.66, 0.72, 1.0)
#: colour of stands (the low blocks objects lie on)
STAND_RGBA = (0.46, 0.5, 0.56, 1.0)
DEFAULT_FRICTION = (1.0, 0.005, 0.0001)


# --- rotations --------------------------------------------------------------------------------------
def yaw_quat(yaw: float) -> np.ndarray:
    """Quaternion (wxyz) of a turn by ``yaw`` (rad) about the world z axis."""
    return np.array([math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)])


def quat_mul(a: Sequence[float], b: Sequence[float]) -> np.ndarray:
    """Quaternion product ``a * b`` (wxyz)."""
    out = np.zeros(4)
    mujoco.mju_mulQuat(out, np.asarray(a, dtype=float), np.asarray(b, dtype=float))
    return out


def rot2(yaw: float) -> np.ndarray:
    """2-D rotation matrix of ``yaw`` (rad)."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s], [s, c]])


def tilt_angle(quat: Sequence[float]) -> float:
    """Angle (rad) between a body's z axis (orientation ``quat``, wxyz) and the world z axis."""
    _w, x, y, _z = np.asarray(quat, dtype=float) / np.linalg.norm(quat)
    zz = 1.0 - 2.0 * (x * x + y * y)
    return float(math.acos(float(np.clip(zz, -1.0, 1.0))))


def tilt_deg(quat: Sequence[float]) -> float:
    """:func:`tilt_angle` in degrees."""
    return math.degrees(tilt_angle(quat))


# --- building -----------------------------------------------------------------------------------------
def add_static_box(
    parent: mujoco.MjsBody,
    name: str,
    half_size: Sequence[float],
    pos: Sequence[float],
    rgba: Sequence[float] = FIXTURE_RGBA,
    friction: Sequence[float] = DEFAULT_FRICTION,
) -> mujoco.MjsGeom:
    """A fixture box on ``parent`` (STATIC collision bits: touches objects and grippers, never
    other fixtures)."""
    return parent.add_geom(
        name=name,
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=list(half_size),
        pos=list(pos),
        rgba=list(rgba),
        friction=list(friction),
        contype=STATIC_CONTYPE,
        conaffinity=STATIC_CONAFFINITY,
        solref=list(CONTACT_SOLREF),
        solimp=list(CONTACT_SOLIMP),
    )


def add_stand(spec: mujoco.MjSpec, table_top_z: float, center, half_xy, height: float) -> float:
    """The low stand an object lies on: a static block ``height`` tall with a ``half_xy`` top,
    centred at ``center`` (x, y) on the table (body ``stand``, geom ``stand_geom``). Returns the
    height of its top face."""
    top = table_top_z + height
    stand = spec.worldbody.add_body(name="stand", pos=[*center, top - height / 2])
    add_static_box(stand, "stand_geom", (*half_xy, height / 2), (0, 0, 0), STAND_RGBA)
    return top


def add_free_body(
    task: TracksObjects,
    spec: mujoco.MjSpec,
    name: str,
    pos: Sequence[float],
    quat: Sequence[float] | None = None,
) -> mujoco.MjsBody:
    """A body with a free joint (``<name>_joint``), tracked as the task's :class:`FreeObject`
    ``name``; add its geoms with :func:`add_object_geom`."""
    kw = {} if quat is None else {"quat": list(quat)}
    body = spec.worldbody.add_body(name=name, pos=list(pos), **kw)
    body.add_freejoint(name=f"{name}_joint")
    task.objects[name] = FreeObject(name)
    return body


def add_object_geom(
    body: mujoco.MjsBody,
    name: str,
    geom_type: mujoco.mjtGeom,
    size: Sequence[float],
    pos: Sequence[float],
    mass: float,
    rgba: Sequence[float],
    friction: Sequence[float] = DEFAULT_FRICTION,
    solref: Sequence[float] = CONTACT_SOLREF,
) -> mujoco.MjsGeom:
    """A geom of a free object at ``pos`` in its body (DYNAMIC collision bits, ``condim`` 4).

    ``solref``: contact time constant and damping ratio; thin, light objects pinched between two
    fingers need a softer contact than :data:`CONTACT_SOLREF`.
    """
    return body.add_geom(
        name=name,
        type=geom_type,
        size=list(size),
        pos=list(pos),
        mass=mass,
        rgba=list(rgba),
        friction=list(friction),
        contype=DYNAMIC_CONTYPE,
        conaffinity=DYNAMIC_CONAFFINITY,
        condim=4,
        solref=list(solref),
        solimp=list(CONTACT_SOLIMP),
    )


def add_free_geom(
    task: TracksObjects,
    spec: mujoco.MjSpec,
    name: str,
    geom_type: mujoco.mjtGeom,
    size: Sequence[float],
    mass: float,
    pos: Sequence[float],
    rgba: Sequence[float],
    quat: Sequence[float] = (1, 0, 0, 0),
    friction: Sequence[float] = DEFAULT_FRICTION,
    solref: Sequence[float] = CONTACT_SOLREF,
) -> mujoco.MjsBody:
    """A one-geom free object ``name`` (its geom: ``<name>_geom``), tracked by the task."""
    body = add_free_body(task, spec, name, pos, quat)
    add_object_geom(body, f"{name}_geom", geom_type, size, (0, 0, 0), mass, rgba, friction, solref)
    return body


def find_geom(model: mujoco.MjModel, name: str) -> int:
    """Id of geom ``name`` in the compiled model (``RuntimeError`` naming it when absent)."""
    g = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, name)
    if g < 0:
        raise RuntimeError(f"geom {name!r} is not in the compiled model")
    return g


# --- model edits ----------------------------------------------------------------------------------
def set_box_half_size(model: mujoco.MjModel, geom_id: int, half_size: Sequence[float]) -> None:
    """Resize a box geom in the compiled model (size, bounding sphere and box)."""
    hs = np.asarray(half_size, dtype=float)
    model.geom_size[geom_id] = hs
    model.geom_rbound[geom_id] = float(np.linalg.norm(hs))
    model.geom_aabb[geom_id] = np.concatenate([np.zeros(3), hs])


def set_body_mass(model: mujoco.MjModel, body_id: int, mass: float) -> None:
    """Scale a body's mass and inertia to ``mass``."""
    scale = mass / model.body_mass[body_id]
    model.body_mass[body_id] = mass
    model.body_inertia[body_id] *= scale


def box_inertia(mass: float, half_size: Sequence[float]) -> np.ndarray:
    x, y, z = (2 * np.asarray(half_size, dtype=float)) ** 2
    return mass / 12.0 * np.array([y + z, x + z, x + y])


def set_box(model: mujoco.MjModel, obj: FreeObject, half_size: Sequence[float], mass: float) -> None:
    """Resize a one-box object and set its mass and inertia."""
    set_box_half_size(model, int(obj.geom_ids[0]), half_size)
    model.body_mass[obj.body_id] = mass
    model.body_inertia[obj.body_id] = box_inertia(mass, half_size)


def set_sphere(model: mujoco.MjModel, obj: FreeObject, radius: float, mass: float) -> None:
    """Resize a one-sphere object and set its mass and inertia."""
    g = int(obj.geom_ids[0])
    model.geom_size[g] = (radius, 0.0, 0.0)
    model.geom_rbound[g] = radius
    model.geom_aabb[g] = (0.0, 0.0, 0.0, radius, radius, radius)
    model.body_mass[obj.body_id] = mass
    model.body_inertia[obj.body_id] = 0.4 * mass * radius**2


def set_cylinder(
    model: mujoco.MjModel, obj: FreeObject, radius: float, half_length: float, mass: float
) -> None:
    """Resize a one-cylinder object and set its mass and inertia."""
    g = int(obj.geom_ids[0])
    model.geom_size[g] = (radius, half_length, 0.0)
    model.geom_rbound[g] = math.hypot(radius, half_length)
    model.geom_aabb[g] = (0.0, 0.0, 0.0, radius, radius, half_length)
    model.body_mass[obj.body_id] = mass
    i_axis = 0.5 * mass * radius**2
    i_cross = mass * (3 * radius**2 + (2 * half_length) ** 2) / 12.0
    model.body_inertia[obj.body_id] = (i_cross, i_cross, i_axis)


def set_cylinder_size(model: mujoco.MjModel, geom_id: int, radius: float, half_height: float) -> None:
    """Resize a cylinder geom in the compiled model (size, bounding sphere and box)."""
    model.geom_size[geom_id, :2] = (radius, half_height)
    model.geom_rbound[geom_id] = math.hypot(radius, half_height)
    model.geom_aabb[geom_id] = (0.0, 0.0, 0.0, radius, radius, half_height)


def cylinder_inertia(mass: float, radius: float, half_height: float) -> np.ndarray:
    """Principal inertia (about its centre) of a solid cylinder along z."""
    h = 2 * half_height
    ixx = mass * (3 * radius**2 + h**2) / 12.0
    return np.array([ixx, ixx, 0.5 * mass * radius**2])


def set_body_inertia(
    model: mujoco.MjModel, body_id: int, parts: Sequence[tuple[float, Sequence[float], np.ndarray]]
) -> None:
    """Mass, centre of mass and principal inertia of a rigid body made of axis-aligned parts.

    ``parts``: ``(mass, centre in the body frame, diagonal inertia about the part's centre)``.
    """
    masses = np.array([p[0] for p in parts], dtype=float)
    centres = np.array([p[1] for p in parts], dtype=float)
    total = float(masses.sum())
    com = (masses[:, None] * centres).sum(axis=0) / total
    tensor = np.zeros((3, 3))
    for m, c, diag in parts:
        d = np.asarray(c, float) - com
        tensor += np.diag(diag) + m * (np.dot(d, d) * np.eye(3) - np.outer(d, d))
    evals, evecs = np.linalg.eigh(tensor)
    if np.linalg.det(evecs) < 0:
        evecs[:, 0] = -evecs[:, 0]
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, evecs.flatten())
    model.body_mass[body_id] = total
    model.body_ipos[body_id] = com
    model.body_inertia[body_id] = np.maximum(evals, 1e-9)
    model.body_iquat[body_id] = quat
