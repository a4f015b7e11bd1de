"""The task suite's summary tables, from the registries (tasks, expert strategies, variants).

docs/tasks.md shows three blocks of its output: the tasks (``<!-- task-table:begin -->`` ...
``<!-- task-table:end -->``), the cells tasks refuse (``refused-cells``) and the object variants
(``variant-table``); ``tests/tasks/test_task_table.py`` fails when the page and the registry
differ, so the page cannot drift from the code. Rewrite the page's blocks after adding a task::

    python scripts/task_table.py --write docs/tasks.md
    python scripts/task_table.py            # print them
"""

from __future__ import annotations

import sys
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from miga_cli import parse

BEGIN, END = "<!-- task-table:begin -->", "<!-- task-table:end -->"
BLOCKS = ("task-table", "refused-cells", "variant-table")


def markers(block: str) -> tuple[str, str]:
    return f"<!-- {block}:begin -->", f"<!-- {block}:end -->"


def strategy_cell(task: str, types: list[str]) -> str:
    """``type, type: `default`; type: `default``` grouping the types that share a default strategy."""
    from miga_envs.experts import strategies_for

    by_default: dict[str, list[str]] = defaultdict(list)
    for t in types:
        names = strategies_for(task, t)
        by_default[names[0] if names else "(none)"].append(t)
    return "; ".join(f"{', '.join(ts)}: `{name}`" for name, ts in by_default.items())


def suite_counts() -> dict[str, int]:
    """Benchmark tasks, (task, gripper type) pairs and (task, gripper type, strategy) pairs: every
    strategy written for a type counts once per type it serves."""
    import miga_envs
    from miga_envs.experts import strategies_for

    tasks = miga_envs.list_tasks(benchmark_only=True)
    pairs = sum(len(t["supported_gripper_types"]) for t in tasks)
    strategy_pairs = sum(
        len(strategies_for(t["name"], g)) for t in tasks for g in t["supported_gripper_types"]
    )
    return {"tasks": len(tasks), "type_pairs": pairs, "strategy_pairs": strategy_pairs}


def render() -> str:
    import miga_envs
    from miga_envs.experts import load_all_strategies
    from miga_envs.tasks.base import CATEGORIES

    load_all_strategies()
    lines = [
        "| task | category | supported gripper types | success height | default strategy per type |",
        "|---|---|---|---|---|",
    ]
    for category in CATEGORIES:
        for t in miga_envs.list_tasks(category=category, benchmark_only=True):
            types = list(t["supported_gripper_types"])
            lines.append(
                f"| [{t['name']}](tasks_{category}.md#{t['name'].lower()}) | {category} | {', '.join(types)} "
                f"| {t['success_height']:.2f} m | {strategy_cell(t['name'], types)} |"
            )
    c = suite_counts()
    lines += [
        "",
        f"{c['tasks']} benchmark tasks, {c['type_pairs']} (task, gripper type) pairs, "
        f"{c['strategy_pairs']} (task, gripper type, strategy) pairs (every strategy written for a type).",
    ]
    return "\n".join(lines)


def render_refused() -> str:
    """The (task, gripper instance, platform) cells tasks refuse, with their measured reasons."""
    import miga_envs

    lines = ["| task | gripper | platforms | measured reason |", "|---|---|---|---|"]
    for t in miga_envs.list_tasks(benchmark_only=True):
        cls = miga_envs.get_task_class(t["name"])
        by_reason: dict[tuple[str, str], list[str]] = defaultdict(list)
        for (g, p), why in cls.unsupported_cells.items():
            by_reason[(g, why)].append(p)
        for (g, why), platforms in by_reason.items():
            where = "every platform" if platforms == ["*"] else ", ".join(platforms)
            lines.append(f"| {t['name']} | {g} | {where} | {why} |")
    return "\n".join(lines)


def render_variants() -> str:
    """Every benchmark task's training and zero-shot objects, in words."""
    import miga_envs

    lines = ["| task | train objects | novel objects |", "|---|---|---|"]
    variants = miga_envs.list_variants()
    for t in miga_envs.list_tasks(benchmark_only=True):
        v = variants[t["name"]]
        lines.append(f"| {t['name']} | {v.get('train', '')} | {v.get('novel', '(none)')} |")
    return "\n".join(lines)


RENDERERS = {"task-table": render, "refused-cells": render_refused, "variant-table": render_variants}


def replace_block(page: str, table: str, block: str = "task-table") -> str:
    begin, end = markers(block)
    if begin not in page or end not in page:
        raise SystemExit(f"the page has no {begin} ... {end} block to replace")
    head, rest = page.split(begin, 1)
    _, tail = rest.split(end, 1)
    return f"{head}{begin}\n{table}\n{end}{tail}"


@dataclass
class TaskTableConfig:
    """The flags of scripts/task_table.py."""

    # a markdown page whose blocks to rewrite (e.g. docs/tasks.md); None: print the blocks
    write: Path | None = None


def parse_args(argv: Sequence[str] | None = None) -> TaskTableConfig:
    return parse(TaskTableConfig, argv, prog="scripts/task_table.py", description=__doc__)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    tables = {block: RENDERERS[block]() for block in BLOCKS}
    if args.write is None:
        print("\n\n".join(tables.values()))
        return 0
    if not args.write.is_file():
        print(f"scripts/task_table.py: error: --write={args.write}: no such markdown page", file=sys.stderr)
        return 2
    page = args.write.read_text()
    for block, table in tables.items():
        page = replace_block(page, table, block)
    args.write.write_text(page)
    print(f"wrote {', '.join(BLOCKS)} into {args.write}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
