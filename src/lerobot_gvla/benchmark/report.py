"""``python -m lerobot_gvla.benchmark.report``: the main job's ``report.md`` from its runs' outputs.

    python -m lerobot_gvla.benchmark.report --out=outputs/main --runs=gvla,baseline \
        --note="tiny GVLA vs its backbone" --note="20 episodes per cell"

For each run it reads ``<out>/eval_<run>/benchmark.json`` (miga-benchmark's roll-up) and, when
present, ``<out>/analysis_<run>/analysis.json`` (gvla-analyze), and writes ``<out>/report.md``: one
table with the success rate per (category x gripper type) and overall with 95 % Wilson intervals,
PE and CAPD, then links to the plots.
"""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from miga_cli import Names, parse

from .rollup import _cell_md

PROG = "python -m lerobot_gvla.benchmark.report"


def _load(path: Path) -> dict[str, Any] | None:
    return json.loads(path.read_text()) if path.is_file() else None


def _num(x: Any) -> str:
    return "-" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.4f}"


def build_report(out: Path, runs: list[str], notes: list[str] | None = None) -> str:
    """The Markdown of the report (see the module docstring)."""
    rolled = {run: _load(out / f"eval_{run}" / "benchmark.json") for run in runs}
    analyses = {run: _load(out / f"analysis_{run}" / "analysis.json") for run in runs}
    columns = sorted({k for r in rolled.values() if r for k in r["category_x_gripper_type"]})
    lines = ["# Main job report", ""]
    lines += [f"- {n}" for n in notes or []]
    lines += [
        "",
        "Success rate in %, [95 % Wilson interval], (evaluation episodes) per category / gripper type; "
        "PE: mean absolute action error over the chunk on the held-out split; CAPD: change of the "
        "predicted chunk when only the gripper identity changes (0 by construction for a policy that "
        "reads no gripper identity).",
        "",
        "| Run | " + " | ".join(columns) + " | Overall | PE | CAPD |",
        "|---|" + "---|" * (len(columns) + 3),
    ]
    for run in runs:
        r, a = rolled[run], analyses[run]
        cells = [_cell_md(r["category_x_gripper_type"].get(c)) if r else "not evaluated" for c in columns]
        overall = _cell_md(r["overall"]) if r else "not evaluated"
        pe = _num(a["pe"]["overall"]) if a else "not analysed"
        capd = _num(a["capd"]["overall"]) if a else "not analysed"
        lines.append(f"| {run} | " + " | ".join(cells) + f" | {overall} | {pe} | {capd} |")
    lines += ["", "## Plots", ""]
    for run in runs:
        for rel in (
            f"eval_{run}/benchmark.png",
            *(f"analysis_{run}/{p}" for p in _pngs(out / f"analysis_{run}")),
        ):
            if (out / rel).is_file():
                lines.append(f"![{run}: {Path(rel).stem}]({rel})")
    lines += ["", "Per-run details: `eval_<run>/benchmark.md`, `analysis_<run>/summary.md`.", ""]
    return "\n".join(lines)


def _pngs(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.glob("*.png")) if folder.is_dir() else []


@dataclass
class ReportConfig:
    """The flags of the main job's report."""

    # the main job's output folder (holds eval_<run>/ and analysis_<run>/; report.md goes here)
    out: str = ""
    # run names, e.g. gvla,baseline (also: --runs gvla baseline)
    runs: Names | None = None
    # a line to add under the title; repeat the flag for several lines
    note: list[str] = field(default_factory=list)

    def __post_init__(self) -> None:
        if not self.out:
            raise ValueError("--out is required: the main job's output folder, e.g. --out=outputs/main")
        if not self.runs:
            raise ValueError("--runs is required: the run names, e.g. --runs=gvla,baseline")


def parse_args(argv: Sequence[str] | None = None) -> ReportConfig:
    """The report's command line as its config (exit code 2 with one line for a bad value)."""
    return parse(ReportConfig, argv, prog=PROG, description=__doc__)


def main(argv: list[str] | None = None) -> None:
    args = parse_args(argv)
    out = Path(args.out)
    if not out.is_dir():
        print(
            f"{PROG}: error: --out={args.out}: no such folder (the main job's output folder)", file=sys.stderr
        )
        raise SystemExit(2)
    text = build_report(out, args.runs, args.note)
    (out / "report.md").write_text(text)
    print(f"report: {out / 'report.md'}")


if __name__ == "__main__":
    main()
