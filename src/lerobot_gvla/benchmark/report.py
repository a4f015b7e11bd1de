"""``python -m lerobot_gvla.benchmark.report``: the main job's ``report.md`` from its runs' outputs.

    python -m lerobot_gvla.benchmark.report --out outputs/main --runs gvla baseline

For each run it reads ``<out>/eval_<run>/benchmark.json`` (miga-benchmark's roll-up) and, when
present, ``<out>/analysis_<run>/analysis.json`` (gvla-analyze), and writes ``<out>/report.md``: one
table with the success rate per (category x gripper type) and overall with 95 % Wilson intervals,
PE and CAPD, then links to the plots.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import Any

from .rollup import _cell_md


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


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True, help="the main job's output folder")
    ap.add_argument("--runs", nargs="+", required=True, help="run names (eval_<run>/, analysis_<run>/)")
    ap.add_argument("--note", action="append", default=[], help="a line to add under the title")
    args = ap.parse_args(argv)
    out = Path(args.out)
    text = build_report(out, args.runs, args.note)
    (out / "report.md").write_text(text)
    print(f"report: {out / 'report.md'}")


if __name__ == "__main__":
    main()
