"""Table 3 + Fig. 2: gripper tokenizers (gvla / mlp / vqvae / language), each with and without the MoA.

Per tokenizer, MoA setting and training seed: ``lerobot-train`` on the shared training dataset, then
``gvla-analyze`` on the held-out split: PE, CAPD, GCS (mean over layers, and over the action-expert
layers) and the type clustering of the gripper-embedding heatmap (Fig. 2; each run's heatmap is
copied to ``<out>/heatmaps/``). GVLA without MoA is ``--policy.ablation=no_moa``; a baseline with
MoA is ``--policy.baseline_moa=true`` (GVLA's dual MoA, its routers keyed by the mean of the
baseline's gripper tokens, zeros for ``language``, the pools still chosen by platform / type id).

    python -m experiments.table3 --scale=mini --seeds=0,1,2
"""

from __future__ import annotations

import json
import shutil
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from experiments import common

NAME = "table3"
METRICS = {
    "PE": ("pe", "overall"),
    "CAPD": ("capd", "overall"),
    "GCS": ("gcs", "mean"),
    "GCS (expert)": ("gcs", "mean_expert"),
    "type clustering": ("embeddings", "type_clustering"),
}
PAPER_LABELS = {"gvla": "GVLA", "mlp": "MLP", "vqvae": "VQ-VAE", "language": "LP"}


def metric(analysis: dict[str, Any] | None, path: tuple[str, str]) -> float | None:
    """One number of an ``analysis.json`` (None when absent or undefined)."""
    if analysis is None:
        return None
    value = (analysis.get(path[0]) or {}).get(path[1])
    return float(value) if isinstance(value, int | float) else None


def moa_args(tokenizer: str, with_moa: bool) -> list[str]:
    """Policy flags of one row: GVLA has the MoA unless ablated; a baseline gets GVLA's MoA with
    ``--policy.baseline_moa=true`` (its routers read the mean of its gripper tokens)."""
    if tokenizer == "gvla":
        return [] if with_moa else ["--policy.ablation=no_moa"]
    return ["--policy.baseline_moa=true"] if with_moa else []


def metric_cells(analyses: Sequence[dict[str, Any] | None]) -> dict[str, Any]:
    """The table's metric cells over the per-seed analyses."""
    return {col: common.mean_cell(metric(a, path) for a in analyses) for col, path in METRICS.items()}


def copy_heatmaps(
    out: Path, label: str, analyses: Sequence[dict[str, Any] | None], seeds: Sequence[int]
) -> None:
    (out / "heatmaps").mkdir(parents=True, exist_ok=True)
    slug = label.replace(" ", "_").replace("+", "with").replace("/", "_")
    for seed, a in zip(seeds, analyses, strict=True):
        src = Path(a["_dir"]) / "embedding_heatmap.png" if a else None
        if src is not None and src.is_file():
            shutil.copyfile(src, out / "heatmaps" / f"{slug}_seed{seed}.png")


def run(argv: Sequence[str] | None = None) -> dict[str, Any]:
    args = common.parse_args(NAME, __doc__, argv)
    cfg, runner, seeds = common.setup(NAME, args)
    data = common.training_data(runner, cfg)
    heldout = common.heldout_data(runner, cfg)
    rows = []
    for tokenizer in cfg["tokenizers"]:
        for with_moa in (True, False):
            label = f"{tokenizer} {'+ MoA' if with_moa else 'no MoA'}"
            policy = moa_args(tokenizer, with_moa)
            analyses = []
            for seed in seeds:
                targs = common.train_args(cfg, data, seed, tokenizer=tokenizer, policy=policy)
                ckpt = common.train(runner, f"{label} seed {seed}", targs)
                analyses.append(common.analyze(runner, cfg, f"{label} seed {seed}", ckpt, heldout))
            if not runner.incomplete:
                copy_heatmaps(runner.out, label, analyses, seeds)
            rows.append({"label": label, "cells": metric_cells(analyses)})
    paper = json.loads((common.CONFIG_DIR / f"{NAME}.json").read_text())["paper"]
    table = {
        "title": "Table 3: gripper tokenizers with and without MoA (held-out split)",
        "columns": list(METRICS),
        "rows": rows,
        "plot_columns": ["PE", "CAPD", "GCS"],
        "separate_axes": True,
        "paper": {f"{PAPER_LABELS[k]} (paper)": v for k, v in paper.items()},
        "notes": [
            "PE: mean absolute action error in the checkpoint's normalised action space (lower is better; "
            "analysis.json keeps pe_raw in dataset units and the per-dimension errors); CAPD: counterfactual "
            "divergence of the normalised action chunk across grippers (higher: the gripper matters more); GCS: "
            "LPA(true identity) - LPA(fixed identity), mean over layers; type clustering: within-type "
            "minus across-type cosine similarity of the gripper encodings (Fig. 2; heatmaps in heatmaps/)",
            "the paper does not say whether its baseline tokenizers had the MoA; both settings are run here",
            "mean +- std over training seeds; the paper's numbers are on its own data and backbone scale",
        ],
    }
    common.finish(runner, NAME, table, cfg, seeds)
    return table


def main(argv: Sequence[str] | None = None) -> int:
    return common.main_wrapper(run, argv)


if __name__ == "__main__":
    sys.exit(main())
