"""Table 4: ablations of GVLA: PE, and the success rate after adapting to a held-out gripper instance.

Per ablation (``full`` = none, else ``--policy.ablation=<name>``) and training seed:

1. ``lerobot-train`` on the shared training dataset (which has no episode of the held-out
   instances), ``gvla-analyze`` on the held-out split -> PE;
2. per held-out instance: ``miga-generate`` a few demonstrations of it (seed 2), then
   ``lerobot-train --policy.init_from=<1's checkpoint> --policy.adapt_instances=[<instance>]
   --policy.train_mode=gripper`` (only the gripper prompts, routers, adapters and head learn);
3. ``miga-benchmark`` of the adapted checkpoint on that instance -> adaptation SR (seeds pooled);
4. the 0-step reference: the same adaptation run for one step at learning rate 0, which changes
   no weight, so it is the adapted initialisation itself (the new instance's prompt rows the mean
   of the trained same-type rows, the base checkpoint's normaliser), evaluated the same way.

The ``none`` arm (the gripper-agnostic backbone, ``--policy.gripper_tokenizer=none``) has no gripper
parameters to adapt: its 0-step reference is the base checkpoint itself on the new instance, and
its adaptation fine-tunes the whole model (``--policy.train_mode=full``) on the same demonstrations
for the same steps.

    python -m experiments.table4 --scale=mini --seeds=0,1,2
"""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence
from typing import Any

from experiments import common

NAME = "table4"


def ablation_label(ablation: str) -> str:
    """The table's row label of a GVLA ablation (``full`` or a ``GVLAConfig.ABLATIONS`` name)."""
    return "GVLA (full)" if ablation == "full" else f"w/o {ablation.removeprefix('no_')}"


def run(argv: Sequence[str] | None = None) -> dict[str, Any]:
    args = common.parse_args(NAME, __doc__, argv)
    cfg, runner, seeds = common.setup(NAME, args)
    from miga_taxonomy import default_taxonomy

    tax = default_taxonomy()
    for inst in cfg["heldout_instances"]:
        tax.instance(inst)  # a TaxonomyError naming the known instances
        if inst in cfg["grippers"]:
            raise common.ExperimentError(
                f"table4: held-out instance {inst!r} is among the training grippers {cfg['grippers']}; "
                "remove it from 'grippers' in experiments/configs/table4.json"
            )
    data = common.training_data(runner, cfg)
    heldout = common.heldout_data(runner, cfg)
    adapt_data = {
        inst: common.generate(
            runner,
            cfg,
            f"adapt_data {inst}",
            cfg["tasks"],
            [inst],
            cfg["adapt_episodes"],
            seed=2,
            failure_rate=0.0,
        )
        for inst in cfg["heldout_instances"]
    }
    rows = []
    # label -> instance -> per seed: cell -> protocol seed -> success (pairs an ablation with the full model)
    episodes: dict[str, dict[str, list]] = {}
    strategies: dict[str, dict[str, dict[str, int]]] = {}
    zero_step = bool(cfg.get("zero_step_reference", True))
    for ablation in cfg["ablations"]:
        gripper_agnostic = ablation == "none"
        if gripper_agnostic:
            policy, tokenizer, label = [], "none", "none (gripper-agnostic)"
        else:
            policy = [] if ablation == "full" else [f"--policy.ablation={ablation}"]
            tokenizer = "gvla"
            label = ablation_label(ablation)
        analyses, evals = [], {inst: [] for inst in cfg["heldout_instances"]}
        evals0: dict[str, list] = {inst: [] for inst in cfg["heldout_instances"]}
        episodes[label] = {inst: [] for inst in cfg["heldout_instances"]}
        traces: dict[str, list] = {}
        for seed in seeds:
            ckpt = common.train(
                runner,
                f"{label} seed {seed}",
                common.train_args(cfg, data, seed, tokenizer=tokenizer, policy=policy),
            )
            analyses.append(common.analyze(runner, cfg, f"{label} seed {seed}", ckpt, heldout))
            for inst, idata in adapt_data.items():
                how = (
                    ["--policy.train_mode=full"]
                    if gripper_agnostic
                    else [f"--policy.adapt_instances=[{inst}]", "--policy.train_mode=gripper"]
                )
                aargs = common.adapt_args(cfg, ckpt, idata, seed, steps=cfg["adapt_steps"], policy=how)
                adapted = common.train(runner, f"{label} -> {inst} seed {seed}", aargs)
                seed_episodes: dict[str, dict[int, bool]] = {}
                evals[inst].append(
                    common.evaluate(
                        runner,
                        cfg,
                        f"{label} -> {inst} seed {seed}",
                        adapted,
                        cfg["eval_task"],
                        [inst],
                        traces=traces,
                        episodes=seed_episodes,
                    )
                )
                episodes[label][inst].append(seed_episodes if evals[inst][-1] is not None else None)
                if zero_step:
                    if gripper_agnostic:  # nothing gripper-specific to initialise: the base itself
                        start = ckpt
                    else:  # one step at learning rate 0 changes no weight: the initialisation itself
                        zargs = common.adapt_args(cfg, ckpt, idata, seed, steps=1, policy=how, lr=0.0)
                        start = common.train(runner, f"{label} -> {inst} seed {seed} (0 steps)", zargs)
                    evals0[inst].append(
                        common.evaluate(
                            runner,
                            cfg,
                            f"{label} -> {inst} seed {seed} (0 steps)",
                            start,
                            cfg["eval_task"],
                            [inst],
                        )
                    )
        strategies[label] = common.strategy_summary(traces)
        cells: dict[str, Any] = {
            "PE": common.mean_cell((a or {}).get("pe", {}).get("overall") for a in analyses)
        }
        for inst in cfg["heldout_instances"]:
            if zero_step:
                cells[f"0-step SR {inst}"] = common.pool_sr(evals0[inst])
            cells[f"adapt SR {inst}"] = common.pool_sr(evals[inst])
        rows.append({"label": label, "cells": cells})
    # each ablation against the full model, on the same adaptation episodes: the ablation minus full
    full = "GVLA (full)"
    deltas = [f"Δ adapt SR {i} vs full" for i in cfg["heldout_instances"]] if full in episodes else []
    for row in rows:
        if full in episodes and row["label"] != full:
            for inst, column in zip(cfg["heldout_instances"], deltas, strict=True):
                row["cells"][column] = common.paired_cell(
                    episodes[row["label"]][inst], episodes[full][inst], seeds, names=(row["label"], full)
                )
    paper = json.loads((common.CONFIG_DIR / f"{NAME}.json").read_text())["paper"]
    first = f"adapt SR {cfg['heldout_instances'][0]}"
    table = {
        "title": "Table 4: ablations (PE on the held-out split; SR (%) after adapting to a held-out gripper)",
        "columns": [
            "PE",
            *[f"0-step SR {i}" for i in cfg["heldout_instances"] if zero_step],
            *[f"adapt SR {i}" for i in cfg["heldout_instances"]],
            *deltas,
        ],
        "rows": rows,
        "plot_columns": ["PE", *[f"adapt SR {i}" for i in cfg["heldout_instances"]]],
        "separate_axes": True,
        "ylabel": "success rate (%)",
        "paper": {
            "GVLA (paper)": {first: paper["full"]["adapt_sr"]},
            "w/o a component (paper, range)": {first: paper["ablations (range)"]["adapt_sr"]},
        },
        "notes": [
            f"adaptation: {cfg['adapt_episodes']} demonstrations per (task, platform) of each held-out instance, "
            f"{cfg['adapt_steps']} steps of --policy.train_mode=gripper from each ablation's checkpoint "
            "(the none arm: --policy.train_mode=full, the whole model, as it has no gripper parameters)",
            "0-step SR: the adapted initialisation before any step (one step at learning rate 0; the none "
            "arm: its base checkpoint), on the same protocol episodes",
            "SR: seeds pooled, 95 % Wilson interval, (successes/episodes); PE: mean +- std over seeds",
            "Δ cells: the ablation minus GVLA (full) on the same adaptation episodes (paired by training "
            "seed, cell and protocol seed), success-rate points [95 % two-level bootstrap over training "
            "seeds, then episodes] p = exact sign-flip test on the per-seed differences (floor "
            "2/2^seeds); experiments/stats.py",
            *common.strategy_notes(strategies),
        ],
        "strategies": strategies,
    }
    common.finish(runner, NAME, table, cfg, seeds)
    return table


def main(argv: Sequence[str] | None = None) -> int:
    return common.main_wrapper(run, argv)


if __name__ == "__main__":
    sys.exit(main())
