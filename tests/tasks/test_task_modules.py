"""One module per task: the layout that lets a task be added as one file.

Each ``miga_envs/tasks/<category>/<task>.py`` holds one registered Task, of its folder's category,
and every strategy written for that task; :data:`miga_envs.tasks.TASK_MODULES` lists each module
once, in the order the tasks register (the order of ``list_tasks`` and of a dataset's episodes).
The old per-category modules still import, for one release, and give the very same objects.
"""

from __future__ import annotations

import importlib
import pkgutil
import re
import warnings

import pytest

import miga_envs
from miga_envs import _moved
from miga_envs.experts import list_strategies, load_all_strategies
from miga_envs.tasks import CATEGORIES, TASK_MODULES

#: modules of a category package that hold what several of its tasks share, not a task
SHARED = "shared"


def _module_name(task: str) -> str:
    return re.sub(r"(?<!^)(?=[A-Z])", "_", task).lower()


def task_module_files() -> set[str]:
    """``<category>.<module>`` of every task module found on disk."""
    found = set()
    for category in CATEGORIES:
        package = importlib.import_module(f"miga_envs.tasks.{category}")
        found |= {f"{category}.{m.name}" for m in pkgutil.iter_modules(package.__path__) if m.name != SHARED}
    return found


def test_every_task_module_on_disk_is_listed_once():
    listed = [m for m in TASK_MODULES if m != "minimal"]
    assert len(set(listed)) == len(listed), "a module listed twice in TASK_MODULES"
    missing = task_module_files() - set(listed)
    assert not missing, (
        f"task modules not in miga_envs.tasks.TASK_MODULES (add them there): {sorted(missing)}"
    )
    assert set(listed) == task_module_files()


def test_a_module_holds_its_task_and_every_strategy_of_it():
    load_all_strategies()
    for entry in TASK_MODULES:
        module = f"miga_envs.tasks.{entry}"
        classes = [
            t for t in miga_envs.list_tasks() if miga_envs.get_task_class(t["name"]).__module__ == module
        ]
        assert len(classes) == 1, f"{module} registers {len(classes)} tasks, not one"
        task = classes[0]
        if entry != "minimal":
            category, name = entry.split(".")
            assert task["category"] == category, f"{task['name']} is {task['category']}, in {category}/"
            assert name == _module_name(task["name"]), f"{task['name']} lives in {name}.py"
        strategies = list_strategies(task["name"])
        assert strategies, f"{task['name']} has no strategy"
        elsewhere = [s.name for s in strategies if s.build.__module__ != module]
        assert not elsewhere, f"{task['name']}'s strategies {elsewhere} are not in {module}"


def test_tasks_register_in_the_listed_order():
    order = [miga_envs.get_task_class(t["name"]).__module__ for t in miga_envs.list_tasks()]
    assert order == [f"miga_envs.tasks.{m}" for m in TASK_MODULES]
    # the order datasets were generated in before the layout changed (the first of each category)
    names = [t["name"] for t in miga_envs.list_tasks()]
    assert [names[i] for i in (0, 3, 12, 18, 27, 36)] == [
        "WallSlot",
        "FlatCase",
        "CupHolder",
        "UprightCup",
        "StackTop",
        "Minimal",
    ]


def test_the_old_import_paths_give_the_same_objects_with_a_warning():
    from miga_envs.tasks.flat.flat_case import FlatCase
    from miga_envs.tasks.helpers import SOFT_SOLREF
    from miga_envs.tasks.stacked.ball_on_glass import crown_press

    with pytest.warns(DeprecationWarning, match=r"miga_envs.tasks.flat.FlatCase has moved to .*flat_case"):
        from miga_envs.tasks.flat import FlatCase as OldCase
    assert OldCase is FlatCase
    with pytest.warns(DeprecationWarning, match="tasks.helpers"):
        from miga_envs.tasks.flat import SOFT_SOLREF as OLD_SOLREF
    assert OLD_SOLREF is SOFT_SOLREF
    with pytest.warns(DeprecationWarning, match="ball_on_glass"):
        import miga_envs.experts.stacked_household as old_experts

        assert old_experts.crown_press is crown_press
    with pytest.warns(DeprecationWarning):
        from miga_envs.tasks.constrained_holders import BottleRack
    assert BottleRack is miga_envs.get_task_class("BottleRack")


def test_an_old_module_refuses_a_name_it_never_had():
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no warning for a name that did not move: an AttributeError
        with pytest.raises(AttributeError, match="'miga_envs.tasks.flat' has no attribute 'NoSuchTask'"):
            _ = importlib.import_module("miga_envs.tasks.flat").NoSuchTask
    with pytest.raises(ModuleNotFoundError):
        importlib.import_module("miga_envs.tasks.no_such_category")


def test_the_moved_map_names_only_what_exists():
    for old, homes in _moved.MOVED.items():
        for new, names in homes.items():
            module = importlib.import_module(new)
            absent = [n for n in names.split() if not hasattr(module, n)]
            assert not absent, f"{old} -> {new}: {absent} are not there"
