"""Expert success table: task x gripper instance x platform, seeded episodes per cell.

Every registered benchmark task (all categories: ``miga_envs.list_tasks(benchmark_only=True)``;
a development task such as ``Minimal`` only when ``--tasks`` names it), every gripper instance whose
type the task supports and every platform with an arm model (``miga_envs.robots.arm_names()``);
cells a task's ``supported_platforms()`` excludes (the SO-101 outside the tasks within its reach)
and grippers over an arm's payload are skipped, and listed as skipped. Each cell runs
``--episodes`` episodes with seeds 0..n-1 (``env.reset(seed=k)``, ``make_expert(env, seed=k)``)
until the env terminates (success) or truncates (time limit). Goal: >= 90 % in every cell.

    .venv/bin/python bench/bench_expert_success.py --episodes 20 --workers 2
    .venv/bin/python bench/bench_expert_success.py --tasks flat,stacked --platforms franka_panda \
        --grippers franka_hand,ur10_suction_cup --episodes 5 --out /tmp/table.md
    .venv/bin/python bench/bench_expert_success.py --tasks Minimal --platforms so101 --episodes 5 \
        --out /tmp/so101.md

``--variant novel`` measures the zero-shot object variant (``gym.make(id, variant="novel")``,
``miga_envs.list_variants()``) instead of the training objects; a task without that variant is
an error naming the tasks that have it.

    .venv/bin/python bench/bench_expert_success.py --variant novel --platforms franka_panda \
        --episodes 5 --out /tmp/novel.md

``--tasks`` takes task names and / or category names. The table (markdown) is printed and
written to ``--out`` (default ``docs/expert_success.md``); ``--json`` also writes the raw counts.
"""

from __future__ import annotations

import json
import os
import sys
import time
from collections import defaultdict
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

from miga_cli import Names, parse

ROOT = Path(__file__).resolve().parents[1]
GOAL = 0.9


# --- selection --------------------------------------------------------------------------------------
def select_tasks(spec: str | None) -> list[dict]:
    import miga_envs

    tasks = miga_envs.list_tasks(benchmark_only=True)
    if not spec:
        return tasks
    every = miga_envs.list_tasks()
    want = [s.strip() for s in spec.split(",") if s.strip()]
    names = {t["name"] for t in every}
    cats = {t["category"] for t in tasks} | {"flat", "stacked", "constrained", "semantic"}
    bad = [w for w in want if w not in names and w not in cats]
    if bad:
        raise SystemExit(
            f"unknown task or category {bad}; tasks: {', '.join(sorted(names))}; categories: {sorted(cats)}"
        )
    # categories select benchmark tasks; a development task runs only when named
    return [t for t in every if t["name"] in want or (t["benchmark"] and t["category"] in want)]


def select_cells(
    tasks: list[dict], grippers: str | None, platforms: str | None, skipped: list[str] | None = None
) -> list[tuple[str, str, str]]:
    """The (task, gripper, platform) cells to run; cells a task's ``supported_platforms()``, its
    ``unsupported_cells`` or the arm's payload exclude are left out and described in ``skipped``."""
    import miga_envs
    from miga_envs.grippers import GRIPPERS
    from miga_envs.robots import arm_names, gripper_fits
    from miga_taxonomy import default_taxonomy

    tax = default_taxonomy()
    inst = (
        [g.strip() for g in grippers.split(",")]
        if grippers
        else [n for n in tax.instance_names if n in GRIPPERS]
    )
    plats = [p.strip() for p in platforms.split(",")] if platforms else list(arm_names())
    for g in inst:
        tax.instance(g)  # clear error for unknown names
    for p in plats:
        tax.platform(p)
        if p not in arm_names():
            raise SystemExit(
                f"platform {p!r} has no arm model; platforms with a model: {', '.join(arm_names())}"
            )
    skipped = [] if skipped is None else skipped
    cells = []
    for t in tasks:
        task_cls = miga_envs.get_task_class(t["name"])
        supported = task_cls.supported_platforms()
        for g in inst:
            if tax.type_of(g) not in t["supported_gripper_types"]:
                continue
            for p in plats:
                refused = task_cls.cell_support(g, p)
                if p not in supported:
                    skipped.append(f"{t['name']} {g} {p}: the task does not support {p}")
                elif refused is not None:
                    skipped.append(f"{t['name']} {g} {p}: {refused}")
                elif not gripper_fits(p, g):
                    skipped.append(f"{t['name']} {g} {p}: {g} is over {p}'s payload")
                else:
                    cells.append((t["name"], g, p))
    return cells


# --- running ------------------------------------------------------------------------------------------
def run_episode(env, seed: int, strategy: str | None = None, noise: float = 0.0) -> dict:
    """One seeded expert episode (:func:`miga_envs.rollout.run_expert_episode`) until the env
    terminates or truncates: ``success`` (on any step), ``steps``, ``unstable``."""
    from miga_envs.rollout import run_expert_episode

    ep = run_expert_episode(env, seed, noise=noise, strategy=strategy)
    return {"success": ep.success, "steps": ep.steps, "unstable": ep.unstable}


def run_cell(args: tuple) -> dict:
    task, gripper, platform, episodes, strategy, noise, *rest = args
    variant = rest[0] if rest else "train"
    import gymnasium as gym

    import miga_envs

    t0 = time.perf_counter()
    env = gym.make(
        miga_envs.get_task_class(task).gym_id(),
        platform=platform,
        gripper=gripper,
        obs_type="state",
        variant=variant,
    )
    out = {
        "task": task,
        "gripper": gripper,
        "platform": platform,
        "strategy": strategy,
        "episodes": episodes,
        "variant": variant,
    }
    try:
        res = [run_episode(env, k, strategy, noise) for k in range(episodes)]
        out.update(
            successes=sum(r["success"] for r in res),
            unstable=sum(r["unstable"] for r in res),
            failed_seeds=[k for k, r in enumerate(res) if not r["success"]],
            mean_steps=sum(r["steps"] for r in res) / max(len(res), 1),
        )
    except Exception as err:  # a cell that cannot run is reported, not fatal
        out.update(
            successes=0, unstable=0, failed_seeds=list(range(episodes)), error=f"{type(err).__name__}: {err}"
        )
    finally:
        env.close()
    out["seconds"] = time.perf_counter() - t0
    return out


def run_cells(jobs: list[tuple], workers: int, progress: bool = True) -> list[dict]:
    results = []
    if workers <= 1:
        for j in jobs:
            results.append(run_cell(j))
            if progress:
                _progress(results[-1], len(results), len(jobs))
        return results
    with ProcessPoolExecutor(max_workers=workers) as pool:
        for r in pool.map(run_cell, jobs):
            results.append(r)
            if progress:
                _progress(r, len(results), len(jobs))
    return results


def _progress(r: dict, i: int, n: int) -> None:
    extra = (
        f" ERROR {r['error']}"
        if r.get("error")
        else (f" failed seeds {r['failed_seeds']}" if r["failed_seeds"] else "")
    )
    strat = f" [{r['strategy']}]" if r.get("strategy") else ""
    print(
        f"[{i}/{n}] {r['task']} {r['gripper']} {r['platform']}{strat}: {r['successes']}/{r['episodes']}"
        f" ({r['seconds']:.0f}s){extra}",
        file=sys.stderr,
        flush=True,
    )


# --- table ------------------------------------------------------------------------------------------------
def check_variant(tasks: list[dict], variant: str) -> None:
    """Exit with a clear message unless every selected task has the object variant ``variant``."""
    missing = [t["name"] for t in tasks if variant not in t["variants"]]
    if missing:
        have = sorted({v for t in tasks for v in t["variants"]})
        raise SystemExit(
            f"--variant {variant!r}: tasks {missing} do not have it; variants of the selected tasks: {have}"
        )


def markdown_table(results: list[dict], command: str) -> str:
    from miga_envs.robots import arm_names

    order = list(arm_names())
    plats = sorted({r["platform"] for r in results}, key=lambda p: order.index(p) if p in order else 99)
    rows: dict[tuple[str, str], dict[str, dict]] = defaultdict(dict)
    for r in results:
        rows[(r["task"], r["gripper"])][r["platform"]] = r
    from miga_taxonomy import default_taxonomy

    tax = default_taxonomy()
    variant = results[0].get("variant", "train") if results else "train"
    lines = [
        f"Expert success (episodes per cell: {results[0]['episodes'] if results else 0}; seeds 0..n-1; "
        f"object variant: {variant}).",
        "",
        f"Command: `{command}`",
        "",
        "| task | gripper (type) | " + " | ".join(plats) + " |",
        "|---|---|" + "---|" * len(plats),
    ]
    below = []
    total_s = total_n = 0
    for (task, g), cells in sorted(rows.items()):
        vals = []
        for p in plats:
            r = cells.get(p)
            if r is None:
                vals.append("")
                continue
            rate = r["successes"] / max(r["episodes"], 1)
            total_s += r["successes"]
            total_n += r["episodes"]
            mark = "" if rate >= GOAL else " **<90%**"
            if r.get("error"):
                mark = " (error)"
            if rate < GOAL:
                below.append(f"{task}/{g}/{p}")
            vals.append(f"{r['successes']}/{r['episodes']}{mark}")
        lines.append(f"| {task} | {g} ({tax.type_of(g)}) | " + " | ".join(vals) + " |")
    n_cells = sum(len(c) for c in rows.values())
    lines += [
        "",
        f"Overall: {total_s}/{total_n} episodes ({100 * total_s / max(total_n, 1):.1f} %); "
        f"{n_cells - len(below)}/{n_cells} cells at >= 90 %.",
    ]
    if below:
        lines.append("Cells below 90 %: " + ", ".join(below) + ".")
    return "\n".join(lines) + "\n"


def csv(names: Sequence[str] | None) -> str | None:
    """A list flag's names as the comma-separated text the selection functions take (None: all)."""
    return ",".join(names) if names else None


@dataclass
class ExpertSuccessConfig:
    """The flags of bench_expert_success.py."""

    # task names and / or categories, e.g. flat,StackTop; None: every benchmark task
    tasks: Names | None = None
    # gripper instances, e.g. franka_hand,ur10_suction_cup; None: every instance with a model
    grippers: Names | None = None
    # platforms, e.g. franka_panda,so101; None: every arm with a model
    platforms: Names | None = None
    # seeded episodes per cell (seeds 0..n-1)
    episodes: int = 20
    # expert noise level
    noise: float = 0.0
    # parallel worker processes
    workers: int = 1
    # markdown output file ('' for none)
    out: str = str(ROOT / "docs" / "expert_success.md")
    # also write the raw results here as JSON ('' for none)
    json: str = ""
    # object variant of every task: 'train' (training objects) or 'novel' (zero-shot objects)
    variant: str = "train"

    def __post_init__(self) -> None:
        for name in ("episodes", "workers"):
            if getattr(self, name) < 1:
                raise ValueError(f"--{name}={getattr(self, name)}: give a positive number")
        if self.noise < 0:
            raise ValueError(f"--noise={self.noise}: give a noise level >= 0")


def parse_args(argv: Sequence[str] | None = None) -> ExpertSuccessConfig:
    return parse(ExpertSuccessConfig, argv, prog="bench/bench_expert_success.py", description=__doc__)


def main(argv: list[str] | None = None) -> int:
    a = parse_args(argv)
    skipped: list[str] = []
    tasks = select_tasks(csv(a.tasks))
    check_variant(tasks, a.variant)
    cells = select_cells(tasks, csv(a.grippers), csv(a.platforms), skipped)
    if skipped:
        print(f"skipped {len(skipped)} unsupported cell(s), e.g. {skipped[0]}", file=sys.stderr)
    if not cells:
        raise SystemExit("no (task, gripper, platform) cell matches the selection")
    jobs = [(t, g, p, a.episodes, None, a.noise, a.variant) for t, g, p in cells]
    t0 = time.perf_counter()
    results = run_cells(jobs, a.workers)
    command = "python bench/bench_expert_success.py " + " ".join(argv if argv is not None else sys.argv[1:])
    table = markdown_table(results, command.strip())
    table += f"\nWall time: {time.perf_counter() - t0:.0f} s with {a.workers} worker(s).\n"
    if skipped:
        table += (
            f"\nSkipped {len(skipped)} cell(s) (the task refuses the platform or the cell, or the payload).\n"
        )
    print(table)
    if a.out:
        Path(a.out).parent.mkdir(parents=True, exist_ok=True)
        Path(a.out).write_text(table)
    if a.json:
        Path(a.json).write_text(json.dumps(results, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
