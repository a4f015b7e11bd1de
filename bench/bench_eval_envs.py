"""Peak processes and memory of ``--env.task=all`` env sets for lerobot-eval (lazy envs).

    python bench/bench_eval_envs.py [--n_envs 2] [--preset paper_sim] [--cells 3]

Creates the env set of the preset (every cell, lazily), reports processes and resident memory
after creation, then evaluates the first ``--cells`` cells the way lerobot-eval does (reset, a few
random steps, close) and reports the peaks: with lazy envs the peak is one cell's worker processes,
not one per cell.
"""

from __future__ import annotations

import contextlib
import threading
import time
from collections.abc import Sequence
from dataclasses import dataclass

import psutil

from miga_cli import parse


def _sample() -> tuple[int, float]:
    me = psutil.Process()
    procs = [me, *me.children(recursive=True)]
    rss = 0.0
    for p in procs:
        with contextlib.suppress(psutil.Error):
            rss += p.memory_info().rss
    return len(procs), rss / 2**20


@dataclass
class EvalEnvsConfig:
    """The flags of bench_eval_envs.py."""

    # the benchmark preset whose env set to create (lerobot_gvla.benchmark.protocol), e.g. paper_sim
    preset: str = "paper_sim"
    # envs per cell (lerobot-eval's --eval.batch_size), each a worker process
    n_envs: int = 2
    # cells to evaluate one after the other after creating the set
    cells: int = 3
    # random steps per evaluated cell
    steps: int = 5
    # camera image size in pixels
    image_size: int = 64

    def __post_init__(self) -> None:
        for name in ("n_envs", "cells", "steps", "image_size"):
            if getattr(self, name) < 1:
                raise ValueError(f"--{name}={getattr(self, name)}: give a positive number")


def parse_args(argv: Sequence[str] | None = None) -> EvalEnvsConfig:
    return parse(EvalEnvsConfig, argv, prog="bench/bench_eval_envs.py", description=__doc__)


def main(argv: Sequence[str] | None = None) -> None:
    args = parse_args(argv)

    from lerobot_gvla.benchmark.protocol import get_preset
    from lerobot_gvla.env_config import MigaEnvConfig

    preset = get_preset(args.preset)
    cfg = MigaEnvConfig(
        task=preset.task,
        platforms=list(preset.platforms),
        grippers=preset.resolved_grippers(),
        image_size=args.image_size,
    )
    peak = {"procs": 0, "rss": 0.0}
    stop = threading.Event()

    def watch() -> None:
        while not stop.is_set():
            n, rss = _sample()
            peak["procs"], peak["rss"] = max(peak["procs"], n), max(peak["rss"], rss)
            time.sleep(0.05)

    threading.Thread(target=watch, daemon=True).start()
    n0, rss0 = _sample()
    t0 = time.time()
    envs = cfg.create_envs(n_envs=args.n_envs, use_async_envs=True)
    n1, rss1 = _sample()
    print(f"preset {args.preset}: {len(envs)} cells, n_envs={args.n_envs}")
    print(
        f"before: {n0} processes, {rss0:.0f} MiB; after creating every cell ({time.time() - t0:.1f} s): {n1} processes, {rss1:.0f} MiB"
    )
    for group in list(envs)[: args.cells]:
        vec = envs[group][0]
        vec.reset(seed=list(range(args.n_envs)))
        for _ in range(args.steps):
            vec.step(vec.call("action_space")[0].sample()[None].repeat(args.n_envs, 0))
        vec.close()
    stop.set()
    time.sleep(0.1)
    print(
        f"peak while evaluating {args.cells} cells one after the other: {peak['procs']} processes, "
        f"{peak['rss']:.0f} MiB (eager creation would start {len(envs) * args.n_envs} worker processes)"
    )


if __name__ == "__main__":
    main()
