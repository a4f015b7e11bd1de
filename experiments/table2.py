"""Table 2: GVLA vs its gripper-agnostic backbone (``--policy.gripper_tokenizer=none``) on pi0.5 and pi0.

Per backbone and training seed: ``lerobot-train`` GVLA and the baseline on the shared training
dataset, ``miga-benchmark`` each on the scale's evaluation selection. The table pools the episodes
of every seed per category and gripper type (95 % Wilson intervals) and gives Avg (the mean of the
category rates, as in the paper) as mean +- std over seeds.

``--learning_curve`` also evaluates every intermediate checkpoint of each run (``--save_freq``
steps apart) and writes ``table2_curve``: the pooled success rate of each arm at each saved step,
which tells whether a budget has stopped paying.

    python -m experiments.table2 --scale=mini --seeds=0,1,2 [--learning_curve]
"""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from experiments import common
from miga_cli import Names

NAME = "table2"
ARMS = (("gvla", "GVLA-{b}"), ("none", "{b}"))
BACKBONE_NAMES = {"pi05": "pi0.5", "pi0": "pi0"}


def merge_cells(runs: Sequence[dict[str, list[bool]] | None]) -> dict[str, list[bool]]:
    """Cell -> the episodes of every run (seeds pooled)."""
    merged: dict[str, list[bool]] = {}
    for cells in runs:
        for name, outcomes in (cells or {}).items():
            merged.setdefault(name, []).extend(outcomes)
    return merged


def cell_groups(cells: Sequence[str]) -> dict[str, tuple[str, str]]:
    """Cell name -> (category, gripper type), as :func:`rollup` groups them."""
    import miga_envs
    from lerobot_gvla.benchmark.protocol import parse_cell_name
    from miga_taxonomy import default_taxonomy

    categories = {t["name"]: t["category"] for t in miga_envs.list_tasks()}
    tax = default_taxonomy()
    out = {}
    for cell in cells:
        task, _, gripper = parse_cell_name(cell)
        out[cell] = (categories[task], tax.type_of(gripper))
    return out


def paired_cells(
    arm: Sequence[dict[str, dict[int, bool]] | None],
    baseline: Sequence[dict[str, dict[int, bool]] | None],
    seeds: Sequence[int],
    names: tuple[str, str],
) -> dict[str, Any]:
    """The ``Δ`` cells of one arm against its baseline: ``Δ Pooled`` always, ``Δ <Category>`` and
    ``Δ type:<t>`` where the evaluation has more than one (with one they repeat ``Δ Pooled``)."""
    cells: dict[str, Any] = {"Δ Pooled": common.paired_cell(arm, baseline, seeds, names=names)}
    groups = cell_groups(sorted({c for run in arm if run for c in run}))
    for level in (0, 1):  # 0: category, 1: gripper type
        values = sorted({g[level] for g in groups.values()})
        if len(values) < 2:
            continue
        for value in values:
            column = f"Δ {value.capitalize()}" if level == 0 else f"Δ type:{value}"
            cells[column] = common.paired_cell(
                arm, baseline, seeds, lambda c, lv=level, v=value: groups[c][lv] == v, names=names
            )
    return cells


def table_rows(
    results: dict[str, list[dict[str, list[bool]] | None]],
    episodes: dict[str, list[dict[str, dict[int, bool]] | None]] | None = None,
    seeds: Sequence[int] = (),
    baselines: dict[str, str] | None = None,
) -> tuple[list[str], list[dict[str, Any]]]:
    """Columns and rows of Table 2 from ``label -> per-seed cell successes``; with ``episodes``
    (``label -> per-seed cell -> protocol seed -> success``), ``seeds`` and ``baselines`` (``arm
    label -> its baseline's label``), each arm's row also gets its paired ``Δ`` cells."""
    from lerobot_gvla.benchmark.protocol import CATEGORY_COLUMNS
    from lerobot_gvla.benchmark.rollup import rollup

    rows, types, deltas = [], set(), {}
    for label, runs in results.items():
        merged = merge_cells(runs)
        cells: dict[str, Any] = {}
        if merged:
            pooled = rollup(merged)
            for cat in CATEGORY_COLUMNS:
                c = pooled["category"].get(cat)
                cells[cat.capitalize()] = common.sr_cell(c["successes"], c["n"]) if c else None
            cells["Avg"] = common.mean_cell(
                100 * rollup(r)["table2"]["rows"]["all"]["avg"] for r in runs if r
            )
            cells["Pooled"] = common.sr_cell(pooled["overall"]["successes"], pooled["overall"]["n"])
            for gtype, c in pooled["gripper_type"].items():
                types.add(gtype)
                cells[f"type:{gtype}"] = common.sr_cell(c["successes"], c["n"])
        base = (baselines or {}).get(label)
        if episodes is not None and base is not None and merged:
            paired = paired_cells(episodes[label], episodes[base], seeds, (label, base))
            deltas.update(dict.fromkeys(paired))
            cells.update(paired)
        rows.append({"label": label, "cells": cells})
    columns = (
        [c.capitalize() for c in CATEGORY_COLUMNS]
        + ["Avg", "Pooled"]
        + [f"type:{t}" for t in sorted(types)]
        + list(deltas)
    )
    return columns, rows


def curve_rows(
    curve: dict[str, dict[int, list[dict[str, list[bool]] | None]]],
) -> tuple[list[str], list[dict[str, Any]]]:
    """Columns (``step N``) and rows of the learning curve from ``label -> step -> per-seed cell
    successes``: each cell pools every seed's episodes of every cell at that step."""
    steps = sorted({step for per_step in curve.values() for step in per_step})
    rows = []
    for label, per_step in curve.items():
        cells: dict[str, Any] = {}
        for step, runs in per_step.items():
            cells[f"step {step}"] = common.pool_sr(runs)
        rows.append({"label": label, "cells": cells})
    return [f"step {s}" for s in steps], rows


@dataclass
class Table2Config(common.DriverConfig):
    """The flags of the Table 2 driver."""

    # backbones to compare, e.g. pi05,pi0; None: the scale's
    backbones: Names | None = None
    # also evaluate every intermediate checkpoint and write table2_curve (a bare --learning_curve means true)
    learning_curve: bool = False


def run(argv: Sequence[str] | None = None) -> dict[str, Any]:
    args = common.parse_args(NAME, __doc__, argv, Table2Config)
    if args.backbones and (unknown := sorted(set(args.backbones) - set(BACKBONE_NAMES))):
        raise common.ExperimentError(f"--backbones {unknown}: valid: {', '.join(BACKBONE_NAMES)}")
    cfg, runner, seeds = common.setup(NAME, args)
    backbones = list(args.backbones) if args.backbones else cfg["backbones"]
    data = common.training_data(runner, cfg)
    results: dict[str, list] = {}
    episodes: dict[str, list] = {}  # label -> per seed: cell -> protocol seed -> success
    baselines: dict[str, str] = {}  # GVLA-<b> -> <b>: the rows a paired difference compares
    curve: dict[str, dict[int, list]] = {}
    strategies: dict[str, dict[str, dict[str, int]]] = {}
    saved_steps = common.checkpoint_steps(cfg)
    for backbone in backbones:
        for tokenizer, fmt in ARMS:
            label = fmt.format(b=BACKBONE_NAMES[backbone])
            if tokenizer != "none":
                baselines[label] = ARMS[-1][1].format(b=BACKBONE_NAMES[backbone])
            results[label], episodes[label] = [], []
            traces: dict[str, list] = {}
            for seed in seeds:
                seed_episodes: dict[str, dict[int, bool]] = {}
                targs = common.train_args(cfg, data, seed, tokenizer=tokenizer, backbone=backbone)
                ckpt = common.train(runner, f"{label} seed {seed}", targs)
                final = common.evaluate(
                    runner,
                    cfg,
                    f"{label} seed {seed}",
                    ckpt,
                    cfg["eval_task"],
                    cfg["grippers"],
                    traces=traces,
                    episodes=seed_episodes,
                )
                results[label].append(final)
                episodes[label].append(seed_episodes if final is not None else None)
                if args.learning_curve:
                    per_step = curve.setdefault(label, {})
                    for step in saved_steps[:-1]:  # the last one is the run's own evaluation above
                        per_step.setdefault(step, []).append(
                            common.evaluate(
                                runner,
                                cfg,
                                f"{label} seed {seed} @ step {step}",
                                common.intermediate_checkpoint(ckpt, step, cfg["steps"]),
                                cfg["eval_task"],
                                cfg["grippers"],
                            )
                        )
                    per_step.setdefault(saved_steps[-1], []).append(final)
            strategies[label] = common.strategy_summary(traces)
    columns, rows = table_rows(results, episodes, seeds, baselines) if not runner.incomplete else ([], [])
    paper = json.loads((common.CONFIG_DIR / f"{NAME}.json").read_text())["paper"]
    table = {
        "title": "Table 2: success rate (%) of GVLA vs the gripper-agnostic backbone",
        "columns": columns,
        "rows": rows,
        "ylabel": "success rate (%)",
        "plot_columns": [c for c in columns if c in ("Flat", "Stacked", "Constrained", "Semantic", "Pooled")],
        "paper": {k: {"Avg": v["avg"]} for k, v in paper.items()},
        "notes": [
            f"training: {cfg['tasks']} x {cfg['grippers']} on {cfg['platforms']}, {cfg['episodes_per_cell']} "
            f"episodes per cell, {cfg['steps']} steps at batch {cfg['batch_size']}, backbone size {cfg['backbone_size']}",
            "category and gripper-type cells: seeds pooled, 95 % Wilson interval, (successes/episodes); "
            "Avg: mean of the category rates, mean +- std over seeds",
            "Δ cells: GVLA minus its backbone on the same episodes (paired by training seed, cell and "
            "protocol seed), success-rate points [95 % two-level bootstrap over training seeds, then "
            "episodes] p = exact sign-flip test on the per-seed differences (floor 2/2^seeds: 0.25 with "
            "3 seeds); experiments/stats.py",
            *common.strategy_notes(strategies),
        ],
        "strategies": strategies,
    }
    common.finish(runner, NAME, table, cfg, seeds)
    if args.learning_curve:
        columns, rows = curve_rows(curve) if not runner.incomplete else ([], [])
        table["curve"] = {
            "title": "Table 2 learning curve: success rate (%) at each saved checkpoint",
            "columns": columns,
            "rows": rows,
            "ylabel": "success rate (%)",
            "notes": [
                f"every checkpoint of each run ({cfg['steps']} steps, saved every "
                f"{saved_steps[0]}), evaluated as the final one: the same protocol seeds, "
                f"{cfg['eval']['n_episodes']} episodes per cell; seeds {list(seeds)} and cells pooled, "
                "95 % Wilson interval",
            ],
        }
        if not runner.incomplete:
            common.write_table(runner.out, f"{NAME}_curve", table["curve"])
    return table


def main(argv: Sequence[str] | None = None) -> int:
    return common.main_wrapper(run, argv)


if __name__ == "__main__":
    sys.exit(main())
