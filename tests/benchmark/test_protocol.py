"""The benchmark protocol: evaluation seeds disjoint from generation seeds, fixed per cell; presets."""

from __future__ import annotations

import numpy as np
import pytest

from lerobot_gvla.benchmark.protocol import (
    EVAL_SEED_BASE,
    PAPER_GRIPPERS,
    PRESETS,
    BenchmarkError,
    cell_name,
    cell_seeds,
    eval_seed,
    get_preset,
    is_eval_seed,
    parse_cell_name,
)
from miga_dataset.sources import Cell, episode_seed
from miga_taxonomy import default_taxonomy


def test_eval_seeds_are_disjoint_from_every_generation_seed():
    rng = np.random.default_rng(0)
    cells = [
        Cell(t, p, g)
        for t in ("FlatCase", "Minimal")
        for p in ("franka_panda", "ur10")
        for g in ("franka_hand", "cobot_pump")
    ]
    gen = {
        episode_seed(int(base), cell, int(k), int(a))
        for base in [0, 1, 7, 2**31 - 1, 2**32 + 5, *rng.integers(0, 2**40, 20)]
        for cell in cells
        for k in range(20)
        for a in range(3)
    }
    assert max(gen) < EVAL_SEED_BASE  # generation masks its seeds to 31 bits
    evals = {s for c in cells for s in cell_seeds(cell_name(c.task, c.platform, c.gripper), 200)}
    assert all(is_eval_seed(s) for s in evals)
    assert not gen & evals
    assert len(evals) == len(cells) * 200  # no two episodes of the benchmark share a seed here


def test_cell_seeds_are_fixed_and_differ_between_cells():
    a = cell_seeds("FlatCase__franka_panda__franka_hand", 5)
    assert a == cell_seeds("FlatCase__franka_panda__franka_hand", 5)  # fixed
    assert a[:3] == cell_seeds("FlatCase__franka_panda__franka_hand", 3)  # a prefix, whatever n
    assert a[1:] == [eval_seed("FlatCase__franka_panda__franka_hand", 1001 + k) for k in range(4)]
    assert set(a).isdisjoint(cell_seeds("FlatCase__ur10__franka_hand", 5))
    with pytest.raises(BenchmarkError, match="non-negative"):
        eval_seed("FlatCase__ur10__franka_hand", -1)


def test_cell_names_round_trip_and_bad_names_are_named():
    assert parse_cell_name(cell_name("FlatCase", "ur10", "cobot_pump")) == ("FlatCase", "ur10", "cobot_pump")
    with pytest.raises(BenchmarkError, match="not a MiGA cell name"):
        parse_cell_name("FlatCase_ur10")


def test_paper_preset_is_franka_and_ur10_with_every_gripper():
    from lerobot_gvla.env_config import MigaEnvConfig

    p = get_preset("paper_sim")
    assert p.platforms == ("franka_panda", "ur10") and p.task == "all"
    # the paper's eight instances (one per row of its gripper set), all of them known to the taxonomy
    assert p.resolved_grippers() == list(PAPER_GRIPPERS) and len(PAPER_GRIPPERS) == 8
    assert set(PAPER_GRIPPERS) <= set(default_taxonomy().instance_names)
    cfg = MigaEnvConfig(task=p.task, platforms=list(p.platforms), grippers=p.resolved_grippers())
    cells = cfg.cells()
    # every (task, gripper, arm) cell a task supports and does not refuse (Task.unsupported_cells)
    import miga_envs

    expected = sum(
        miga_envs.get_task_class(t["name"]).cell_support(g, arm) is None
        for t in miga_envs.list_tasks(benchmark_only=True)
        for g in PAPER_GRIPPERS
        for arm in p.platforms
    )
    assert len(cells) == expected
    assert {c[1] for c in cells} == {"franka_panda", "ur10"}
    assert {c[0]["category"] for c in cells} == {"flat", "stacked", "constrained", "semantic"}
    tax = default_taxonomy()
    for task, _, gripper in cells:  # every gripper a task supports, and only those
        assert tax.type_of(gripper) in task["supported_gripper_types"]
    n_supported = sum(tax.type_of(g) in t["supported_gripper_types"] for t, _, g in cells if True)
    assert n_supported == len(cells)
    with pytest.raises(BenchmarkError, match="known: " + ", ".join(PRESETS)):
        get_preset("paper")
