"""The blind-gripper experiment: does knowing the gripper help where the gripper cannot be seen?

On a task where each gripper fails with the other's strategy (``configs/blind.json`` says which
and why), the demonstrations are recorded and the policies evaluated in the simulator's
blind-gripper mode (``miga-generate --hide_gripper=true``, ``--env.hide_gripper=true``): the
gripper is drawn by no camera, the wrist camera has one pose for every gripper and the state's
gripper dims are the same for every gripper. A policy then knows which gripper it drives only
through what it is told: GVLA's gripper tokens, the gripper description (``language``), or nothing
(``none``, ``padding``).

Per arm and training seed: ``lerobot-train`` on the blind training data, ``miga-benchmark`` on the
trained cells and on the zero-shot cells (an unseen instance of each trained type), ``gvla-analyze``
on a blind held-out split. The table gives per-gripper and pooled success rates (95 % Wilson), the
paired difference of each arm against ``none`` (training seeds x protocol episodes,
``experiments/stats.py``), the manipulation checks (padding's training gripper accuracy, the
controls' probe accuracy: near chance, or the blind mode leaks) and the contact modes of the
rollouts. The pre-registered expectations are in ``configs/blind.json``, written before any run,
and are copied into the table's notes with what the run measured.

``--single_gripper_references=true`` adds a diagnostic row: the baseline trained on each trained
gripper's demonstrations alone (same demonstrations per cell, steps and seeds) and evaluated on that
gripper, with the pooled baseline's paired difference against it. It separates "pooling the grippers
costs a blind policy" (the references well above the pooled arms: what knowing the gripper must
recover) from "the task is not learned at this budget" (the references as low as the pooled arms:
the experiment cannot show the effect).

    python -m experiments.blind --scale=mini --seeds=0,1,2
    python -m experiments.blind --scale=mini --seeds=0 --arms=none --single_gripper_references=true
"""

from __future__ import annotations

import json
import re
import sys
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from experiments import common
from experiments.table2 import merge_cells
from miga_cli import Names

NAME = "blind"
BLIND_DATA = ("--hide_gripper=true",)
BLIND_ENV = ("--env.hide_gripper=true",)


def logged_gripper_accuracy(log: Path) -> float | None:
    """The last ``gripper_acc`` that ``lerobot-train`` logged (the gripper head's type accuracy on the
    training batches of its last log period), or None when it logged none."""
    if not log.is_file():
        return None
    values = re.findall(r"(?<![\w/])gripper_acc:([-0-9.e]+)", log.read_text(errors="replace"))
    return float(values[-1]) if values else None


def mean_lpa(analysis: Mapping[str, Any] | None) -> float | None:
    """The probe accuracy of the gripper type, averaged over the analysed layers."""
    values = [layer.get("lpa") for layer in (analysis or {}).get("layers", [])]
    values = [float(v) for v in values if isinstance(v, int | float)]
    return sum(values) / len(values) if values else None


def reset_identity(
    task: str, grippers: Sequence[str], platform: str, image_size: int, seeds: Sequence[int]
) -> dict[str, Any]:
    """Whether a blind reset is the same observation for every gripper: for each seed, both cameras'
    RGB and depth and ``agent_pos`` of each gripper compared bit for bit with the first gripper's.
    What a policy sees before it acts then cannot tell the gripper, whatever it learns."""
    from miga_envs.env import MigaEnv

    differing = []
    for seed in seeds:
        first = None
        for gripper in grippers:
            env = MigaEnv(
                task=task,
                platform=platform,
                gripper=gripper,
                obs_type="rgbd",
                image_size=image_size,
                hide_gripper=True,
            )
            obs, _ = env.reset(seed=int(seed))
            env.close()
            flat = {"agent_pos": obs["agent_pos"]}
            flat.update({f"{k}.{cam}": obs[k][cam] for k in ("pixels", "depth") for cam in obs[k]})
            if first is None:
                first = flat
                continue
            differing += [
                f"seed {seed} {gripper} {k}" for k in flat if flat[k].tobytes() != first[k].tobytes()
            ]
    return {
        "task": task,
        "grippers": list(grippers),
        "seeds": [int(x) for x in seeds],
        "identical": not differing,
        "differing": differing,
    }


def check_manipulation(
    checks: Mapping[str, Any],
    train_acc: Mapping[str, Sequence[float | None]],
    lpa: Mapping[str, Sequence[float | None]],
) -> list[str]:
    """The pre-registered manipulation checks against what was measured: one line each, PASS / FAIL /
    not measured (a FAIL means the blind mode leaked and the run is not interpreted)."""
    out = []
    if "reset_identity" in checks:
        got = checks["reset_identity"]
        verdict = "PASS" if got["identical"] else "FAIL"
        out.append(
            f"{verdict}: a blind reset is the same observation for {', '.join(got['grippers'])} on seeds "
            f"{got['seeds']} (both cameras' RGB and depth, agent_pos, bit for bit)"
            + ("" if got["identical"] else f"; differing: {got['differing'][:6]}")
        )
    acc_max = float(checks["padding_train_gripper_accuracy_max"])
    acc = [a for a in train_acc.get("padding", []) if a is not None]
    behaviour = " (over every demonstration frame: reads the strategies' behaviour too, see the config)"
    if acc and checks.get("frames_include_behaviour"):
        out.append(f"reported: padding's training gripper accuracy {acc}{behaviour}")
    elif acc:
        verdict = "PASS" if max(acc) <= acc_max else "FAIL"
        out.append(f"{verdict}: padding's training gripper accuracy {acc} (max allowed {acc_max})")
    else:
        out.append("not measured: padding's training gripper accuracy (no padding arm or no log)")
    lpa_max = float(checks["control_lpa_max"])
    for arm in ("none", "padding"):
        vals = [v for v in lpa.get(arm, []) if v is not None]
        if vals and checks.get("frames_include_behaviour"):
            out.append(f"reported: {arm}'s mean probe accuracy of the gripper type {vals}{behaviour}")
        elif vals:
            verdict = "PASS" if max(vals) <= lpa_max else "FAIL"
            out.append(
                f"{verdict}: {arm}'s mean probe accuracy of the gripper type {vals} (max allowed {lpa_max})"
            )
        else:
            out.append(f"not measured: {arm}'s probe accuracy")
    return out


@dataclass
class BlindConfig(common.DriverConfig):
    """The flags of the blind-gripper driver."""

    # arms to run, e.g. gvla,none (a pilot); None: the scale's (configs/blind.json: all four at mini)
    arms: Names | None = None
    # also train the baseline arm on each trained gripper's demonstrations alone (same steps, same
    # seeds) and evaluate it on that gripper: what a policy reaches when it never has to tell the
    # grippers apart, the ceiling that knowing the gripper could recover
    single_gripper_references: bool = False


def run(argv: Sequence[str] | None = None) -> dict[str, Any]:
    args = common.parse_args(NAME, __doc__, argv, BlindConfig)
    cfg, runner, seeds = common.setup(NAME, args)
    own = json.loads((common.CONFIG_DIR / f"{NAME}.json").read_text())
    arms = list(args.arms or cfg.get("arms") or own["arms"])
    if unknown := sorted(set(arms) - set(own["arms"])):
        raise common.ExperimentError(f"--arms {unknown}: valid: {', '.join(own['arms'])}")
    baseline = own["baseline"]
    if baseline not in arms:
        raise common.ExperimentError(f"configs/{NAME}.json: the baseline {baseline!r} is not an arm ({arms})")
    trained, zero_shot = list(cfg["grippers"]), list(cfg["zero_shot"])
    if cfg.get("dataset_override"):
        data = (cfg["dataset_repo_id"], Path(cfg["dataset_override"]))
    else:
        data = common.generate(
            runner,
            cfg,
            "blind_train_data",
            cfg["tasks"],
            trained,
            cfg["episodes_per_cell"],
            0,
            extra=BLIND_DATA,
        )
    heldout = common.generate(
        runner,
        cfg,
        "blind_heldout_data",
        cfg["tasks"],
        trained + zero_shot,
        max(1, int(cfg["heldout_episodes"])),
        1,
        failure_rate=0.0,
        extra=BLIND_DATA,
    )
    # the probe is tested on an instance no arm was trained on (the paper's LPA), so an arm that
    # learned "which instance" rather than "which type" gains nothing
    probe = [f"--probe_holdout={zero_shot[0]}"] if zero_shot else []
    results: dict[str, dict[str, list]] = {"trained": {}, "zero_shot": {}}
    episodes: dict[str, dict[str, list]] = {"trained": {}, "zero_shot": {}}
    train_acc: dict[str, list[float | None]] = {}
    analyses: dict[str, list[dict[str, Any] | None]] = {}
    strategies: dict[str, dict[str, dict[str, int]]] = {}
    for arm in arms:
        traces: dict[str, list] = {}
        for split in results:
            results[split][arm], episodes[split][arm] = [], []
        train_acc[arm], analyses[arm] = [], []
        for seed in seeds:
            # padding gets the gripper head as the manipulation check: it classifies the gripper type
            # from its image features alone, which a blind mode that works leaves at chance
            policy = ["--policy.use_gripper_head=true"] if arm == "padding" else []
            targs = common.train_args(cfg, data, seed, tokenizer=arm, policy=policy)
            ckpt = common.train(runner, f"{arm} seed {seed}", targs)
            log = ckpt.parents[2].with_suffix(".log")  # <store>/train/<hash>.log beside the run folder
            train_acc[arm].append(logged_gripper_accuracy(log))
            for split, grippers in (("trained", trained), ("zero_shot", zero_shot)):
                got: dict[str, dict[int, bool]] = {}
                cells = common.evaluate(
                    runner,
                    cfg,
                    f"{arm} seed {seed} {split}",
                    ckpt,
                    cfg["eval_task"],
                    grippers,
                    extra=BLIND_ENV,
                    traces=traces,
                    episodes=got,
                )
                results[split][arm].append(cells)
                episodes[split][arm].append(got if cells is not None else None)
            analyses[arm].append(common.analyze(runner, cfg, f"{arm} seed {seed}", ckpt, heldout, probe))
        strategies[arm] = common.strategy_summary(traces)
    reference: dict[str, list] = {"cells": [], "episodes": []}
    if args.single_gripper_references:
        reference = single_gripper_references(runner, cfg, baseline, trained, seeds)
    columns, rows = (
        ([], [])
        if runner.incomplete
        else table_rows(arms, baseline, seeds, results, episodes, train_acc, analyses)
    )
    if args.single_gripper_references and not runner.incomplete:
        rows.append(reference_row(baseline, seeds, reference, episodes["trained"][baseline]))
        columns += [c for c in rows[-1]["cells"] if c not in columns]
    pre = own["preregistered"]
    manip = dict(pre["manipulation_checks"])
    if manip.get("reset_identity_seeds") and not args.dry_run:
        manip["reset_identity"] = reset_identity(
            cfg["eval_task"],
            trained + zero_shot,
            cfg["platforms"][0],
            int(cfg["image_size"]),
            manip["reset_identity_seeds"],
        )
    checks = (
        []
        if runner.incomplete
        else check_manipulation(manip, train_acc, {arm: [mean_lpa(a) for a in analyses[arm]] for arm in arms})
    )
    table = {
        "title": "Blind-gripper experiment: success rate (%) when the gripper is hidden from cameras and state",
        "columns": columns,
        "rows": rows,
        "ylabel": "success rate (%)",
        "plot_columns": [c for c in columns if c.startswith("SR ")],
        "notes": [
            f"task {cfg['eval_task']}, trained grippers {trained}, zero-shot {zero_shot}, on {cfg['platforms']}; "
            f"{cfg['episodes_per_cell']} blind demonstrations per cell, {cfg['steps']} steps at batch {cfg['batch_size']}",
            "SR cells: seeds pooled, 95 % Wilson interval (successes/episodes); Δ cells: the arm minus "
            f"{baseline} on the same episodes (paired by training seed, cell and protocol seed) [95 % two-level "
            "bootstrap] p = exact sign-flip test on the per-seed differences (floor 2/2^seeds)",
            "manipulation checks (pre-registered; a FAIL means the blind mode leaks the gripper): "
            + "; ".join(checks),
            "pre-registered expectations: " + " | ".join(pre["expected_signature"]),
            *common.strategy_notes(strategies),
        ],
        "strategies": strategies,
        "preregistered": pre,
        "manipulation_checks": checks,
        "reset_identity": manip.get("reset_identity"),
        # every protocol episode's outcome: split -> arm -> per training seed: cell -> protocol seed -> success
        "episodes": episodes,
        # the single-gripper references' outcomes (per training seed: cell -> protocol seed -> success)
        "reference_episodes": reference["episodes"],
    }
    common.finish(runner, NAME, table, cfg, seeds)
    return table


def trained_sr_cells(runs: Sequence[Mapping[str, list[bool]] | None]) -> dict[str, Any]:
    """SR per trained cell (seeds pooled) and over every trained cell, from per-seed cell outcomes."""
    cells: dict[str, Any] = {}
    merged = merge_cells(runs)
    for cell, outcomes in sorted(merged.items()):
        cells[f"SR {cell.split('__')[-1]}"] = common.sr_cell(sum(outcomes), len(outcomes))
    pooled = [o for outcomes in merged.values() for o in outcomes]
    cells["SR trained"] = common.sr_cell(sum(pooled), len(pooled)) if pooled else None
    return cells


def table_rows(
    arms: Sequence[str],
    baseline: str,
    seeds: Sequence[int],
    results: Mapping[str, Mapping[str, list]],
    episodes: Mapping[str, Mapping[str, list]],
    train_acc: Mapping[str, Sequence[float | None]],
    analyses: Mapping[str, Sequence[Mapping[str, Any] | None]],
) -> tuple[list[str], list[dict[str, Any]]]:
    """One row per arm: SR per trained cell, pooled, zero-shot; the paired Δ against ``baseline``;
    training gripper accuracy, probe accuracy, CAPD and GCS (mean +- std over seeds)."""
    columns: list[str] = []
    rows = []
    for arm in arms:
        cells: dict[str, Any] = trained_sr_cells(results["trained"][arm])
        zero = [o for outcomes in merge_cells(results["zero_shot"][arm]).values() for o in outcomes]
        cells["SR zero-shot"] = common.sr_cell(sum(zero), len(zero)) if zero else None
        if arm != baseline:
            for split, column in (("trained", "Δ trained"), ("zero_shot", "Δ zero-shot")):
                cells[f"{column} vs {baseline}"] = common.paired_cell(
                    episodes[split][arm], episodes[split][baseline], seeds, names=(arm, baseline)
                )
        cells["train gripper acc"] = common.mean_cell(train_acc[arm])
        cells["LPA (mean over layers)"] = common.mean_cell(mean_lpa(a) for a in analyses[arm])
        for column, key in (("CAPD", ("capd", "overall")), ("GCS", ("gcs", "mean"))):
            cells[column] = common.mean_cell(
                (a or {}).get(key[0], {}).get(key[1]) if isinstance((a or {}).get(key[0]), dict) else None
                for a in analyses[arm]
            )
        columns += [c for c in cells if c not in columns]
        rows.append({"label": arm, "cells": cells})
    return columns, rows


def single_gripper_references(
    runner: common.Runner, cfg: Mapping[str, Any], baseline: str, trained: Sequence[str], seeds: Sequence[int]
) -> dict[str, list]:
    """Per training seed, the baseline trained and evaluated on each trained gripper alone (blind,
    the same number of demonstrations per cell, steps and protocol episodes as the pooled arms);
    returns per seed the merged cells and episodes of every gripper's own policy."""
    out: dict[str, list] = {"cells": [], "episodes": []}
    data = {
        g: common.generate(
            runner,
            cfg,
            f"blind_train_data_{g}",
            cfg["tasks"],
            [g],
            cfg["episodes_per_cell"],
            0,
            extra=BLIND_DATA,
        )
        for g in trained
    }
    for seed in seeds:
        cells: dict[str, list] | None = {}
        got: dict[str, dict[int, bool]] = {}
        for g in trained:
            ckpt = common.train(
                runner,
                f"{baseline} on {g} alone, seed {seed}",
                common.train_args(cfg, data[g], seed, tokenizer=baseline),
            )
            one = common.evaluate(
                runner,
                cfg,
                f"{baseline} on {g} alone, seed {seed}",
                ckpt,
                cfg["eval_task"],
                [g],
                extra=BLIND_ENV,
                episodes=got,
            )
            cells = None if one is None or cells is None else {**cells, **one}
        out["cells"].append(cells)
        out["episodes"].append(got if cells is not None else None)
    return out


def reference_row(
    baseline: str, seeds: Sequence[int], reference: Mapping[str, list], pooled_episodes: Sequence[Any]
) -> dict[str, Any]:
    """The row of the single-gripper references: SR per cell and pooled, and the pooled baseline's
    paired difference against them (negative: pooling the grippers cost the baseline that much)."""
    cells = trained_sr_cells(reference["cells"])
    cells[f"Δ trained vs {baseline}"] = common.paired_cell(
        reference["episodes"], pooled_episodes, seeds, names=("one gripper per policy", baseline)
    )
    return {"label": f"{baseline}, one gripper per policy (reference)", "cells": cells}


def main(argv: Sequence[str] | None = None) -> int:
    return common.main_wrapper(run, argv)


if __name__ == "__main__":
    sys.exit(main())
