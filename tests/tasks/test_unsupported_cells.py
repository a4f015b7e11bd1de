"""A task may refuse single (gripper instance, platform) cells of a supported type, with the measured
reason: the env refuses them naming it, and every planner (bench, eval config, dataset source) skips them."""

from __future__ import annotations

import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import miga_envs
from miga_envs import MigaEnv
from miga_envs.tasks.base import SceneLayout, Task
from miga_taxonomy import TaxonomyError

ROOT = Path(__file__).resolve().parents[2]


def _probe(cells: dict) -> type[Task]:
    class _Refusing(Task):
        name = "RefusingProbeForTests"
        category = "flat"
        gripper_types = ("parallel_jaw", "dexterous")
        instruction_templates = ("pick up the cube",)
        unsupported_cells = cells

        def build(self, spec, layout: SceneLayout):
            c = layout.workspace_center
            self.add_free_box(spec, "cube", (0.02, 0.02, 0.02), 0.1, c + np.array([0, 0, 0.02]))

        def evaluate(self, model, data):
            return {"is_success": False}

    return _Refusing


@pytest.fixture
def registered():
    cls = _probe(
        {("shadow_hand", "*"): "its fingers miss the cube", ("franka_hand", "ur10"): "slips on ur10"}
    )
    miga_envs.register_task(cls, max_episode_steps=20)
    yield cls
    miga_envs.registration.TASKS.pop(cls.name, None)
    gym.registry.pop(cls.gym_id(), None)


def test_the_env_refuses_a_refused_cell_with_its_reason(registered):
    with pytest.raises(TaxonomyError, match="shadow_hand.*on any platform: its fingers miss the cube"):
        MigaEnv(task=registered, platform="ur5", gripper="shadow_hand", obs_type="state")
    with pytest.raises(TaxonomyError, match="franka_hand.*on 'ur10': slips on ur10"):
        MigaEnv(task=registered, platform="ur10", gripper="franka_hand", obs_type="state")
    env = MigaEnv(task=registered, platform="ur5", gripper="franka_hand", obs_type="state")  # other arm: fine
    env.close()
    assert registered.cell_support("inspire_hand", "ur10") is None
    assert "supported gripper types" in registered.cell_support("robotiq_3f", "ur10")
    listed = {t["name"]: t for t in miga_envs.list_tasks()}[registered.name]
    assert listed["unsupported_cells"] == {
        "shadow_hand@*": "its fingers miss the cube",
        "franka_hand@ur10": "slips on ur10",
    }


@pytest.mark.parametrize(
    "cells, match",
    [
        ({("robotiq_3f", "*"): "x"}, "not an instance of a supported type"),
        ({("no_such_gripper", "*"): "x"}, "not an instance of a supported type"),
        ({("franka_hand", "moon_arm"): "x"}, "names platform 'moon_arm'"),
        ({("franka_hand", "*"): "  "}, "needs the measured reason"),
        ({"franka_hand": "x"}, "keys are \\(gripper, platform\\)"),
    ],
)
def test_a_malformed_table_is_refused_at_registration(cells, match):
    cls = _probe(cells)
    with pytest.raises(ValueError, match=match):
        miga_envs.register_task(cls)
    assert cls.name not in miga_envs.registration.TASKS


def test_planners_skip_refused_cells(registered):
    sys.path.insert(0, str(ROOT / "bench"))
    try:
        import bench_expert_success
    finally:
        sys.path.pop(0)
    tasks = [t for t in miga_envs.list_tasks() if t["name"] == registered.name]
    skipped: list[str] = []
    cells = bench_expert_success.select_cells(
        tasks, "franka_hand,shadow_hand,inspire_hand", "ur5,ur10", skipped
    )
    assert sorted(cells) == [
        (registered.name, "franka_hand", "ur5"),
        (registered.name, "inspire_hand", "ur10"),
        (registered.name, "inspire_hand", "ur5"),
    ]
    assert any("shadow_hand ur5" in s and "its fingers miss the cube" in s for s in skipped)

    from lerobot_gvla.env_config import MigaEnvConfig

    cfg = MigaEnvConfig(
        task=registered.name, platforms=["ur5", "ur10"], grippers=["franka_hand"], obs_type="state"
    )
    assert [(p, g) for _, p, g in cfg.cells()] == [("ur5", "franka_hand")]
    with pytest.raises(TaxonomyError, match="slips on ur10"):  # the only cell asked for: refused up front
        MigaEnvConfig(task=registered.name, platforms=["ur10"], grippers=["franka_hand"], obs_type="state")


def test_full_size_arms_are_the_arms_without_the_tabletop_flag():
    from miga_envs.tasks.base import FULL_SIZE_ARMS, refuse_cells

    assert set(FULL_SIZE_ARMS) == {"franka_panda", "ur10", "ur5", "xarm7"}  # the SO-101 is tabletop
    assert refuse_cells(("a", "b"), ("x",), "why") == {("a", "x"): "why", ("b", "x"): "why"}


def test_flat_tasks_refuse_the_one_fixed_jaw_jaws_where_they_were_measured_to_fail():
    from miga_envs.tasks.flat.flat_can import FlatCan

    assert "7-9/20" in FlatCan.cell_support("so101_jaw", "franka_panda")
    assert FlatCan.cell_support("so101_jaw", "so101") is None  # 20/20 on its own arm
    with pytest.raises(TaxonomyError, match="slips out of the one-fixed-jaw pinch"):
        gym.make("miga/FlatCan-v0", platform="ur5", gripper="koch_jaw", obs_type="state")


def test_the_dataset_planner_skips_a_refused_cell_and_records_why():
    from miga_dataset.generate import GenerationPlan, resolve_cells
    from miga_dataset.sources import make_source

    plan = GenerationPlan(
        repo_id="me/x", tasks=["FlatCan"], platforms=["franka_panda", "so101"], grippers=["so101_jaw"]
    )
    cells = resolve_cells(plan, make_source("expert"))
    assert [(c.task, c.platform, c.gripper) for c in cells] == [("FlatCan", "so101", "so101_jaw")]
    (reason,) = plan.skipped.values()
    assert "slips out of the one-fixed-jaw pinch" in reason
