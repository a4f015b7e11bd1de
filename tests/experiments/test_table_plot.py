"""The PNG of an experiment table: every bar visible, labelled axes, a legend clear of the bars."""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib.pyplot as plt
import pytest

from plot_testlib import clipped_texts, overlapping_texts, texts

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from experiments import common  # noqa: E402

SR, MEAN = common.sr_cell, common.mean_cell
TABLE2 = {
    "title": "Table 2: success rate (%) of GVLA vs the gripper-agnostic backbone",
    "columns": ["Flat", "Stacked", "Semantic", "Pooled"],
    "rows": [
        {
            "label": "GVLA",
            "cells": {"Flat": SR(7, 10), "Stacked": SR(0, 10), "Semantic": None, "Pooled": SR(7, 20)},
        },
        {"label": "backbone", "cells": {"Flat": SR(4, 10), "Stacked": SR(1, 10), "Pooled": SR(5, 20)}},
    ],
    "ylabel": "success rate (%)",
    "plot_columns": ["Flat", "Stacked", "Semantic", "Pooled"],
}
TOKENIZERS = ["gvla", "mlp", "vqvae", "language", "noise", "padding", "none"]
TABLE3 = {
    "title": "Table 3: gripper tokenizers with and without MoA (held-out split)",
    "columns": ["PE", "CAPD", "GCS"],
    "rows": [
        {
            "label": f"{t} {m}",
            "cells": {"PE": MEAN([0.5 + k / 20, 0.6]), "CAPD": MEAN([0.01 * k]), "GCS": MEAN([0.1])},
        }
        for k, (t, m) in enumerate((t, m) for t in TOKENIZERS for m in ("+ MoA", "no MoA"))
    ],
    "separate_axes": True,
}


def test_zero_rate_bars_are_drawn_and_every_rate_bar_says_k_of_n():
    fig = common.table_figure(TABLE2)
    try:
        ax = fig.axes[0]
        stubs = [p for p in ax.patches if p.get_hatch() == "////"]
        assert len(stubs) == 1 and stubs[0].get_height() > 1.0  # GVLA's 0/10 on Stacked
        shown = texts(fig)
        assert {"7/10", "0/10", "4/10", "1/10", "7/20", "5/20"} <= set(shown)
        assert "no data" in shown  # Semantic: no row has a value
        assert overlapping_texts(fig) == [] and clipped_texts(fig) == []
    finally:
        plt.close(fig)


def test_panels_name_their_metric_and_fourteen_rows_have_fourteen_colours():
    fig = common.table_figure(TABLE3)
    try:
        panels = fig.axes
        assert [ax.get_ylabel() for ax in panels] == [
            f"{c} (mean ± std over seeds)" for c in TABLE3["columns"]
        ]
        legend = fig.legends[0]
        colours = {tuple(p.get_facecolor()) for p in legend.get_patches()}
        assert len(legend.get_texts()) == 14 and len(colours) == 14
        fig.canvas.draw()
        renderer = fig.canvas.get_renderer()
        box = legend.get_window_extent(renderer)
        assert all(box.y1 <= ax.get_window_extent(renderer).y0 + 1 for ax in panels)  # below every panel
        assert overlapping_texts(fig) == [] and clipped_texts(fig) == []
    finally:
        plt.close(fig)


@pytest.mark.parametrize("table", [TABLE2, TABLE3], ids=["table2", "table3"])
def test_write_table_writes_the_png(tmp_path, table):
    paths = common.write_table(tmp_path, "t", table)
    assert paths["png"].read_bytes()[:4] == b"\x89PNG"
