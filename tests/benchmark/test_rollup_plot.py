"""benchmark.png: every bar visible and labelled with its episodes, empty categories marked."""

from __future__ import annotations

import matplotlib.pyplot as plt
from test_rollup import COUNTS, _eval_info

from lerobot_gvla.benchmark.rollup import benchmark_figure, rollup
from plot_testlib import clipped_texts, overlapping_texts, texts


def test_zero_bars_are_visible_and_every_bar_says_its_counts():
    fig = benchmark_figure(rollup(_eval_info(COUNTS)))
    try:
        ax = fig.axes[0]
        shown = texts(fig)
        # successes/episodes per (category, gripper type) of COUNTS, the 0 % one included
        for label in ("7/20", "8/10", "10/10", "0/4"):
            assert label in shown, (label, shown)
        # the constrained / suction bar (0 of 4) has a visible height, hatched: not a missing bar
        zero = [p for p in ax.patches if p.get_hatch() == "////"]
        assert len(zero) == 1 and zero[0].get_height() > 1.0
        x_constrained = 2  # Flat, Stacked, Constrained, Semantic
        assert abs(zero[0].get_x() + zero[0].get_width() / 2 - x_constrained) < 0.5
        # no episode at all in Semantic: said, not left as a silent gap; none of suction in Stacked
        assert "no episodes" in shown and "n=0" in shown
        assert "Semantic\n(n=0)" in shown and "Flat\n(n=30)" in shown
        assert overlapping_texts(fig) == []
        assert clipped_texts(fig) == []
    finally:
        plt.close(fig)


def test_many_gripper_types_keep_the_legend_clear_of_the_bars():
    counts = {
        "FlatCase__franka_panda__franka_hand": (3, 5),
        "FlatCase__franka_panda__cobot_pump": (0, 5),
        "FlatCase__franka_panda__robotiq_3f": (5, 5),
        "FlatCase__franka_panda__soft_2f": (1, 5),
        "FlatCase__franka_panda__shadow_hand": (0, 5),
        "StackTop__franka_panda__franka_hand": (5, 5),
    }
    fig = benchmark_figure(rollup(_eval_info(counts)))
    try:
        fig.canvas.draw()
        renderer = fig.canvas.get_renderer()
        legend = fig.legends[0].get_window_extent(renderer)
        axes = fig.axes[0].get_window_extent(renderer)
        assert legend.x0 >= axes.x1 - 1  # beside the axes, over no bar
        assert len([p for p in fig.axes[0].patches if p.get_hatch() == "////"]) == 2
        # the legend's swatches are solid, whatever a type's first bar looks like, plus the 0 % key
        swatches = fig.legends[0].get_patches()
        assert [p.get_hatch() for p in swatches] == [None] * 5 + ["////"]
        assert overlapping_texts(fig) == [] and clipped_texts(fig) == []
    finally:
        plt.close(fig)
