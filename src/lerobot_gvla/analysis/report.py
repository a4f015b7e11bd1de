"""``summary.md``: the analysis result as Markdown tables."""

from __future__ import annotations

from typing import Any


def _f(value, digits: int = 4) -> str:
    if value is None:
        return "n/a"
    if isinstance(value, float):
        return f"{value:.{digits}f}"
    return str(value)


def summary_markdown(result: dict[str, Any], plots: list[str]) -> str:
    """The Markdown summary of one analysis (metrics table, per-layer table, per-task table, notes)."""
    r = result
    name = r["gripper_tokenizer"] + (f", ablation {r['ablation']}" if r.get("ablation") else "")
    lines = [
        f"# gvla-analyze: {name}",
        "",
        f"Checkpoint `{r['checkpoint']}` ({r['backbone']}); dataset `{r['dataset']['repo_id']}`, "
        f"{len(r['dataset']['episodes'])} episodes, {r['samples']} samples; "
        f"{r['timing']['wall_s']:.1f} s wall time ({r['timing']['passes']} prediction passes on "
        f"{r['timing']['device']}).",
        "",
        "| PE (lower is better) | CAPD | GCS (mean over layers) | GCS VLM | GCS expert | embedding type clustering |",
        "|---|---|---|---|---|---|",
        f"| {_f(r['pe']['overall'])} | {_f(r['capd']['overall'])} | {_f(r['gcs']['mean'])} | "
        f"{_f(r['gcs']['mean_vlm'])} | {_f(r['gcs']['mean_expert'])} | "
        f"{_f(r['embeddings'].get('type_clustering'))} |",
        "",
    ]
    p = r["probe"]
    split = (
        f"held-out instance `{p['holdout_instance']}` ({p['holdout_type']})"
        if p["split"] == "instance"
        else "held-out episodes of each instance"
    )
    lines += [
        f"Probe: trained on {p['train_samples']} samples of types {', '.join(p['train_types'])}, tested on "
        f"{p['test_samples']} samples ({split}); pooling `{p['pool']}`; fixed gripper for GCS "
        f"`{p['fixed_gripper']}`. CAPD set: {', '.join(r['capd']['grippers']) or 'none'} "
        f"({r['capd']['source']}).",
        "",
        "| layer | LPA | LPA (fixed gripper) | GCS | S_type |",
        "|---|---|---|---|---|",
    ]
    for e in r["layers"]:
        lines.append(
            f"| {e['layer']} | {_f(e['lpa'])} | {_f(e['lpa_fixed'])} | {_f(e['gcs'])} | {_f(e['s_type'])} |"
        )
    lines += ["", "| task | PE | CAPD |", "|---|---|---|"]
    for task in sorted(set(r["pe"]["per_task"]) | set(r["capd"]["per_task"])):
        lines.append(
            f"| {task} | {_f(r['pe']['per_task'].get(task))} | {_f(r['capd']['per_task'].get(task))} |"
        )
    lines += ["", "| gripper | type | samples | PE | CAPD |", "|---|---|---|---|---|"]
    for inst, g in r["grippers"].items():
        lines.append(
            f"| {g['platform']}/{inst} | {g['type']} | {g['samples']} | {_f(r['pe']['per_gripper'].get(inst))} | "
            f"{_f(r['capd']['per_gripper'].get(inst))} |"
        )
    notes = [
        *(f"CAPD: {r['capd']['reason']}" for _ in [0] if r["capd"].get("reason")),
        *(f"LPA / GCS: {p['reason']}" for _ in [0] if p.get("reason")),
        *(f"GCS: {p['gcs_reason']}" for _ in [0] if p.get("gcs_reason")),
        *(f"Embeddings: {r['embeddings']['reason']}" for _ in [0] if r["embeddings"].get("reason")),
        *r.get("notes", []),
    ]
    if notes:
        lines += ["", "Notes:", "", *(f"- {n}" for n in notes)]
    if plots:
        lines += ["", *(f"![{p}]({p})" for p in plots)]
    return "\n".join(lines) + "\n"
