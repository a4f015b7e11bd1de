"""Table 4's adaptation with the code before and after the faithful-adaptation fix, on the same bases.

The "new" numbers are the table4 driver's own steps (``python -m experiments.table4 --scale=mini
--seeds=0 --steps=800``); the "old" ones are ``old_code_adaptation.sh``: the same 200-step
adaptation (and its 0-step reference) of each GVLA ablation's base checkpoint, run with the code of
54b3d0f^ (the new instance's prompt from the mean of every same-type vocabulary row, the normaliser
rebuilt from the 10 adaptation demos), then evaluated with today's ``miga-benchmark`` on the same
protocol episodes. Writes ``old_vs_new.json`` (every episode's outcome, both codes) and
``old_vs_new.md`` beside this file.

    python docs/results/table4_800_seed0_2026-12-25/old_vs_new.py \
        --run=outputs/experiments/mini/table4/run.json --old=outputs/experiments/old_adapt
"""

from __future__ import annotations

import json
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from experiments.table4 import ablation_label

from experiments import common, stats
from miga_cli import parse

HERE = Path(__file__).resolve().parent
#: the GVLA ablations old_code_adaptation.sh adapted (its folder names), in the table's order
ABLATIONS = (
    "full",
    "no_platform_prompt",
    "no_type_prompt",
    "no_instance_prompt",
    "no_moa",
    "no_moa_gripper",
    "no_moa_platform",
)
INSTANCE = "robotiq_2f85"
EVAL_SEED = 1000
#: old_code_adaptation.sh's steps per ablation, each with its log
OLD_STEPS = ("adapt", "eval_adapt", "zero", "eval_zero")


@dataclass
class CompareConfig:
    # the table4 driver's run.json (its steps name the evaluation folders of the new code)
    run: Path = Path("outputs/experiments/mini/table4/run.json")
    # old_code_adaptation.sh's output folder: <ablation>/eval_adapt and <ablation>/eval_zero
    old: Path = Path("outputs/experiments/old_adapt")


def _wall_s(log: Path) -> float | None:
    """The wall time ``/usr/bin/time -f '%e s'`` wrote as the log's last line (None: no such log)."""
    if not log.is_file():
        return None
    last = log.read_text(errors="replace").strip().splitlines()[-1]
    return float(last.split()[0]) if last.endswith(" s") else None


def _episodes(folder: Path | None) -> dict[str, dict[int, bool]] | None:
    info = None if folder is None else common.read_json(folder / "eval_info.json")
    return None if info is None else common.cell_episodes(info, EVAL_SEED)


def _new_eval_dirs(run: dict[str, Any]) -> dict[str, Path]:
    return {
        s["label"]: Path(s["dir"])
        for s in run["steps"]
        if s["kind"] == "eval" and s.get("status") != "planned"
    }


def compare(cfg: CompareConfig) -> dict[str, Any]:
    run = json.loads(cfg.run.read_text())
    new_dirs = _new_eval_dirs(run)
    rows = []
    for ablation in ABLATIONS:
        label = ablation_label(ablation)
        new = {
            "adapt": _episodes(new_dirs.get(f"{label} -> {INSTANCE} seed 0")),
            "zero": _episodes(new_dirs.get(f"{label} -> {INSTANCE} seed 0 (0 steps)")),
        }
        old = {kind: _episodes(cfg.old / ablation / f"eval_{kind}") for kind in ("adapt", "zero")}
        row: dict[str, Any] = {
            "label": label,
            "episodes": {"new": new, "old": old},
            "old_wall_s": {step: _wall_s(cfg.old / ablation / f"{step}.log") for step in OLD_STEPS},
            "cells": {},
        }
        for code, eps in (("old", old), ("new", new)):
            for kind, name in (("zero", "0-step SR"), ("adapt", "adapt SR")):
                outcomes = None if eps[kind] is None else {c: list(e.values()) for c, e in eps[kind].items()}
                row["cells"][f"{name} {code}"] = common.pool_sr([outcomes])
        for kind, name in (("zero", "Δ 0-step new - old"), ("adapt", "Δ adapt new - old")):
            if new[kind] is not None and old[kind] is not None:
                row["cells"][name] = stats.paired_difference(
                    stats.keyed_outcomes({0: new[kind]}),
                    stats.keyed_outcomes({0: old[kind]}),
                    names=(f"{label} new", f"{label} old"),
                )
        rows.append(row)
    columns = [
        "0-step SR old",
        "0-step SR new",
        "adapt SR old",
        "adapt SR new",
        "Δ 0-step new - old",
        "Δ adapt new - old",
    ]
    return {"instance": INSTANCE, "eval_seed": EVAL_SEED, "columns": columns, "rows": rows}


def _cell_text(cell: Any) -> str:
    # one training seed: the seed-level sign-flip p is 1 by construction, so the episode-level test
    # on the 20 pairs (valid for these trained networks only) is the one shown
    if isinstance(cell, dict) and "diff" in cell:
        lo, hi = cell["ci"]
        return f"{cell['diff']:+.1f} [{lo:+.1f}, {hi:+.1f}] p_episodes={cell['p_episodes']:.2g}"
    return common.format_cell(cell)


def to_markdown(result: dict[str, Any]) -> str:
    head = "| | " + " | ".join(result["columns"]) + " |"
    lines = [head, "|" + "---|" * (len(result["columns"]) + 1)]
    for row in result["rows"]:
        cells = [_cell_text(row["cells"].get(c)) for c in result["columns"]]
        lines.append(f"| {row['label']} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    cfg = parse(CompareConfig, argv, prog="old_vs_new.py", description=__doc__)
    result = compare(cfg)
    (HERE / "old_vs_new.json").write_text(json.dumps(result, indent=1, default=str) + "\n")
    (HERE / "old_vs_new.md").write_text(to_markdown(result))
    print(to_markdown(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
