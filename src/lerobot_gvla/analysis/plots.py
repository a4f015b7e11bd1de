"""matplotlib figures of an analysis result (Agg backend, PNG files)."""

from __future__ import annotations

from pathlib import Path
from typing import Any


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def write_plots(result: dict[str, Any], out_dir: Path) -> list[str]:
    """Write ``lpa_gcs.png``, ``s_type.png`` and ``embedding_heatmap.png`` (when defined); names written."""
    plt = _pyplot()
    written = []
    layers = result["layers"]
    title = f"{result['gripper_tokenizer']}" + (f" ({result['ablation']})" if result.get("ablation") else "")

    fig, ax = plt.subplots(figsize=(max(5.0, 0.5 * len(layers) + 2), 3.6))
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
    ax.set_ylabel("accuracy / score")
    reason = result["probe"].get("reason")
    ax.set_title(
        f"linear probe per layer: {title}" + ("\n(undefined: " + reason[:70] + ")" if reason else "")
    )
    ax.legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    fig.savefig(out_dir / "lpa_gcs.png", dpi=110)
    plt.close(fig)
    written.append("lpa_gcs.png")

    expert = [e for e in layers if e["stream"] == "expert"]
    fig, ax = plt.subplots(figsize=(max(4.0, 0.6 * len(expert) + 2), 3.2))
    ax.bar([e["layer"] for e in expert], [e["s_type"] for e in expert], color="tab:orange")
    ax.set_ylabel("S_type")
    ax.set_title(f"gripper-type sensitivity of the action expert: {title}")
    fig.tight_layout()
    fig.savefig(out_dir / "s_type.png", dpi=110)
    plt.close(fig)
    written.append("s_type.png")

    emb = result["embeddings"]
    if emb.get("similarity") is not None:
        sim = emb["similarity"]
        labels = [f"{g.split('/')[-1]} ({t})" for g, t in zip(emb["grippers"], emb["types"], strict=True)]
        n = len(labels)
        fig, ax = plt.subplots(figsize=(2.5 + 0.55 * n, 2.0 + 0.5 * n))
        im = ax.imshow(sim, vmin=-1, vmax=1, cmap="RdBu_r")
        ax.set_xticks(range(n), labels, rotation=60, ha="right", fontsize=7)
        ax.set_yticks(range(n), labels, fontsize=7)
        for i in range(n):
            for j in range(n):
                ax.text(j, i, f"{sim[i][j]:.2f}", ha="center", va="center", fontsize=6)
        fig.colorbar(im, ax=ax, fraction=0.046)
        ax.set_title(f"gripper encodings, cosine similarity: {emb['tokenizer']}", fontsize=9)
        fig.tight_layout()
        fig.savefig(out_dir / "embedding_heatmap.png", dpi=110)
        plt.close(fig)
        written.append("embedding_heatmap.png")
    return written
