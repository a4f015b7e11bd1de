"""The :class:`Task` contract: what a MiGA task adds to the shared scene and how it is judged.

A task is one class. :class:`miga_envs.env.MigaEnv` builds the scene (table, arm, gripper,
cameras, lights), then calls the task's hooks in this order::

    build(spec, layout)          add bodies (objects, fixtures) to the scene spec, before compile
    bind(model, scene)           resolve ids in the compiled model (default: every FreeObject)
    --- per episode ---
    reset(model, data, rng)      place / randomize objects (arm and gripper are already at home)
    (settling: a few zero-action control steps, gripper open)
    on_settled(model, data)      default: record each object's rest pose (for success heights)
    --- per control step ---
    evaluate(model, data)        -> dict with "is_success" plus the parts of the rule
    reward(info)                 default: sparse, 1.0 on success
    environment_state(model, data)  privileged float32 vector (default: pose of every object)

Register a task with :func:`miga_envs.registration.register_task` (a class decorator): it becomes
``miga/<name>-v<version>`` for ``gymnasium.make`` and appears in :func:`miga_envs.list_tasks`.
"""

from __future__ import annotations

import string
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, ClassVar

import mujoco
import numpy as np

from miga_envs.collision import DYNAMIC_CONAFFINITY, DYNAMIC_CONTYPE
from miga_taxonomy import default_taxonomy

if TYPE_CHECKING:  # pragma: no cover
    from miga_envs.scene import Scene

CATEGORIES = ("flat", "stacked", "constrained", "semantic")
#: contact parameters of the table, the floor and the task objects: stiffer than MuJoCo's
#: defaults (light objects squeezed between a stiff arm and the table would otherwise sink
#: centimetres into it); the timeconst stays above 2 physics timesteps
CONTACT_SOLREF = (0.005, 1.0)
CONTACT_SOLIMP = (0.95, 0.99, 0.001, 0.5, 2.0)


@dataclass(frozen=True)
class SceneLayout:
    """Where things are, handed to :meth:`Task.build` (world frame, metres)."""

    table_top_z: float
    table_center: tuple[float, float]
    table_half_size: tuple[float, float]
    robot_base: tuple[float, float, float]
    platform: str
    gripper: str
    gripper_type: str

    @property
    def workspace_center(self) -> np.ndarray:
        """A point on the table in easy reach of every arm."""
        return np.array([0.5, 0.0, self.table_top_z])


@dataclass
class FreeObject:
    """A body with a free joint, resolved after compile (see :meth:`Task.add_free_box`)."""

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


class Task:
    """Base class of every MiGA task. Subclasses set the class attributes and the hooks."""

    #: task name: the gymnasium id is ``miga/<name>-v<version>``
    name: ClassVar[str] = ""
    version: ClassVar[int] = 0
    #: one of :data:`CATEGORIES`
    category: ClassVar[str] = "flat"
    #: gripper types that can do the task (``None``: every type of the taxonomy)
    gripper_types: ClassVar[tuple[str, ...] | None] = None
    #: the objective in words, gripper-agnostic (what LeRobot feeds a policy as ``task``): no
    #: gripper name, type or strategy, no ``{...}`` placeholders; one is drawn per episode
    instruction_templates: ClassVar[tuple[str, ...]] = ("pick up the object",)
    #: gripper type -> how a gripper of that type does the task, as a verb phrase ("seal on the
    #: case's top face and lift it"); :meth:`gripper_description` prefixes the gripper. A type
    #: without an entry gets a generic phrase built from the objective.
    gripper_instructions: ClassVar[dict[str, str]] = {}
    #: the object must rise this far above its rest height (metres)
    success_height: ClassVar[float] = 0.15
    max_episode_steps: ClassVar[int] = 200
    #: zero-action control steps done inside ``reset`` (gripper open)
    settle_steps: ClassVar[int] = 5
    #: tcp home point above the table: (x, y, height above the table top)
    home_tcp: ClassVar[tuple[float, float, float]] = (0.5, 0.0, 0.25)
    #: small tabletop arms (e.g. ``"so101"``) whose reach fits this task; full-size arms always fit
    tabletop_platforms: ClassVar[tuple[str, ...]] = ()
    #: False for development scenes (``Minimal``) that are not part of the benchmark
    benchmark: ClassVar[bool] = True

    def __init__(self, **options) -> None:
        if options:
            raise TypeError(f"task {self.name!r} takes no options, got {sorted(options)}")
        self.objects: dict[str, FreeObject] = {}
        self.scene: Scene | None = None

    # --- identity ------------------------------------------------------------------------------
    @classmethod
    def supported_platforms(cls) -> tuple[str, ...]:
        """Platforms (arms with a model) the task runs on: every full-size arm, plus the tabletop
        arms listed in :attr:`tabletop_platforms` (whose reach fits this task's workspace)."""
        from miga_envs.robots import ARMS, arm_names

        return tuple(n for n in arm_names() if not ARMS[n].tabletop or n in cls.tabletop_platforms)

    @classmethod
    def supported_gripper_types(cls) -> tuple[str, ...]:
        return tuple(cls.gripper_types) if cls.gripper_types is not None else default_taxonomy().type_names

    @classmethod
    def gym_id(cls) -> str:
        return f"miga/{cls.name}-v{cls.version}"

    @classmethod
    def check_language(cls) -> None:
        """Refuse language that would leak the gripper into the objective (``ValueError``).

        ``instruction_templates`` must be non-empty plain strings without ``{...}`` fields (the
        objective names no gripper); ``gripper_instructions`` may only name taxonomy types.
        """
        templates = cls.instruction_templates
        if not templates or not all(isinstance(t, str) and t.strip() for t in templates):
            raise ValueError(
                f"task {cls.name!r}: instruction_templates must be non-empty strings, got {templates!r}"
            )
        for t in templates:
            fields = [f for _, f, _, _ in string.Formatter().parse(t) if f is not None]
            if fields:
                raise ValueError(
                    f"task {cls.name!r}: instruction template {t!r} has placeholders {fields}; the "
                    "objective must be gripper-agnostic (put gripper-specific wording in "
                    "`gripper_instructions`, keyed by gripper type)"
                )
        known = default_taxonomy().type_names
        bad = [k for k in cls.gripper_instructions if k not in known]
        if bad:
            raise ValueError(
                f"task {cls.name!r}: gripper_instructions name unknown gripper types {bad}; "
                f"known: {', '.join(known)}"
            )
        empty = [k for k, v in cls.gripper_instructions.items() if not isinstance(v, str) or not v.strip()]
        if empty:
            raise ValueError(f"task {cls.name!r}: gripper_instructions of {empty} must be non-empty strings")

    def instruction(self, rng: np.random.Generator | None = None) -> str:
        """The objective, the same for every gripper (a template drawn with ``rng``, else the first)."""
        templates = self.instruction_templates
        if rng is None or len(templates) == 1:
            return templates[0]
        return templates[int(rng.integers(len(templates)))]

    def gripper_description(self, gripper: str) -> str:
        """The gripper-specific language of the (gripper, task) pair.

        ``"use the <instance description> to <type's way of doing the task>"``, e.g. "use the
        single vacuum suction cup for the UR10 to seal on the case's top face and lift it
        straight up off the stand". Types without a ``gripper_instructions`` entry get the type's
        taxonomy description and the objective (so does an instance without a description).
        Deterministic: one text per (gripper, task).
        """
        tax = default_taxonomy()
        gtype = tax.type_of(gripper)
        phrase = gripper_phrase(gripper)
        how = self.gripper_instructions.get(gtype)
        if how is None or not tax.instance(gripper).description:
            phrase = f"{phrase} ({tax.gripper_type(gtype).description or gtype.replace('_', ' ')})"
        return f"use the {phrase} to {how or self.instruction_templates[0]}"

    # --- model building ------------------------------------------------------------------------
    def build(self, spec: mujoco.MjSpec, layout: SceneLayout) -> None:
        """Add the task's bodies to ``spec`` (the table, arm and gripper are already there)."""
        raise NotImplementedError

    def add_free_box(
        self,
        spec: mujoco.MjSpec,
        name: str,
        half_size: Sequence[float],
        mass: float,
        pos: Sequence[float],
        rgba: Sequence[float] = (0.8, 0.2, 0.2, 1.0),
        friction: Sequence[float] = (1.0, 0.005, 0.0001),
    ) -> mujoco.MjsBody:
        """A free box (DYNAMIC collision bits), tracked as a :class:`FreeObject` named ``name``."""
        body = spec.worldbody.add_body(name=name, pos=list(pos))
        body.add_freejoint(name=f"{name}_joint")
        body.add_geom(
            name=f"{name}_geom",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=list(half_size),
            mass=mass,
            rgba=list(rgba),
            friction=list(friction),
            contype=DYNAMIC_CONTYPE,
            conaffinity=DYNAMIC_CONAFFINITY,
            condim=4,
            solref=list(CONTACT_SOLREF),
            solimp=list(CONTACT_SOLIMP),
        )
        self.objects[name] = FreeObject(name)
        return body

    def workspace(self, layout: SceneLayout) -> tuple[np.ndarray, np.ndarray]:
        """Box (low, high) the controller keeps the tcp goal in: over the table, up to 0.6 m."""
        cx, cy = layout.table_center
        hx, hy = layout.table_half_size
        low = np.array([max(cx - hx, 0.15), cy - hy + 0.05, layout.table_top_z - 0.02])
        high = np.array([cx + hx - 0.05, cy + hy - 0.05, layout.table_top_z + 0.6])
        return low, high

    def floor_z(self, layout: SceneLayout) -> float:
        """Height the controller keeps every corner of the gripper above (a virtual wall)."""
        return layout.table_top_z - 0.001

    def bind(self, model: mujoco.MjModel, scene: Scene) -> None:
        self.scene = scene
        for obj in self.objects.values():
            obj.bind(model)

    # --- episode -------------------------------------------------------------------------------
    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        """Place (and randomize) the objects. Only ``rng`` may be used for randomness."""

    def on_settled(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        for obj in self.objects.values():
            obj.rest_pos = obj.pos(data)

    def evaluate(self, model: mujoco.MjModel, data: mujoco.MjData) -> dict:
        """The success rule and its parts; must contain ``"is_success"`` (bool)."""
        raise NotImplementedError

    def reward(self, info: dict) -> float:
        return float(bool(info["is_success"]))

    def environment_state(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        """Privileged state: position (3) and quaternion (4, wxyz) of every object, in order."""
        parts = [np.concatenate([o.pos(data), o.quat(data)]) for o in self.objects.values()]
        return np.concatenate(parts).astype(np.float32) if parts else np.zeros(0, np.float32)

    # --- helpers for success rules -------------------------------------------------------------
    def lift_parts(self, data: mujoco.MjData, obj: FreeObject, height: float | None = None) -> dict:
        """Standard 'lifted above a height while held' rule: ``lift``, ``lifted``, ``held``."""
        height = self.success_height if height is None else height
        lift = float(obj.pos(data)[2] - obj.rest_pos[2])
        held = bool(self.scene is not None and self.scene.gripper_touches(data, obj.body_id))
        return {"lift": lift, "lifted": lift >= height, "held": held}


def gripper_phrase(instance: str) -> str:
    """How language names a gripper: its taxonomy description without the article."""
    desc = default_taxonomy().instance(instance).description or instance.replace("_", " ")
    for article in ("the ", "a ", "an "):
        if desc.lower().startswith(article):
            return desc[len(article) :]
    return desc


# --- model edits for randomization (call mujoco.mj_setConst(model, data) after mass edits) -----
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
