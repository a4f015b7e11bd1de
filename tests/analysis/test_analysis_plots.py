"""The PNGs of gvla-analyze: labelled axes, nothing overlapping or cut off, readable heatmap text."""

from __future__ import annotations

import matplotlib.pyplot as plt
import pytest

from lerobot_gvla.analysis.plots import embedding_figure, lpa_gcs_figure, s_type_figure, write_plots
from miga_taxonomy import default_taxonomy
from plot_testlib import clipped_texts, overlapping_texts, texts


def _result(n_layers: int = 4, reason: str | None = None) -> dict:
    """An analysis result with the fields the plots read (``analysis.json``'s layout)."""
    layers = []
    for k in range(n_layers):
        stream = "vlm" if k < n_layers // 2 else "expert"
        index = k if stream == "vlm" else k - n_layers // 2
        lpa, fixed = 0.25 + 0.1 * k, 0.5
        layers.append(
            {
                "layer": f"{stream}.{index}",
                "stream": stream,
                "index": index,
                "lpa": lpa,
                "lpa_fixed": fixed,
                "gcs": lpa - fixed,
                "s_type": 1.5 + 0.1 * k,
                "s_type_raw": 0.2 + 0.5 * k,
            }
        )
    tax = default_taxonomy()
    names = list(tax.instance_names)
    n = len(names)
    sim = [[1.0 if i == j else 0.9 - 1.8 * abs(i - j) / n for j in range(n)] for i in range(n)]
    return {
        "gripper_tokenizer": "gvla",
        "ablation": "no_type_prompt",
        "layers": layers,
        "probe": {"reason": reason},
        "embeddings": {
            "tokenizer": "gvla",
            "grippers": [f"{tax.platform_names[0]}/{g}" for g in names],
            "types": [tax.type_of(g) for g in names],
            "similarity": sim,
        },
    }


@pytest.mark.parametrize(
    "result",
    [_result(), _result(12, reason="fewer than two gripper types in the training split of the probe")],
    ids=["4-layers", "12-layers-undefined"],
)
def test_figures_are_labelled_and_nothing_overlaps_or_runs_out(result):
    for build in (lpa_gcs_figure, s_type_figure, embedding_figure):
        fig = build(result)
        try:
            assert overlapping_texts(fig) == [], build.__name__
            # the s_type title ran out of its narrow figure ("...of the action expert: g")
            assert clipped_texts(fig) == [], build.__name__
            ax = fig.axes[0]
            if build is not embedding_figure:
                assert ax.get_xlabel() and ax.get_ylabel(), build.__name__
        finally:
            plt.close(fig)


def test_heatmap_text_is_readable_on_dark_cells_and_the_colour_bar_is_labelled():
    fig = embedding_figure(_result())
    try:
        ax, cbar = fig.axes
        colors = {t.get_text(): t.get_color() for t in ax.texts}
        assert colors["1.00"] == "white"  # the diagonal: the darkest red
        assert "black" in colors.values()  # pale cells keep black text
        assert cbar.get_ylabel() == "cosine similarity"
    finally:
        plt.close(fig)


def test_write_plots_writes_the_three_files(tmp_path):
    result = _result()
    assert write_plots(result, tmp_path) == ["lpa_gcs.png", "s_type.png", "embedding_heatmap.png"]
    result["embeddings"]["similarity"] = None
    out = tmp_path / "no_heatmap"
    out.mkdir()
    assert write_plots(result, out) == ["lpa_gcs.png", "s_type.png"]
    assert all("undefined" not in t for t in texts(lpa_gcs_figure(_result())))
    plt.close("all")


def test_s_type_figure_shows_normalised_and_raw_and_survives_an_undefined_layer():
    result = _result()
    result["layers"][-1]["s_type"] = None  # no within-type spread: the normalised ratio is undefined
    fig = s_type_figure(result)
    try:
        normalised, raw = fig.axes
        assert "normalised" in normalised.get_ylabel() and "raw" in raw.get_ylabel()
        heights = [p.get_height() for p in raw.patches]
        assert heights == pytest.approx(
            [e["s_type_raw"] for e in result["layers"] if e["stream"] == "expert"]
        )
        assert overlapping_texts(fig) == [] and clipped_texts(fig) == []
    finally:
        plt.close(fig)
