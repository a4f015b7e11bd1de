"""Task registry and gymnasium registration: one call (or decorator) per task."""

from __future__ import annotations

from typing import TYPE_CHECKING

import gymnasium as gym

if TYPE_CHECKING:  # pragma: no cover
    from miga_envs.tasks.base import Task

TASKS: dict[str, type[Task]] = {}
ENTRY_POINT = "miga_envs.env:MigaEnv"


def register_task(cls: type[Task] | None = None, *, max_episode_steps: int | None = None):
    """Register a :class:`~miga_envs.tasks.base.Task` subclass (usable as a class decorator).

    It becomes ``miga/<cls.name>-v<cls.version>`` for ``gymnasium.make`` (kwargs such as
    ``platform``, ``gripper``, ``image_size``, ``obs_type`` pass through to
    :class:`~miga_envs.env.MigaEnv`) and appears in :func:`list_tasks`. Its language is checked
    (:meth:`~miga_envs.tasks.base.Task.check_language`): ``instruction_templates`` state the
    objective only (no ``{gripper}`` placeholders), ``gripper_instructions`` name taxonomy types.
    """

    def _register(task_cls: type[Task]) -> type[Task]:
        from miga_envs.tasks.base import CATEGORIES, Task

        if not (isinstance(task_cls, type) and issubclass(task_cls, Task)):
            raise TypeError(f"register_task expects a Task subclass, got {task_cls!r}")
        if not task_cls.name:
            raise ValueError(f"{task_cls.__qualname__} has no `name`")
        if task_cls.category not in CATEGORIES:
            raise ValueError(
                f"task {task_cls.name!r}: category {task_cls.category!r} is not one of {CATEGORIES}"
            )
        known = TASKS.get(task_cls.name)
        if known is not None and known is not task_cls and known.__qualname__ != task_cls.__qualname__:
            raise ValueError(
                f"task name {task_cls.name!r} is already registered by {known.__module__}.{known.__qualname__}"
            )
        task_cls.supported_gripper_types()  # validates the type names
        task_cls.check_language()  # a gripper-agnostic objective, known types
        task_cls.check_variants()  # overrides name real object parameters
        task_cls.check_unsupported_cells()  # refused cells name real grippers and a reason
        TASKS[task_cls.name] = task_cls
        gym_id = task_cls.gym_id()
        if gym_id in gym.registry:
            del gym.registry[gym_id]
        gym.register(
            id=gym_id,
            entry_point=ENTRY_POINT,
            kwargs={"task": f"{task_cls.__module__}:{task_cls.__qualname__}"},
            max_episode_steps=max_episode_steps or task_cls.max_episode_steps,
        )
        return task_cls

    return _register if cls is None else _register(cls)


def list_tasks(category: str | None = None, benchmark_only: bool = False) -> list[dict]:
    """Per registered task: ``name``, ``id`` (gymnasium id), ``category``,
    ``supported_gripper_types``, ``benchmark``, ``success_height``, ``max_episode_steps``,
    ``variants`` (the object variants ``gym.make(id, variant=...)`` accepts, ``"train"`` first),
    ``unsupported_cells`` (``"gripper@platform"`` -> the measured reason the task refuses that
    combination; platform ``*``: every platform)."""
    from miga_envs.tasks.base import CATEGORIES

    if category is not None and category not in CATEGORIES:
        raise ValueError(f"unknown task category {category!r}; valid: {', '.join(CATEGORIES)}")
    out = []
    for cls in TASKS.values():
        if category is not None and cls.category != category:
            continue
        if benchmark_only and not cls.benchmark:
            continue
        out.append(
            {
                "name": cls.name,
                "id": cls.gym_id(),
                "category": cls.category,
                "supported_gripper_types": cls.supported_gripper_types(),
                "benchmark": cls.benchmark,
                "success_height": cls.success_height,
                "max_episode_steps": cls.max_episode_steps,
                "variants": list(cls.variant_names()),
                "unsupported_cells": {f"{g}@{p}": why for (g, p), why in cls.unsupported_cells.items()},
            }
        )
    return out


def list_variants(task: str | None = None) -> dict[str, dict[str, str]]:
    """Task name -> {variant name -> its objects in words}, for every registered task (or the one
    named). ``"train"`` (the training objects, the default) comes first; ``"novel"`` is the
    zero-shot variant: new objects sharing the training objects' functional attributes."""
    if task is not None and task not in TASKS:
        raise ValueError(f"unknown task {task!r}; registered tasks: {', '.join(sorted(TASKS)) or '(none)'}")
    classes = [TASKS[task]] if task is not None else list(TASKS.values())
    return {
        cls.name: {v: cls.variant_descriptions.get(v, "") for v in cls.variant_names()} for cls in classes
    }


def get_task_class(name: str) -> type[Task]:
    """The task class for a registered name or a ``"module:QualName"`` path."""
    if name in TASKS:
        return TASKS[name]
    if ":" in name:
        import importlib

        for cls in TASKS.values():  # already registered (also covers classes defined in functions)
            if f"{cls.__module__}:{cls.__qualname__}" == name:
                return cls

        module, _, qual = name.partition(":")
        obj = importlib.import_module(module)
        for part in qual.split("."):
            obj = getattr(obj, part)
        return obj
    raise ValueError(f"unknown task {name!r}; registered tasks: {', '.join(sorted(TASKS)) or '(none)'}")
