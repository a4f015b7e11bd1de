"""Adaptation: few-shot on a held-out task (same gripper / unseen gripper / mixed grippers), zero-shot
on novel object variants.

Per arm (``gvla``, and the gripper-agnostic ``none``) and training seed, a base checkpoint is
trained on the shared training dataset (which has no episode of ``new_task``). Per scenario, a few
demonstrations of ``new_task`` with the scenario's grippers are generated (seed 3); each base
checkpoint is fine-tuned on them (``--policy.init_from``, the whole network; a gripper unseen in
training is also named in ``--policy.adapt_instances`` for ``gvla``) and evaluated on ``new_task``
with those grippers. Zero-shot: the base checkpoints, untouched, on the evaluation task's ``novel``
object variant (``--env.variant=novel``), which no training data come from.

    python -m experiments.adaptation --scale=mini --seeds=0,1,2
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from typing import Any

from experiments import common

NAME = "adaptation"
ARM_LABELS = {"gvla": "GVLA", "none": "gripper-agnostic (none)"}


def run(argv: Sequence[str] | None = None) -> dict[str, Any]:
    args = common.parse_args(NAME, __doc__, argv)
    cfg, runner, seeds = common.setup(NAME, args)
    import miga_envs

    known = {t["name"] for t in miga_envs.list_tasks()}
    if cfg["new_task"] not in known:
        raise common.ExperimentError(
            f"adaptation: new_task {cfg['new_task']!r} is not a task; known: {sorted(known)}"
        )
    if cfg["new_task"] in cfg["tasks"]:
        raise common.ExperimentError(
            f"adaptation: new_task {cfg['new_task']!r} is one of the training tasks {cfg['tasks']}: it must be held out"
        )
    for arm in cfg["arms"]:
        if arm not in ARM_LABELS:
            raise common.ExperimentError(f"adaptation: arm {arm!r}; valid: {', '.join(ARM_LABELS)}")
    data = common.training_data(runner, cfg)
    base = {
        arm: [
            (s, common.train(runner, f"{arm} seed {s}", common.train_args(cfg, data, s, tokenizer=arm)))
            for s in seeds
        ]
        for arm in cfg["arms"]
    }
    rows = []
    strategies: dict[str, dict[str, dict[str, int]]] = {}
    for scenario, grippers in cfg["scenarios"].items():
        sdata = common.generate(
            runner,
            cfg,
            f"few_shot {scenario}",
            [cfg["new_task"]],
            grippers,
            cfg["few_shot_episodes"],
            seed=3,
            failure_rate=0.0,
        )
        unseen = [g for g in grippers if g not in cfg["grippers"]]
        cells = {}
        for arm in cfg["arms"]:
            policy = [f"--policy.adapt_instances=[{','.join(unseen)}]"] if unseen and arm == "gvla" else []
            evals, traces = [], {}
            for seed, ckpt in base[arm]:
                label = f"{arm} -> {scenario} seed {seed}"
                aargs = common.adapt_args(cfg, ckpt, sdata, seed, steps=cfg["adapt_steps"], policy=policy)
                adapted = common.train(runner, label, aargs)
                evals.append(
                    common.evaluate(runner, cfg, label, adapted, cfg["new_task"], grippers, traces=traces)
                )
            cells[ARM_LABELS[arm]] = common.pool_sr(evals)
            strategies[f"{ARM_LABELS[arm]} -> {scenario}"] = common.strategy_summary(traces)
        rows.append({"label": f"{scenario} ({cfg['new_task']}: {', '.join(grippers)})", "cells": cells})
    cells = {}
    for arm in cfg["arms"]:
        evals, traces = [], {}
        for seed, ckpt in base[arm]:
            evals.append(
                common.evaluate(
                    runner,
                    cfg,
                    f"{arm} novel seed {seed}",
                    ckpt,
                    cfg["eval_task"],
                    cfg["grippers"],
                    extra=["--env.variant=novel"],
                    traces=traces,
                )
            )
        cells[ARM_LABELS[arm]] = common.pool_sr(evals)
        strategies[f"{ARM_LABELS[arm]} novel objects"] = common.strategy_summary(traces)
    rows.append({"label": "zero-shot novel objects", "cells": cells})
    table = {
        "title": f"Adaptation: SR (%) after {cfg['adapt_steps']} fine-tuning steps on {cfg['few_shot_episodes']} demonstrations per cell",
        "columns": [ARM_LABELS[a] for a in cfg["arms"]],
        "rows": rows,
        "ylabel": "success rate (%)",
        "notes": [
            f"base checkpoints: trained on {cfg['tasks']} x {cfg['grippers']}; new task {cfg['new_task']} held out",
            "SR: seeds pooled, 95 % Wilson interval, (successes/episodes)",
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
