"""Probing: LPA / GCS per layer, S_type per action-expert layer, and where the MoA goes.

1. Per tokenizer (gvla, noise, padding) and training seed: ``lerobot-train`` on the shared training
   dataset, ``gvla-analyze`` on the held-out split -> LPA and GCS of every VLM and action-expert
   layer (tables ``probing_lpa``, ``probing_gcs``).
2. S_type per action-expert layer of GVLA without MoA (``--policy.ablation=no_moa``: the network
   the MoA is inserted into) and of each tokenizer above (``probing_stype``); the chosen layer is
   the argmax of the no-MoA S_type (mean over seeds).
3. Per candidate layer ``l``: GVLA with its MoA at ``l`` (``--policy.moa_layers=[l]``; the last
   layer is the default), ``gvla-analyze`` (PE) and ``miga-benchmark`` (SR), the chosen layer marked
   (``probing_moa_layer``).

    python -m experiments.probing --scale=mini --seeds=0,1,2
"""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence
from typing import Any

from experiments import common

NAME = "probing"


def layer_values(analyses: Sequence[dict[str, Any] | None], key: str, scale: float = 1.0) -> dict[str, Any]:
    """Layer name -> mean cell of ``key`` (``lpa``, ``gcs``, ``s_type``) over the per-seed analyses."""
    per_layer: dict[str, list[float | None]] = {}
    for a in analyses:
        for layer in (a or {}).get("layers", []):
            v = layer.get(key)
            per_layer.setdefault(layer["layer"], []).append(None if v is None else scale * v)
    return {name: common.mean_cell(vals) for name, vals in per_layer.items()}


def chosen_layer(stype: dict[str, Any], depth: int) -> int:
    """The action-expert layer of highest mean S_type (the last layer when none was measured)."""
    expert = {int(k.split(".")[1]): v["mean"] for k, v in stype.items() if k.startswith("expert.") and v}
    return max(expert, key=expert.get) if expert else depth - 1


def layer_table(
    title: str,
    rows: dict[str, dict[str, Any]],
    notes: list[str],
    ylabel: str,
    paper: dict[str, Any] | None = None,
) -> dict[str, Any]:
    columns: list[str] = []
    for cells in rows.values():
        columns += [c for c in cells if c not in columns]
    return {
        "title": title,
        "columns": columns,
        "rows": [{"label": k, "cells": v} for k, v in rows.items()],
        "notes": notes,
        "ylabel": ylabel,
        **({"paper": paper} if paper else {}),
    }


def run(argv: Sequence[str] | None = None) -> dict[str, Any]:
    args = common.parse_args(NAME, __doc__, argv)
    cfg, runner, seeds = common.setup(NAME, args)
    depth = int(cfg["expert_depth"])
    bad = [c for c in cfg["moa_layer_candidates"] if not 0 <= c < depth]
    if bad:
        raise common.ExperimentError(
            f"probing: moa_layer_candidates {bad} are outside the action expert's layers 0..{depth - 1}"
        )
    data = common.training_data(runner, cfg)
    heldout = common.heldout_data(runner, cfg)

    def trained(label: str, tokenizer: str, policy: list[str]) -> list[tuple[int, Any]]:
        out = []
        for seed in seeds:
            ckpt = common.train(
                runner,
                f"{label} seed {seed}",
                common.train_args(cfg, data, seed, tokenizer=tokenizer, policy=policy),
            )
            out.append((seed, ckpt))
        return out

    analyses: dict[str, list] = {}
    for tokenizer in cfg["tokenizers"]:
        analyses[tokenizer] = [
            common.analyze(runner, cfg, f"{tokenizer} seed {s}", c, heldout)
            for s, c in trained(tokenizer, tokenizer, [])
        ]
    no_moa = "gvla no MoA"
    analyses[no_moa] = [
        common.analyze(runner, cfg, f"{no_moa} seed {s}", c, heldout)
        for s, c in trained(no_moa, "gvla", ["--policy.ablation=no_moa"])
    ]
    stype_rows = {
        k: {n: v for n, v in layer_values(a, "s_type").items() if n.startswith("expert.")}
        for k, a in analyses.items()
    }
    chosen = chosen_layer(stype_rows[no_moa], depth)

    placement = {}
    for layer in cfg["moa_layer_candidates"]:
        policy = [] if layer == depth - 1 else [f"--policy.moa_layers=[{layer}]"]
        label = f"MoA at expert.{layer}"
        pe, evals = [], []
        for seed, ckpt in trained(label, "gvla", policy):
            a = common.analyze(runner, cfg, f"{label} seed {seed}", ckpt, heldout)
            pe.append((a or {}).get("pe", {}).get("overall"))
            evals.append(
                common.evaluate(runner, cfg, f"{label} seed {seed}", ckpt, cfg["eval_task"], cfg["grippers"])
            )
        s = stype_rows[no_moa].get(f"expert.{layer}")
        placement[label + (" (chosen)" if layer == chosen else "")] = {
            "S_type (no MoA)": s,
            "PE": common.mean_cell(pe),
            "SR": common.pool_sr(evals),
        }

    probe_tokenizers = {k: analyses[k] for k in cfg["tokenizers"]}
    split_note = "probe: gripper type, trained on the in-distribution grippers, tested on a held-out instance or episodes (analysis.json 'probe')"
    paper = json.loads((common.CONFIG_DIR / f"{NAME}.json").read_text())["paper"]
    tables = {
        "probing_lpa": layer_table(
            "LPA (%) of the gripper type per layer",
            {k: layer_values(a, "lpa", 100.0) for k, a in probe_tokenizers.items()},
            [split_note, "paper (gvla): 59 % at layer 0, 80 % at layer 12; low for noise / padding tokens"],
            "LPA (%)",
            paper=paper,
        ),
        "probing_gcs": layer_table(
            "GCS per layer (LPA true identity - LPA fixed identity)",
            {k: layer_values(a, "gcs") for k, a in probe_tokenizers.items()},
            [split_note],
            "GCS",
        ),
        "probing_stype": layer_table(
            "S_type per action-expert layer",
            stype_rows,
            [
                f"the MoA layer chosen by the no-MoA S_type: expert.{chosen}",
                "paper: S_type peaks at the last layer",
            ],
            "S_type",
        ),
        "probing_moa_layer": {
            "title": "MoA at the S_type-chosen layer vs the other layers",
            "columns": ["S_type (no MoA)", "PE", "SR"],
            "rows": [{"label": k, "cells": v} for k, v in placement.items()],
            "plot_columns": ["SR"],
            "ylabel": "success rate (%)",
            "notes": ["SR: seeds pooled, 95 % Wilson interval; PE, S_type: mean +- std over seeds"],
        },
    }
    summary = {"tables": list(tables), "chosen_layer": chosen}
    for name, table in tables.items():
        common.finish(runner, name, table, cfg, seeds)
    return summary


def main(argv: Sequence[str] | None = None) -> int:
    return common.main_wrapper(run, argv)


if __name__ == "__main__":
    sys.exit(main())
