"""Cross-strategy experiment: run each gripper with the strategies written for other gripper types.

For every selected task, every gripper instance (default: the first instance of each supported
type) runs every expert strategy registered for the task (``make_expert(env, strategy=...)``),
``--episodes`` seeded episodes each, on one platform. The native strategy (written for the
gripper's type) should succeed; a foreign one should not: that is the physics making the
strategy gripper-specific. Prints one markdown table per task (rows: grippers, columns:
strategies, ``*`` = native) and a summary; writes them to ``--out``.

    .venv/bin/python bench/bench_cross_strategy.py --episodes 10 --workers 2
    .venv/bin/python bench/bench_cross_strategy.py --tasks FlatCase --grippers franka_hand,cobot_pump
"""

from __future__ import annotations

import sys
import time
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_expert_success import ROOT, csv, run_cells, select_tasks
from miga_cli import Names, parse


def default_instances(types: tuple[str, ...], task: str, platform: str) -> list[str]:
    """Per supported type, its first taxonomy instance with a model that the task runs with on
    ``platform`` (``Task.cell_support``)."""
    import miga_envs
    from miga_envs.grippers import GRIPPERS
    from miga_taxonomy import default_taxonomy

    tax = default_taxonomy()
    task_cls = miga_envs.get_task_class(task)
    out = []
    for t in types:
        inst = [
            n
            for n in tax.instance_names
            if tax.type_of(n) == t and n in GRIPPERS and task_cls.cell_support(n, platform) is None
        ]
        if inst:
            out.append(inst[0])
    return out


@dataclass
class CrossStrategyConfig:
    """The flags of bench_cross_strategy.py."""

    # task names and / or categories, e.g. FlatCase,stacked; None: every benchmark task
    tasks: Names | None = None
    # gripper instances, e.g. franka_hand,cobot_pump; None: the first instance of each supported type
    grippers: Names | None = None
    # the arm every entry runs on
    platform: str = "franka_panda"
    # seeded episodes per (gripper, strategy) entry
    episodes: int = 10
    # parallel worker processes
    workers: int = 1
    # markdown output ('' for none)
    out: str = str(ROOT / "docs" / "cross_strategy.md")

    def __post_init__(self) -> None:
        for name in ("episodes", "workers"):
            if getattr(self, name) < 1:
                raise ValueError(f"--{name}={getattr(self, name)}: give a positive number")


def parse_args(argv: Sequence[str] | None = None) -> CrossStrategyConfig:
    return parse(CrossStrategyConfig, argv, prog="bench/bench_cross_strategy.py", description=__doc__)


def main(argv: list[str] | None = None) -> int:
    a = parse_args(argv)

    import miga_envs
    from miga_envs.experts import list_strategies, load_all_strategies
    from miga_taxonomy import default_taxonomy

    load_all_strategies()
    tax = default_taxonomy()
    jobs, native = [], {}
    tasks = select_tasks(csv(a.tasks))
    for t in tasks:
        strategies = list_strategies(t["name"])
        if not strategies:
            continue
        supported = t["supported_gripper_types"]
        insts = list(a.grippers) if a.grippers else default_instances(supported, t["name"], a.platform)
        for g in insts:
            if miga_envs.get_task_class(t["name"]).cell_support(g, a.platform) is not None:
                continue  # an unsupported type, or a cell the task refuses
            for s in strategies:
                mine = tax.type_of(g) in s.gripper_types
                # "native": the default strategy written for the gripper's type; "baseline": a
                # non-default strategy for it (e.g. the naive top pinch); else "foreign"
                native[(t["name"], g, s.name)] = (
                    ("native" if s.default else "baseline") if mine else "foreign"
                )
                jobs.append((t["name"], g, a.platform, a.episodes, s.name, 0.0))
    if not jobs:
        raise SystemExit("nothing to run: no task with registered strategies in the selection")
    t0 = time.perf_counter()
    results = run_cells(jobs, a.workers)

    by_task: dict[str, list[dict]] = defaultdict(list)
    for r in results:
        by_task[r["task"]].append(r)
    cmd = "python bench/bench_cross_strategy.py " + " ".join(argv if argv is not None else sys.argv[1:])
    lines = [
        f"Cross-strategy success on {a.platform} ({a.episodes} episodes per entry, seeds 0..n-1; "
        "`*` = the strategy written for the gripper's type, `b` = a naive baseline for it; the rest were "
        "written for other gripper types).",
        "",
        f"Command: `{cmd.strip()}`",
        "",
    ]
    tot = {"native": [0, 0], "foreign": [0, 0], "baseline": [0, 0]}
    for task, rs in by_task.items():
        strats = list(dict.fromkeys(r["strategy"] for r in rs))
        lines += [
            f"**{task}**",
            "",
            "| gripper (type) | " + " | ".join(strats) + " |",
            "|---|" + "---|" * len(strats),
        ]
        grippers = list(dict.fromkeys(r["gripper"] for r in rs))
        for g in grippers:
            vals = []
            for s in strats:
                r = next((x for x in rs if x["gripper"] == g and x["strategy"] == s), None)
                if r is None:
                    vals.append("")
                    continue
                kind = native[(task, g, s)]
                mark = {"native": "*", "baseline": "b", "foreign": ""}[kind]
                vals.append(f"{r['successes']}/{r['episodes']}{mark}")
                tot[kind][0] += r["successes"]
                tot[kind][1] += r["episodes"]
            lines.append(f"| {g} ({tax.type_of(g)}) | " + " | ".join(vals) + " |")
        lines.append("")
    (ns, nn), (fs, fn), (bs, bn) = tot["native"], tot["foreign"], tot["baseline"]
    summary = (
        f"Summary: native strategies {ns}/{nn} ({100 * ns / max(nn, 1):.0f} %), "
        f"strategies of other gripper types {fs}/{fn} ({100 * fs / max(fn, 1):.0f} %)"
    )
    if bn:
        summary += f", naive baselines {bs}/{bn} ({100 * bs / max(bn, 1):.0f} %)"
    lines.append(summary + ".")
    lines.append(f"\nWall time: {time.perf_counter() - t0:.0f} s with {a.workers} worker(s).")
    text = "\n".join(lines) + "\n"
    print(text)
    if a.out:
        Path(a.out).parent.mkdir(parents=True, exist_ok=True)
        Path(a.out).write_text(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
