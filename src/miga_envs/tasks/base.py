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
from dataclasses import dataclass
from typing import Any, ClassVar, Protocol

import mujoco
import numpy as np

from miga_envs.contact import GripperContacts
from miga_envs.robots import ARMS, arm_names
from miga_envs.tasks.helpers import (
    CONTACT_SOLIMP,
    CONTACT_SOLREF,
    FreeObject,
    add_free_geom,
    box_inertia,
    set_body_mass,
    set_box_half_size,
)
from miga_taxonomy import TASK_CATEGORIES, default_taxonomy


class BoundScene(Protocol):
    """What :meth:`Task.bind` needs of the compiled scene (:class:`miga_envs.scene.Scene` has it)."""

    @property
    def contacts(self) -> GripperContacts: ...


#: the task categories (one home: :data:`miga_taxonomy.TASK_CATEGORIES`)
CATEGORIES = TASK_CATEGORIES
#: the object variant every task has: the training objects (the default of ``variant=``)
TRAIN_VARIANT = "train"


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


#: the full-size arms with a model, every arm without the tabletop flag (``unsupported_cells``
#: entries for the tabletop grippers on them)
FULL_SIZE_ARMS = tuple(n for n in arm_names() if not ARMS[n].tabletop)


def refuse_cells(
    grippers: tuple[str, ...], platforms: tuple[str, ...], reason: str
) -> dict[tuple[str, str], str]:
    """``unsupported_cells`` entries refusing every (gripper, platform) pair of the two lists
    (platform ``"*"``: every platform) with one measured ``reason``."""
    return {(g, p): reason for g in grippers for p in platforms}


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
    #: (gripper instance, platform or ``"*"`` for every platform) -> the measured reason the task
    #: refuses that combination although it supports the instance's type (e.g. a hand whose
    #: fingers cannot close on the object): ``MigaEnv`` raises ``TaxonomyError`` with the reason,
    #: the benches and the dataset planner skip the cell and say why
    unsupported_cells: ClassVar[dict[tuple[str, str], str]] = {}
    #: object variants besides :data:`TRAIN_VARIANT` (the training objects): variant name -> the
    #: values it gives the task's object parameters (upper-case class attributes such as
    #: ``CASE_HALF`` or ``MASS``), set on the instance before :meth:`build`. ``"novel"`` is the
    #: zero-shot variant: new objects with the functional attributes of the training ones.
    variants: ClassVar[dict[str, dict[str, Any]]] = {}
    #: variant name -> its objects in words (``"train"`` included), for :func:`list_variants`
    variant_descriptions: ClassVar[dict[str, str]] = {}

    def __init__(self, variant: str = TRAIN_VARIANT, **options) -> None:
        if options:
            raise TypeError(f"task {self.name!r} takes no options, got {sorted(options)}")
        self.check_variant(variant)
        #: the object variant of this instance (:meth:`variant_names`)
        self.variant = variant
        for key, value in self.variants.get(variant, {}).items():
            setattr(self, key, value)
        self.objects: dict[str, FreeObject] = {}
        self.scene: BoundScene | None = None
        self.contacts: GripperContacts | None = None
        self._scratch: mujoco.MjData | None = None

    # --- identity ------------------------------------------------------------------------------
    @classmethod
    def supported_platforms(cls) -> tuple[str, ...]:
        """Platforms (arms with a model) the task runs on: every full-size arm, plus the tabletop
        arms listed in :attr:`tabletop_platforms` (whose reach fits this task's workspace)."""
        return tuple(n for n in arm_names() if not ARMS[n].tabletop or n in cls.tabletop_platforms)

    @classmethod
    def supported_gripper_types(cls) -> tuple[str, ...]:
        return tuple(cls.gripper_types) if cls.gripper_types is not None else default_taxonomy().type_names

    @classmethod
    def cell_support(cls, gripper: str, platform: str) -> str | None:
        """``None`` when the task runs with this gripper instance on this platform (its type is
        supported and no :attr:`unsupported_cells` entry refuses it), else the reason why not."""
        gtype = default_taxonomy().type_of(gripper)
        if gtype not in cls.supported_gripper_types():
            return (
                f"task {cls.name!r} does not support gripper {gripper!r} (type {gtype!r}); "
                f"supported gripper types: {', '.join(cls.supported_gripper_types())}"
            )
        reason = cls.unsupported_cells.get((gripper, platform)) or cls.unsupported_cells.get((gripper, "*"))
        if reason is not None:
            where = (
                "on any platform" if (gripper, platform) not in cls.unsupported_cells else f"on {platform!r}"
            )
            return f"task {cls.name!r} does not support gripper {gripper!r} {where}: {reason}"
        return None

    @classmethod
    def check_unsupported_cells(cls) -> None:
        """Refuse a malformed :attr:`unsupported_cells` table (``ValueError``): known instances of a
        supported type, known platforms (or ``"*"``), a non-empty reason."""
        tax = default_taxonomy()
        for key, reason in cls.unsupported_cells.items():
            if not (isinstance(key, tuple) and len(key) == 2):
                raise ValueError(
                    f"task {cls.name!r}: unsupported_cells keys are (gripper, platform), got {key!r}"
                )
            gripper, platform = key
            if gripper not in tax.instance_names or tax.type_of(gripper) not in cls.supported_gripper_types():
                raise ValueError(
                    f"task {cls.name!r}: unsupported_cells names {gripper!r}, not an instance of a supported "
                    f"type ({', '.join(cls.supported_gripper_types())})"
                )
            if platform != "*" and platform not in tax.platform_names:
                raise ValueError(
                    f"task {cls.name!r}: unsupported_cells names platform {platform!r}; valid: '*', "
                    f"{', '.join(tax.platform_names)}"
                )
            if not (isinstance(reason, str) and reason.strip()):
                raise ValueError(f"task {cls.name!r}: unsupported_cells[{key!r}] needs the measured reason")

    @classmethod
    def gym_id(cls) -> str:
        return f"miga/{cls.name}-v{cls.version}"

    @classmethod
    def variant_names(cls) -> tuple[str, ...]:
        """The task's object variants: ``"train"`` first, then :attr:`variants` in order."""
        return (TRAIN_VARIANT, *cls.variants)

    @classmethod
    def check_variant(cls, variant: str) -> None:
        """``ValueError`` naming the valid variants unless ``variant`` is one of the task's."""
        if not isinstance(variant, str) or variant not in cls.variant_names():
            raise ValueError(
                f"task {cls.name!r} has no object variant {variant!r}; valid variants: "
                f"{', '.join(cls.variant_names())}"
            )

    @classmethod
    def check_variants(cls) -> None:
        """Refuse a malformed :attr:`variants` table (``ValueError``): ``"train"`` is implicit,
        and every override must name an existing upper-case object parameter of the class."""
        if TRAIN_VARIANT in cls.variants:
            raise ValueError(
                f"task {cls.name!r}: 'train' is the implicit variant; do not list it in `variants`"
            )
        for name, overrides in cls.variants.items():
            if not isinstance(name, str) or not name.isidentifier():
                raise ValueError(f"task {cls.name!r}: variant name {name!r} must be an identifier")
            bad = [k for k in overrides if not (k.isupper() and hasattr(cls, k))]
            if bad:
                raise ValueError(
                    f"task {cls.name!r}: variant {name!r} overrides {bad}, which are not upper-case "
                    "object parameters (class attributes) of the task"
                )
        unknown = [k for k in cls.variant_descriptions if k not in cls.variant_names()]
        if unknown:
            raise ValueError(f"task {cls.name!r}: variant_descriptions name unknown variants {unknown}")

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
        """A free box (DYNAMIC collision bits), tracked as a :class:`FreeObject` named ``name``
        (:func:`miga_envs.tasks.helpers.add_free_geom` with a box)."""
        return add_free_geom(
            self, spec, name, mujoco.mjtGeom.mjGEOM_BOX, half_size, mass, pos, rgba, friction=friction
        )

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

    def bind(self, model: mujoco.MjModel, scene: BoundScene) -> None:
        """Resolve ids in the compiled model (every :class:`FreeObject`); keep the scene's
        gripper-contact queries (:attr:`contacts`)."""
        self.scene = scene
        self.contacts = scene.contacts
        for obj in self.objects.values():
            obj.bind(model)

    def commit_model_edits(self, model: mujoco.MjModel) -> None:
        """Recompute the model constants that depend on sizes and masses (``mj_setConst``) after
        a randomization edit, on a scratch ``MjData`` (the episode's data is untouched)."""
        if self._scratch is None or self._scratch.model is not model:
            self._scratch = mujoco.MjData(model)
        mujoco.mj_setConst(model, self._scratch)

    def gripper_touches(self, data: mujoco.MjData, body_id: int) -> bool:
        """Whether the gripper touches body ``body_id`` (False before :meth:`bind`)."""
        return bool(self.contacts is not None and self.contacts.touches_body(data, body_id))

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
        return {"lift": lift, "lifted": lift >= height, "held": self.gripper_touches(data, obj.body_id)}


class LiftHoldTask(Task):
    """The lift-and-hold success rule every benchmark task shares.

    Success: the :attr:`target` rises :attr:`success_height` above its rest height while the
    gripper holds it, for :attr:`hold_steps` consecutive control steps, with the task's
    constraint holding throughout the episode.

    ``info`` (from :meth:`evaluate`): ``is_success``; ``lift`` (m above the rest height),
    ``lifted`` (``lift >= success_height``), ``held`` (:meth:`is_held`), ``held_steps`` (the
    current streak of control steps that were lifted, held, met every :meth:`hold_conditions`
    and kept the constraint), ``hold_steps`` (how many are needed), ``constraint_ok`` (every
    constraint part has held since the reset); then one entry per constraint part
    (:meth:`constraint_parts`, latched: a part that is False once stays False until the next
    reset), per hold condition and per reported value (:meth:`report_parts`).

    The streak advances once per control step (when ``data.time`` moved since the last call), so
    evaluating the same state twice does not count twice; it and the latches restart in
    :meth:`on_settled`. Subclasses set :attr:`target` and override the hooks they need.
    """

    #: name of the object the rule is about
    target: ClassVar[str] = "object"
    #: consecutive control steps the object must stay lifted and held
    hold_steps: ClassVar[int] = 10
    #: name of the static fixture body whose pose :meth:`environment_state` appends (or "")
    fixture_body: ClassVar[str] = ""

    def __init__(self, **options) -> None:
        super().__init__(**options)
        self._streak = 0
        self._last_time = -1.0
        self._latched: dict[str, bool] = {}

    # --- hooks for subclasses --------------------------------------------------------------------
    def reset_trackers(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Start the episode's "throughout" records (called after settling)."""

    def update_trackers(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Advance the "throughout" records by one control step."""

    def constraint_parts(self, model: mujoco.MjModel, data: mujoco.MjData) -> dict[str, bool]:
        """The task's constraint, one bool per part (True: kept), on the current state and the
        trackers; each part is latched (once False, False until the reset)."""
        return {}

    def hold_conditions(self, model: mujoco.MjModel, data: mujoco.MjData) -> dict[str, bool]:
        """Further conditions a held step must meet now (not latched), e.g. ``uncovered``."""
        return {}

    def report_parts(self, model: mujoco.MjModel, data: mujoco.MjData) -> dict:
        """Values ``info`` reports that are not part of the rule (e.g. ``in_slot``)."""
        return {}

    def is_held(self, model: mujoco.MjModel, data: mujoco.MjData) -> bool:
        """Whether the gripper holds the target (default: it touches the target; a task may
        restrict where)."""
        return self.gripper_touches(data, self.objects[self.target].body_id)

    def environment_state(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        """Object poses (position, wxyz quaternion each), then the fixture's pose if the task has
        one (:attr:`fixture_body`: its position and orientation are randomized per episode)."""
        state = super().environment_state(model, data)
        if not self.fixture_body:
            return state
        b = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, self.fixture_body)
        return np.concatenate([state, data.xpos[b], data.xquat[b]]).astype(np.float32)

    # --- the rule ----------------------------------------------------------------------------------
    def on_settled(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        super().on_settled(model, data)
        self._streak = 0
        self._last_time = float(data.time)
        self._latched = {}
        self.reset_trackers(model, data)

    def evaluate(self, model: mujoco.MjModel, data: mujoco.MjData) -> dict:
        advanced = float(data.time) > self._last_time + 1e-9
        if advanced:
            self.update_trackers(model, data)
        obj = self.objects[self.target]
        lift = float(obj.pos(data)[2] - obj.rest_pos[2])
        parts = {"lift": lift, "lifted": lift >= self.success_height, "held": bool(self.is_held(model, data))}
        for k, v in self.constraint_parts(model, data).items():
            self._latched[k] = bool(self._latched.get(k, True) and v)
        ok = all(self._latched.values())
        conditions = {k: bool(v) for k, v in self.hold_conditions(model, data).items()}
        ok_now = bool(parts["lifted"] and parts["held"] and ok and all(conditions.values()))
        if advanced:
            self._streak = self._streak + 1 if ok_now else 0
            self._last_time = float(data.time)
        return {
            "is_success": bool(self._streak >= self.hold_steps and ok),
            **parts,
            "held_steps": int(self._streak),
            "hold_steps": int(self.hold_steps),
            "constraint_ok": bool(ok),
            **dict(self._latched),
            **conditions,
            **self.report_parts(model, data),
        }


def gripper_phrase(instance: str) -> str:
    """How language names a gripper: its taxonomy description without the article."""
    desc = default_taxonomy().instance(instance).description or instance.replace("_", " ")
    for article in ("the ", "a ", "an "):
        if desc.lower().startswith(article):
            return desc[len(article) :]
    return desc


__all__ = [
    "CATEGORIES",
    "CONTACT_SOLIMP",
    "CONTACT_SOLREF",
    "TRAIN_VARIANT",
    "BoundScene",
    "FreeObject",
    "LiftHoldTask",
    "SceneLayout",
    "Task",
    "box_inertia",
    "gripper_phrase",
    "set_body_mass",
    "set_box_half_size",
]
