"""Roll lerobot-eval's per-cell successes up into the paper's Table 2 layout, with Wilson intervals.

Input: an ``eval_info.json`` written by lerobot-eval (or ``miga-benchmark``) over ``--env.type=miga``:
its ``per_task`` entries name each cell ``<Task>__<platform>__<gripper>`` and list the episodes'
``successes``. Output (:func:`rollup`): success counts, rates and 95 % Wilson score intervals per
cell, task, category, gripper type, platform and (category x gripper type), plus the Table 2 rows
(one per gripper type and ``all``; columns Flat / Stacked / Constrained / Semantic / Avg, where Avg
is the mean of the category rates, as in the paper). :func:`write_rollup` writes it as
``benchmark.json``, ``benchmark.md`` and ``benchmark.png`` beside ``eval_info.json`` and adds it to
``eval_info.json`` under ``"miga_benchmark"``.
"""

from __future__ import annotations

import json
import math
from collections import defaultdict
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from miga_dataset.atomic import atomic_write_text

from .protocol import CATEGORY_COLUMNS, PROTOCOL_NAME, BenchmarkError, parse_cell_name

#: two-sided 95 % normal quantile
Z95 = 1.959963984540054
ROLLUP_KEY = "miga_benchmark"
JSON_NAME, MD_NAME, PNG_NAME = "benchmark.json", "benchmark.md", "benchmark.png"


def wilson_interval(successes: int, n: int, z: float = Z95) -> tuple[float, float]:
    """The Wilson score interval of a binomial proportion (``(nan, nan)`` for ``n == 0``)."""
    if n < 0 or successes < 0 or successes > n:
        raise BenchmarkError(f"need 0 <= successes <= n, got successes={successes}, n={n}")
    if n == 0:
        return (math.nan, math.nan)
    p = successes / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    lo = 0.0 if successes == 0 else max(0.0, centre - half)
    hi = 1.0 if successes == n else min(1.0, centre + half)
    return (lo, hi)


def summarize(successes: int, n: int) -> dict[str, Any]:
    """``{"n", "successes", "success_rate", "ci95": [lo, hi]}`` (rates in [0, 1])."""
    lo, hi = wilson_interval(successes, n)
    return {
        "n": n,
        "successes": successes,
        "success_rate": successes / n if n else math.nan,
        "ci95": [lo, hi],
    }


def _task_categories() -> dict[str, str]:
    import miga_envs

    return {t["name"]: t["category"] for t in miga_envs.list_tasks()}


def cell_successes(eval_info: Mapping[str, Any]) -> dict[str, list[bool]]:
    """Cell name -> the success of each of its episodes, from an ``eval_info.json`` dict."""
    per_task = eval_info.get("per_task")
    if not isinstance(per_task, list):
        raise BenchmarkError("eval_info has no 'per_task' list (is it lerobot-eval's eval_info.json?)")
    out: dict[str, list[bool]] = defaultdict(list)
    for entry in per_task:
        try:
            group, successes = entry["task_group"], entry["metrics"]["successes"]
        except (KeyError, TypeError):
            raise BenchmarkError(
                f"eval_info per_task entry {entry!r} lacks task_group / metrics.successes"
            ) from None
        out[group].extend(bool(s) for s in successes)
    return dict(out)


def rollup(
    cells: Mapping[str, Iterable[bool]] | Mapping[str, Any], categories: Mapping[str, str] | None = None
) -> dict[str, Any]:
    """The roll-up of per-cell successes (or of an ``eval_info.json`` dict with ``per_task``).

    Args:
        cells: cell name -> episode successes, or lerobot-eval's eval_info dict.
        categories: task name -> category; default: the registered MiGA tasks'.
    """
    if "per_task" in cells:
        cells = cell_successes(cells)
    from miga_taxonomy import TaxonomyError, default_taxonomy

    tax = default_taxonomy()
    categories = dict(categories) if categories is not None else _task_categories()
    counts: dict[str, dict[Any, list[int]]] = {
        k: defaultdict(lambda: [0, 0])
        for k in ("cell", "task", "category", "gripper_type", "platform", "category_x_gripper_type")
    }
    total = [0, 0]
    for name, outcomes in cells.items():
        task, platform, gripper = parse_cell_name(name)
        if task not in categories:
            raise BenchmarkError(
                f"cell {name!r}: unknown task {task!r}; known: {', '.join(sorted(categories))}"
            )
        try:
            gtype = tax.type_of(gripper)
        except TaxonomyError as err:
            raise BenchmarkError(f"cell {name!r}: {err}") from None
        outcomes = [bool(o) for o in outcomes]
        s, n = sum(outcomes), len(outcomes)
        cat = categories[task]
        for level, key in (
            ("cell", name),
            ("task", task),
            ("category", cat),
            ("gripper_type", gtype),
            ("platform", platform),
            ("category_x_gripper_type", f"{cat}/{gtype}"),
        ):
            counts[level][key][0] += s
            counts[level][key][1] += n
        total[0] += s
        total[1] += n
    if total[1] == 0:
        raise BenchmarkError("no evaluated episode to roll up (every cell is empty)")
    out: dict[str, Any] = {"protocol": PROTOCOL_NAME}
    for level, table in counts.items():
        out[level] = {key: summarize(s, n) for key, (s, n) in sorted(table.items())}
    out["overall"] = summarize(*total)
    out["table2"] = _table2(out)
    return out


def _table2(r: Mapping[str, Any]) -> dict[str, Any]:
    """Rows: each gripper type, then ``all``; columns: the categories (rate, ci, n) and ``avg``."""
    rows: dict[str, Any] = {}
    types = sorted(r["gripper_type"])
    for row in [*types, "all"]:
        cols: dict[str, Any] = {}
        for cat in CATEGORY_COLUMNS:
            cell = (
                r["category"].get(cat) if row == "all" else r["category_x_gripper_type"].get(f"{cat}/{row}")
            )
            cols[cat] = cell
        rates = [c["success_rate"] for c in cols.values() if c is not None]
        cols["avg"] = sum(rates) / len(rates) if rates else math.nan
        cols["pooled"] = r["overall"] if row == "all" else r["gripper_type"][row]
        rows[row] = cols
    return {"columns": [*CATEGORY_COLUMNS, "avg"], "rows": rows}


def _pct(x: float) -> str:
    return "-" if x is None or math.isnan(x) else f"{100 * x:.1f}"


def _cell_md(c: Mapping[str, Any] | None) -> str:
    if c is None:
        return "-"
    lo, hi = c["ci95"]
    return f"{_pct(c['success_rate'])} [{_pct(lo)}, {_pct(hi)}] (n={c['n']})"


def markdown(r: Mapping[str, Any], title: str = "MiGA benchmark") -> str:
    """Table 2 (success %, 95 % Wilson interval, episodes) plus per-task and per-cell tables."""
    lines = [
        f"## {title}",
        "",
        f"Protocol `{r['protocol']}`. Success rate in %, [95 % Wilson interval], (episodes). "
        "Avg is the mean of the category rates (the paper's Avg.); Pooled is over all episodes of the row.",
        "",
        "| Gripper type | Flat | Stacked | Constrained | Semantic | Avg | Pooled |",
        "|---|---|---|---|---|---|---|",
    ]
    for row, cols in r["table2"]["rows"].items():
        cells = [_cell_md(cols[c]) for c in CATEGORY_COLUMNS]
        lines.append(f"| {row} | {' | '.join(cells)} | {_pct(cols['avg'])} | {_cell_md(cols['pooled'])} |")
    for level, heading in (("task", "Task"), ("platform", "Platform"), ("cell", "Cell")):
        lines += ["", f"| {heading} | Success % [95 % CI] (n) |", "|---|---|"]
        lines += [f"| {k} | {_cell_md(v)} |" for k, v in r[level].items()]
    return "\n".join(lines) + "\n"


#: height (in % points) of the stub that makes a 0 % bar visible; its label says "0/n"
ZERO_BAR_STUB = 2.5


def draw_rate_bars(
    ax,
    xs: list[float],
    values: list[float],
    errors: list[list[float]],
    labels: list[tuple[float, float, str]],
    zero: list[bool],
    *,
    color,
    width: float,
    label: str | None = None,
    min_height: float = 0.0,
    capsize: float = 3,
    linewidth: float = 1.2,
    fontsize: float = 7,
    offset: float = 4,
    rotation: float = 0,
):
    """Success-rate bars on ``ax``: a bar whose ``zero`` flag is set is a hatched stub of
    :data:`ZERO_BAR_STUB` (so that 0 % is not mistaken for a missing bar), the others at least
    ``min_height`` tall; error bars start at the true ``values``; each ``(x, y, text)`` of ``labels``
    is written above its point. Returns the bars."""
    heights = [ZERO_BAR_STUB if z else max(v, min_height) for v, z in zip(values, zero, strict=True)]
    bars = ax.bar(xs, heights, width=width, label=label, color=color)
    for bar, z in zip(bars, zero, strict=True):
        if z:
            bar.set(facecolor="white", edgecolor=color, hatch="////", linewidth=1.0)
    # the whiskers start at the true rate, not at a 0 % bar's stub
    ax.errorbar(xs, values, yerr=errors, fmt="none", ecolor="black", capsize=capsize, linewidth=linewidth)
    for x, y, text in labels:
        ax.annotate(
            text,
            (x, y),
            xytext=(0, offset),
            textcoords="offset points",
            ha="center",
            va="bottom",
            fontsize=fontsize,
            rotation=rotation,
        )
    return bars


def plot(r: Mapping[str, Any], path: str | Path, title: str = "MiGA benchmark") -> Path:
    """Write :func:`benchmark_figure` of roll-up ``r`` as the PNG ``path``; returns ``path``."""
    fig = benchmark_figure(r, title)  # selects the Agg backend before pyplot is imported here
    import matplotlib.pyplot as plt

    path = Path(path)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def benchmark_figure(r: Mapping[str, Any], title: str = "MiGA benchmark"):
    """A grouped bar chart of Table 2: categories on x, one bar per gripper type, Wilson error bars.

    Each bar is labelled with its episodes (``successes/n``); a 0 % bar is drawn as a hatched stub
    so that it is not mistaken for a missing one; a gripper type without episodes in a category
    gets an ``n=0`` mark, a category without any episode a "no episodes" note.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    rows = {k: v for k, v in r["table2"]["rows"].items() if k != "all"}
    fig, ax = plt.subplots(figsize=(9, 4.2), layout="constrained")
    width = 0.8 / max(1, len(rows))
    # the legend gets solid swatches (a type's first bar may be a hatched 0 % one) and one key
    # for the hatching
    handles, any_zero = [], False
    for i, (gtype, cols) in enumerate(rows.items()):
        color = f"C{i % 10}"
        handles.append(Patch(facecolor=color, label=gtype))
        xs, ys, err, labels = [], [], [[], []], []
        for j, cat in enumerate(CATEGORY_COLUMNS):
            x = j + (i - (len(rows) - 1) / 2) * width
            c = cols[cat]
            if c is None:
                if r["category"].get(cat) is not None:  # others have episodes here, this type none
                    ax.text(x, 1, "n=0", ha="center", va="bottom", fontsize=7, color="0.4", rotation=90)
                continue
            rate, (lo, hi) = 100 * c["success_rate"], c["ci95"]
            xs.append(x)
            ys.append(rate)
            err[0].append(rate - 100 * lo)
            err[1].append(100 * hi - rate)
            labels.append((x, 100 * hi, f"{c['successes']}/{c['n']}"))
        zero = [y == 0 for y in ys]
        any_zero = any_zero or any(zero)
        draw_rate_bars(
            ax, xs, ys, err, labels, zero, color=color, width=width, label=gtype, min_height=ZERO_BAR_STUB
        )
    for j, cat in enumerate(CATEGORY_COLUMNS):
        if r["category"].get(cat) is None:
            ax.text(j, 50, "no episodes", ha="center", va="center", fontsize=9, color="0.4", style="italic")
    ticks = []
    for cat in CATEGORY_COLUMNS:
        total = r["category"].get(cat)
        ticks.append(f"{cat.capitalize()}\n(n={total['n'] if total else 0})")
    ax.set_xticks(range(len(CATEGORY_COLUMNS)), ticks)
    ax.set_xlim(-0.5, len(CATEGORY_COLUMNS) - 0.5)
    ax.set_ylim(0, 112)  # room for the labels above a 100 % interval
    ax.set_yticks(range(0, 101, 20))
    ax.set_xlabel(
        "task category (n: episodes); bar labels: successes/episodes; whiskers: 95 % Wilson interval"
    )
    ax.set_ylabel("success rate (%)")
    ax.set_title(f"{title}: success rate per gripper type")
    if any_zero:
        handles.append(Patch(facecolor="white", edgecolor="0.3", hatch="////", label="0 % (no success)"))
    if handles:
        fig.legend(
            handles=handles, title="gripper type", fontsize=8, title_fontsize=8, loc="outside right upper"
        )
    return fig


def write_rollup(eval_info_path: str | Path, title: str = "MiGA benchmark") -> dict[str, Any]:
    """Roll up ``eval_info_path`` and write the JSON, Markdown and PNG beside it.

    Also stores the roll-up in ``eval_info.json`` under ``"miga_benchmark"`` (written atomically).
    Returns the roll-up.
    """
    path = Path(eval_info_path)
    if not path.is_file():
        raise BenchmarkError(f"{path}: no such eval_info.json (run lerobot-eval --env.type=miga first)")
    try:
        info = json.loads(path.read_text())
    except json.JSONDecodeError as err:
        raise BenchmarkError(f"{path}: not valid JSON ({err})") from None
    r = rollup(info)
    out = path.parent
    (out / JSON_NAME).write_text(json.dumps(r, indent=2))
    (out / MD_NAME).write_text(markdown(r, title))
    plot(r, out / PNG_NAME, title)
    info[ROLLUP_KEY] = r
    atomic_write_text(path, json.dumps(info, indent=2))
    return r
