"""MiGA tasks. Importing this package registers the tasks defined in it."""

import importlib

from miga_envs.tasks.base import CATEGORIES, FreeObject, SceneLayout, Task, gripper_phrase

#: the task modules, in the order their tasks register: the order of ``miga_envs.list_tasks``, of a
#: category's expansion in ``--tasks=[flat]`` and so of a generated dataset's episodes (keep it).
#: A module imports only the modules it builds on (constrained imports flat), never a sibling that
#: imports it back, so there is no import circle.
TASK_MODULES = (
    "constrained",
    "flat",
    "flat_household",
    "constrained_holders",
    "semantic",
    "semantic_household",
    "stacked",
    "stacked_household",
    "minimal",
)
for _module in TASK_MODULES:
    importlib.import_module(f"miga_envs.tasks.{_module}")

from miga_envs.tasks.minimal import Minimal  # noqa: E402  (registered last, by the loop above)

__all__ = ["CATEGORIES", "FreeObject", "Minimal", "SceneLayout", "Task", "gripper_phrase"]
