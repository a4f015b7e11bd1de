"""``miga-info``: the composition of a MiGA dataset as plain-text tables."""

from __future__ import annotations

import os
from collections import Counter, defaultdict
from pathlib import Path
from typing import Any

import numpy as np

from miga_dataset.episodes import read_episode_table, read_frame_columns
from miga_dataset.metadata import read_miga_info
from miga_dataset.schema import ACTION_KEY, EPISODE_COLUMNS, STATE_KEY, SUBSTEP_KEY, describe_layout


def composition(root: str | os.PathLike) -> dict[str, Any]:
    """Counts behind the tables: per (instance, task name), per instance, per sub-step."""
    import json

    root = Path(root)
    info = read_miga_info(root)
    lr_info = json.loads((root / "meta" / "info.json").read_text())
    fps = lr_info["fps"]
    rows = read_episode_table(root)
    col = EPISODE_COLUMNS
    cells: dict[tuple[str, str], int] = Counter()
    per_gripper: dict[str, dict[str, Any]] = defaultdict(lambda: {"episodes": 0, "failures": 0, "frames": 0})
    for r in rows:
        inst = r[col["instance"]] or "?"
        cells[(inst, r[col["task_name"]] or "?")] += 1
        g = per_gripper[inst]
        g["type"] = r[col["type"]]
        g["platforms"] = sorted({*g.get("platforms", []), r[col["platform"]] or "?"})
        g["episodes"] += 1
        g["failures"] += int(r[col["success"]] is False)
        g["frames"] += int(r["length"])
    sub = read_frame_columns(root, [SUBSTEP_KEY])
    names = info.substep_vocabulary
    frames_per_substep = Counter(int(v) for v in sub[SUBSTEP_KEY])
    segments: Counter = Counter()
    ep = sub["episode_index"]
    vals = sub[SUBSTEP_KEY]
    if len(vals):
        starts = np.ones(len(vals), dtype=bool)
        starts[1:] = (vals[1:] != vals[:-1]) | (ep[1:] != ep[:-1])
        segments.update(int(v) for v in vals[starts])
    total_frames = int(lr_info["total_frames"])
    return {
        "repo_root": str(root),
        "format_version": info.format_version,
        "fps": fps,
        "episodes": len(rows),
        "frames": total_frames,
        "duration_s": total_frames / fps if fps else 0.0,
        "failures": sum(g["failures"] for g in per_gripper.values()),
        "cells": dict(cells),
        "per_gripper": dict(per_gripper),
        "substeps": {
            names[i] if 0 <= i < len(names) else f"#{i}": {
                "segments": segments[i],
                "frames": frames_per_substep[i],
            }
            for i in sorted(set(frames_per_substep) | set(segments))
        },
        "tasks": sorted({t for _, t in cells}),
        "cameras": info.cameras,
        "depth_cameras": info.depth_cameras,
        # the action / state layout (meta/miga.json) and the per-dimension names (the features')
        "state_layout": info.state_layout,
        "action_layout": info.action_layout,
        "state_names": (lr_info["features"].get(STATE_KEY) or {}).get("names"),
        "action_names": (lr_info["features"].get(ACTION_KEY) or {}).get("names"),
        "state_dim": _dim(lr_info["features"].get(STATE_KEY)),
        "action_dim": _dim(lr_info["features"].get(ACTION_KEY)),
    }


def _dim(feature: dict | None) -> int | None:
    shape = list((feature or {}).get("shape") or [])
    return int(shape[0]) if len(shape) == 1 else None


def _table(header: list[str], rows: list[list[Any]]) -> str:
    cells = [header] + [[str(c) for c in r] for r in rows]
    widths = [max(len(r[i]) for r in cells) for i in range(len(header))]

    def fmt(r):
        return "  ".join(
            c.ljust(w) if i == 0 else c.rjust(w) for i, (c, w) in enumerate(zip(r, widths, strict=True))
        )

    sep = "  ".join("-" * w for w in widths)
    return "\n".join([fmt(cells[0]), sep, *(fmt(r) for r in cells[1:])])


def format_composition(c: dict[str, Any]) -> str:
    lines = [
        f"MiGA dataset {c['repo_root']} (format {c['format_version']})",
        f"{c['episodes']} episodes, {c['frames']} frames at {c['fps']} fps = {c['duration_s'] / 60:.1f} min; "
        f"failures {c['failures']} ({100 * c['failures'] / max(c['episodes'], 1):.1f} %)",
        f"cameras: {', '.join(c['cameras']) or '-'}; depth: {', '.join(c['depth_cameras']) or '-'}",
        f"state: {describe_layout(c['state_layout'], c['state_names'], c['state_dim'])}; "
        f"action: {describe_layout(c['action_layout'], c['action_names'], c['action_dim'])}",
        "",
        "Episodes per gripper x task",
    ]
    header, rows = gripper_task_rows(c)
    lines.append(_table(header, rows))
    lines += ["", "Sub-steps"]
    lines.append(
        _table(
            ["sub-step", "segments", "frames"],
            [[k, v["segments"], v["frames"]] for k, v in c["substeps"].items()],
        )
    )
    return "\n".join(lines)


def gripper_task_rows(c: dict[str, Any], total_label: str = "total") -> tuple[list[str], list[list[Any]]]:
    """The episodes-per-gripper-x-task table of a composition: its header and rows (the last a total),
    shared by ``miga-info`` and the hub dataset card."""
    tasks = c["tasks"]
    grippers = sorted(c["per_gripper"], key=lambda g: (c["per_gripper"][g].get("type") or "", g))
    rows: list[list[Any]] = []
    for g in grippers:
        pg = c["per_gripper"][g]
        rows.append(
            [
                f"{g} ({pg.get('type')})",
                *(c["cells"].get((g, t), 0) for t in tasks),
                pg["episodes"],
                f"{100 * pg['failures'] / max(pg['episodes'], 1):.1f} %",
                pg["frames"],
                ", ".join(pg["platforms"]),
            ]
        )
    rows.append(
        [
            total_label,
            *(sum(c["cells"].get((g, t), 0) for g in grippers) for t in tasks),
            c["episodes"],
            f"{100 * c['failures'] / max(c['episodes'], 1):.1f} %",
            c["frames"],
            "",
        ]
    )
    return ["gripper (type)", *tasks, "episodes", "failures", "frames", "platforms"], rows


def plot_composition(c: dict[str, Any], path: str | os.PathLike) -> Path:
    """A PNG of the composition: episodes per gripper x task (a heatmap with counts) and each
    gripper's failure share. Returns ``path``; its folder must exist."""
    path = Path(path)
    if path.suffix.lower() != ".png":
        raise ValueError(f"--plot={path}: the plot is a PNG file, name it <something>.png")
    if not path.parent.is_dir():
        raise FileNotFoundError(f"--plot={path}: folder {path.parent} does not exist")
    fig = composition_figure(c)  # selects the Agg backend before pyplot is imported here
    import matplotlib.pyplot as plt

    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def composition_figure(c: dict[str, Any]):
    """The matplotlib figure of :func:`plot_composition` (Agg backend; the caller closes it)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tasks = c["tasks"]
    grippers = sorted(c["per_gripper"], key=lambda g: (c["per_gripper"][g].get("type") or "", g))
    counts = np.array([[c["cells"].get((g, t), 0) for t in tasks] for g in grippers], dtype=float)
    fails = [
        100 * c["per_gripper"][g]["failures"] / max(c["per_gripper"][g]["episodes"], 1) for g in grippers
    ]
    labels = [f"{g} ({c['per_gripper'][g].get('type')})" for g in grippers]
    height = 2.2 + 0.45 * max(len(grippers), 1)
    # constrained layout places titles, tick labels and the colour bar without overlaps; the
    # dataset totals go in the figure's title, so the two panel titles stay short
    fig, (ax, bx) = plt.subplots(
        1,
        2,
        figsize=(4 + 0.9 * max(len(tasks), 1) + 3, height),
        gridspec_kw={"width_ratios": [max(len(tasks), 1), 2]},
        layout="constrained",
    )
    fig.suptitle(
        f"{c['episodes']} episodes, {c['frames']} frames, "
        f"{c['failures']} failure{'' if c['failures'] == 1 else 's'} "
        f"({100 * c['failures'] / max(c['episodes'], 1):.1f} %)"
    )
    shown = counts if counts.size else np.zeros((1, 1))
    im = ax.imshow(shown, cmap="Blues", aspect="auto", vmin=0, vmax=max(float(shown.max()), 1.0))
    ax.set_xticks(range(len(tasks)), tasks, rotation=30, ha="right")
    ax.set_yticks(range(len(grippers)), labels)
    for i in range(len(grippers)):
        for j in range(len(tasks)):
            v = int(counts[i, j])
            ax.text(
                j, i, str(v), ha="center", va="center", color="white" if v > counts.max() / 2 else "black"
            )
    ax.set_xlabel("task")
    ax.set_title("episodes per gripper x task")
    cbar = fig.colorbar(im, ax=ax, fraction=0.04)
    cbar.set_label("episodes")
    cbar.ax.yaxis.get_major_locator().set_params(integer=True)
    bx.barh(range(len(grippers)), fails, color="tab:red")
    for i, g in enumerate(grippers):  # the counts behind each share; a 0 % bar still gets its label
        pg = c["per_gripper"][g]
        bx.annotate(
            f"{pg['failures']}/{pg['episodes']}",
            (fails[i], i),
            xytext=(3, 0),
            textcoords="offset points",
            va="center",
            fontsize=8,
        )
    bx.set_yticks(range(len(grippers)), [""] * len(grippers))
    bx.set_ylim(len(grippers) - 0.5, -0.5)  # the heatmap's row order
    bx.set_xlim(0, max(100.0, *fails) if fails else 100.0)
    bx.set_xlabel("failures (%)")
    bx.set_title("failure share per gripper")
    return fig
