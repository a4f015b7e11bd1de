"""``summary.md``: the analysis result as Markdown tables.

PE, CAPD and S_type appear normalised (the headline figures: actions in the checkpoint's
normaliser space, S_type over the pooled within-type standard deviation) with the raw figures in
the next column, and PE per action dimension with each dimension's share.
"""

from __future__ import annotations

from typing import Any


def _f(value, digits: int = 4) -> str:
    if value is None:
        return "n/a"
    if isinstance(value, float):
        return f"{value:.{digits}f}"
    return str(value)


def _get(block: dict[str, Any] | None, group: str, key: str):
    return ((block or {}).get(group) or {}).get(key)


def _dim_rows(r: dict[str, Any]) -> list[str]:
    """Per-action-dimension PE, normalised and raw, with each dimension's share of the total."""
    norm, raw = r["pe"], r["pe_raw"]
    values = norm["per_dim"]
    if not values:
        return []
    names = norm.get("dims") or [f"dim {d}" for d in range(len(values))]
    share, raw_v, raw_share = norm["per_dim_share"], raw["per_dim"], raw["per_dim_share"]
    lines = [
        "| action dim | PE (normalised) | share | PE raw | share raw |",
        "|---|---|---|---|---|",
    ]
    for d, name in enumerate(names):
        lines.append(
            f"| {name} | {_f(values[d])} | {_f(share[d] if share else None, 3)} | "
            f"{_f(raw_v[d])} | {_f(raw_share[d] if raw_share else None, 3)} |"
        )
    return [*lines, ""]


def summary_markdown(result: dict[str, Any], plots: list[str]) -> str:
    """The Markdown summary of one analysis (metrics table, per-layer table, per-task table, notes)."""
    r = result
    pe, pe_raw, capd, capd_raw = r["pe"], r["pe_raw"], r["capd"], r["capd_raw"]
    norm = r["action_normalization"]
    name = r["gripper_tokenizer"] + (f", ablation {r['ablation']}" if r.get("ablation") else "")
    lines = [
        f"# gvla-analyze: {name}",
        "",
        f"Checkpoint `{r['checkpoint']}` ({r['backbone']}); dataset `{r['dataset']['repo_id']}`, "
        f"{len(r['dataset']['episodes'])} episodes, {r['samples']} samples; "
        f"{r['timing']['wall_s']:.1f} s wall time ({r['timing']['passes']} prediction passes on "
        f"{r['timing']['device']}).",
        "",
        "| PE (normalised, lower is better) | PE raw | CAPD (normalised) | CAPD raw | GCS (mean over layers) "
        "| GCS VLM | GCS expert | embedding type clustering |",
        "|---|---|---|---|---|---|---|---|",
        f"| {_f(pe.get('overall'))} | {_f(pe_raw.get('overall'))} | {_f(capd.get('overall'))} | "
        f"{_f(capd_raw.get('overall'))} | {_f(r['gcs']['mean'])} | "
        f"{_f(r['gcs']['mean_vlm'])} | {_f(r['gcs']['mean_expert'])} | "
        f"{_f(r['embeddings'].get('type_clustering'))} |",
        "",
    ]
    lines += [
        f"Normalised PE / CAPD: actions in the checkpoint's `{norm['mode']}` action normalisation "
        f"({norm['source']}); raw: dataset units. S_type (normalised): raw S_type over the pooled "
        "within-type standard deviation.",
        "",
        *_dim_rows(r),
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
        "| layer | LPA | LPA (fixed gripper) | GCS | S_type (normalised) | S_type raw |",
        "|---|---|---|---|---|---|",
    ]
    for e in r["layers"]:
        lines.append(
            f"| {e['layer']} | {_f(e['lpa'])} | {_f(e['lpa_fixed'])} | {_f(e['gcs'])} | {_f(e['s_type'])} | "
            f"{_f(e['s_type_raw'])} |"
        )
    lines += [
        "",
        "| task | PE (normalised) | PE raw | CAPD (normalised) | CAPD raw |",
        "|---|---|---|---|---|",
    ]
    groups = ("per_task", "per_gripper")
    tasks = sorted({t for b in (pe, pe_raw, capd, capd_raw) for t in (b.get(groups[0]) or {})})
    for task in tasks:
        lines.append(
            f"| {task} | {_f(_get(pe, groups[0], task))} | {_f(_get(pe_raw, groups[0], task))} | "
            f"{_f(_get(capd, groups[0], task))} | {_f(_get(capd_raw, groups[0], task))} |"
        )
    lines += [
        "",
        "| gripper | type | samples | PE (normalised) | PE raw | CAPD (normalised) | CAPD raw |",
        "|---|---|---|---|---|---|---|",
    ]
    for inst, g in r["grippers"].items():
        lines.append(
            f"| {g['platform']}/{inst} | {g['type']} | {g['samples']} | {_f(_get(pe, groups[1], inst))} | "
            f"{_f(_get(pe_raw, groups[1], inst))} | {_f(_get(capd, groups[1], inst))} | "
            f"{_f(_get(capd_raw, groups[1], inst))} |"
        )
    notes = [
        *(f"CAPD: {capd['reason']}" for _ in [0] if capd.get("reason")),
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
