"""miga-info --plot: a figure whose titles, labels and counts a reader can read."""

from __future__ import annotations

import pytest

from miga_dataset.info import composition_figure, plot_composition
from plot_testlib import clipped_texts, overlapping_texts, texts


def _composition(tasks: list[str], grippers: dict[str, tuple[str, int, int]]) -> dict:
    """A composition as :func:`miga_dataset.info.composition` returns it: each gripper's
    ``(type, episodes, failures)``, its episodes spread evenly over ``tasks``."""
    per = {g: {"type": t, "episodes": n, "failures": f} for g, (t, n, f) in grippers.items()}
    cells = {(g, t): n // len(tasks) for g, (_, n, _) in grippers.items() for t in tasks}
    episodes = sum(n for _, n, _ in grippers.values())
    failures = sum(f for _, _, f in grippers.values())
    return {
        "tasks": tasks,
        "per_gripper": per,
        "cells": cells,
        "episodes": episodes,
        "frames": 10 * episodes,
        "failures": failures,
    }


ONE_TASK = _composition(
    ["SyntheticLift"], {"franka_hand": ("parallel_jaw", 3, 1), "ur10_suction_cup": ("suction", 3, 0)}
)
MANY = _composition(
    ["FlatCase", "FlatCan", "CoveredBox", "StackTop", "WallSlot", "BottleRack"],
    {
        "franka_hand": ("parallel_jaw", 60, 3),
        "robotiq_2f85": ("parallel_jaw", 60, 0),
        "so101_soft_fingers": ("soft", 60, 6),
        "ur10_suction_cup": ("suction", 60, 0),
        "shadow_hand": ("dexterous", 60, 12),
    },
)


@pytest.mark.parametrize("c", [ONE_TASK, MANY], ids=["one-task", "six-tasks"])
def test_composition_text_does_not_overlap_or_run_out(c):
    import matplotlib.pyplot as plt

    fig = composition_figure(c)
    try:
        # the dataset's totals used to be part of the heatmap's title, which ran into the other one
        assert overlapping_texts(fig) == []
        assert clipped_texts(fig) == []
        shown = texts(fig)
        # each failure bar says what it is made of, a 0 % one included
        for g, pg in c["per_gripper"].items():
            assert f"{pg['failures']}/{pg['episodes']}" in shown, g
        assert any(t.startswith(f"{c['episodes']} episodes, {c['frames']} frames") for t in shown)
    finally:
        plt.close(fig)


def test_plot_composition_writes_the_png(tmp_path):
    out = plot_composition(ONE_TASK, tmp_path / "composition.png")
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
