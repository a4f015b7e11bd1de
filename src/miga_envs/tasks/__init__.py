"""MiGA tasks: one module per task, under its category's package.

A task module holds the :class:`~miga_envs.tasks.base.Task` subclass (``@register_task``) and the
expert strategies written for it (``@register_strategy``), so importing it registers both. Adding
a task is one new module under ``tasks/<category>/`` plus its line in :data:`TASK_MODULES`; what
several tasks of a category share lives in that category's ``shared`` module.
"""

import importlib

from miga_envs import _moved
from miga_envs.tasks.base import CATEGORIES, FreeObject, SceneLayout, Task, gripper_phrase

#: every task module, in the order its task registers. This order is data: it is the order of
#: ``miga_envs.list_tasks``, of a category's expansion in ``--tasks=[flat]`` and so of a generated
#: dataset's episodes, so it is written out here instead of following file names (a new task goes
#: at the end; a test fails on a task module that is missing here).
TASK_MODULES = (
    "constrained.wall_slot",
    "constrained.narrow_bin",
    "constrained.low_shelf",
    "flat.flat_case",
    "flat.flat_ball",
    "flat.flat_can",
    "flat.flat_sponge",
    "flat.flat_remote",
    "flat.flat_tin",
    "flat.flat_board",
    "flat.flat_bottle",
    "flat.flat_soap",
    "constrained.cup_holder",
    "constrained.foam_insert",
    "constrained.board_stand",
    "constrained.egg_cup",
    "constrained.bottle_rack",
    "constrained.ball_channel",
    "semantic.upright_cup",
    "semantic.tool_handle",
    "semantic.fragile_box",
    "semantic.hot_pan",
    "semantic.ripe_fruit",
    "semantic.wet_paint_box",
    "semantic.loose_lid_jar",
    "semantic.paint_bucket",
    "semantic.kitchen_knife",
    "stacked.stack_top",
    "stacked.stacked_books",
    "stacked.covered_box",
    "stacked.stacked_cans",
    "stacked.ball_on_glass",
    "stacked.pizza_box_on_box",
    "stacked.rod_across_blocks",
    "stacked.pot_lid",
    "stacked.stacked_plates",
    "minimal",
)
for _module in TASK_MODULES:
    importlib.import_module(f"miga_envs.tasks.{_module}")

from miga_envs.tasks.minimal import Minimal  # noqa: E402  (registered last, by the loop above)

_moved.install()

__all__ = ["CATEGORIES", "FreeObject", "Minimal", "SceneLayout", "Task", "gripper_phrase"]
