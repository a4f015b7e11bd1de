"""matplotlib figures of an analysis result (Agg backend, PNG files)."""

from __future__ import annotations

from pathlib import Path
from typing import Any


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _title(result: dict[str, Any]) -> str:
    return f"{result['gripper_tokenizer']}" + (f" ({result['ablation']})" if result.get("ablation") else "")


def lpa_gcs_figure(result: dict[str, Any]):
    """LPA with the true and a fixed gripper identity per layer (lines) and their difference, GCS (bars)."""
    plt = _pyplot()
    layers = result["layers"]
    # constrained layout keeps the (rotated) layer names, the title and the outside legend in
    # the figure; the legend sits right of the axes, where no bar or point can be under it
    fig, ax = plt.subplots(figsize=(max(5.0, 0.5 * len(layers) + 2) + 2.2, 3.8), layout="constrained")
    x = list(range(len(layers)))
    names = [e["layer"] for e in layers]
    for key, label, style in (
        ("lpa", "LPA (true gripper)", "o-"),
        ("lpa_fixed", "LPA (fixed gripper)", "s--"),
    ):
        ys = [e[key] if e[key] is not None else float("nan") for e in layers]
        ax.plot(x, ys, style, label=label)
    ax.bar(
        x, [e["gcs"] if e["gcs"] is not None else 0.0 for e in layers], alpha=0.3, color="gray", label="GCS"
    )
    ax.set_xticks(x, names, rotation=45, ha="right")
    ax.set_ylim(-1.05, 1.05)
    ax.axhline(0, color="black", lw=0.5)
    ax.set_xlabel("layer (stream.index)")
    ax.set_ylabel("LPA: probe accuracy (0-1)\nGCS: LPA difference")
    reason = result["probe"].get("reason")
    ax.set_title(
        f"linear probe per layer: {_title(result)}"
        + ("\n(undefined: " + reason[:70] + ")" if reason else ""),
        fontsize=10,
    )
    fig.legend(fontsize=7, loc="outside right upper")
    return fig


def s_type_figure(result: dict[str, Any]):
    """S_type of each action-expert layer: normalised (left) and raw (right), bars.

    Side by side because the raw one rises with the hidden-state scale of deeper layers whatever
    they encode, the normalised one does not: the pair shows which rise is separation.
    """
    plt = _pyplot()
    expert = [e for e in result["layers"] if e["stream"] == "expert"]
    names = [e["layer"] for e in expert]
    width = max(5.0, 0.6 * len(expert) + 2)
    fig, (ax, ax_raw) = plt.subplots(1, 2, figsize=(2 * width, 3.4), layout="constrained")
    for axis, key, color, ylabel in (
        (ax, "s_type", "tab:orange", "S_type (normalised): centroid distance\nin within-type std units"),
        (ax_raw, "s_type_raw", "tab:gray", "S_type raw: L2 distance between\nper-type mean hidden states"),
    ):
        # an undefined (None) normalised value draws no bar rather than a misleading 0
        axis.bar(names, [float("nan") if e.get(key) is None else e[key] for e in expert], color=color)
        axis.set_xlabel("action-expert layer")
        axis.set_ylabel(ylabel)
    ax.set_title("normalised", fontsize=9)
    ax_raw.set_title("raw", fontsize=9)
    # two lines: one would run out of a narrow figure
    fig.suptitle(f"gripper-type sensitivity of the action expert\n{_title(result)}", fontsize=10)
    return fig


def embedding_figure(result: dict[str, Any]):
    """Cosine similarity of the gripper encodings (a heatmap); ``None`` when it is not defined."""
    emb = result["embeddings"]
    if emb.get("similarity") is None:
        return None
    plt = _pyplot()
    sim = emb["similarity"]
    labels = [f"{g.split('/')[-1]} ({t})" for g, t in zip(emb["grippers"], emb["types"], strict=True)]
    n = len(labels)
    fig, ax = plt.subplots(figsize=(3.5 + 0.55 * n, 2.5 + 0.5 * n), layout="constrained")
    im = ax.imshow(sim, vmin=-1, vmax=1, cmap="RdBu_r")
    ax.set_xticks(range(n), labels, rotation=60, ha="right", fontsize=7)
    ax.set_yticks(range(n), labels, fontsize=7)
    for i in range(n):
        for j in range(n):
            # white on the dark ends of the colour map, black in between: readable everywhere
            color = "white" if abs(sim[i][j]) > 0.6 else "black"
            ax.text(j, i, f"{sim[i][j]:.2f}", ha="center", va="center", fontsize=6, color=color)
    cbar = fig.colorbar(im, ax=ax, fraction=0.046)
    cbar.set_label("cosine similarity")
    ax.set_title(f"gripper encodings, cosine similarity: {emb['tokenizer']}", fontsize=9)
    return fig


def write_plots(result: dict[str, Any], out_dir: Path) -> list[str]:
    """Write ``lpa_gcs.png``, ``s_type.png`` and ``embedding_heatmap.png`` (when defined); names written."""
    plt = _pyplot()
    written = []
    for name, build in (
        ("lpa_gcs.png", lpa_gcs_figure),
        ("s_type.png", s_type_figure),
        ("embedding_heatmap.png", embedding_figure),
    ):
        fig = build(result)
        if fig is None:
            continue
        fig.savefig(out_dir / name, dpi=110)
        plt.close(fig)
        written.append(name)
    return written
