"""Cells per minute of a real ``miga-benchmark`` sweep: worker processes with and without their
preload, and the default (no workers for a small batch).

``miga-benchmark`` runs lerobot-eval's rollouts cell after cell; with ``--eval.use_async_envs=true``
each cell starts its own worker processes (LeRobot's lazy async vector env, ``forkserver``). A worker
unpickles its env factory, which imports torch, LeRobot and MuJoCo: seconds per worker, for every
cell. With ``--env.preload_worker_modules=true`` (the default) the forkserver imports them once
for the whole sweep and every worker inherits them; and a cell of fewer than
``--env.async_min_envs`` envs runs in the evaluating process. Settings (``--settings``):

* ``workers, no preload``: worker processes for every cell, each importing the env code (before:
  ``--eval.use_async_envs=true --env.async_min_envs=1 --env.preload_worker_modules=false``);
* ``workers, preload``: worker processes, the env code imported once by their forkserver
  (``--eval.use_async_envs=true --env.async_min_envs=1``);
* ``default``: no flag: a batch below ``--env.async_min_envs`` (4) runs in the evaluating process.

The sweep is every benchmark task of a category (``--category``, default ``flat``: 9 cells) with one
gripper on one arm, ``--episodes`` episodes per cell at batch ``--episodes`` and ``--episode_length``
control steps, so that starting a cell, not the rollouts, is what is timed. The checkpoint is a tiny
gvla trained for two steps on a ``miga-generate`` dataset of that gripper (``--checkpoint`` uses
another). The settings run in turn, ``--runs`` rounds, each round in the reverse order of the one
before; a run's figure is cells / wall minutes of the whole command (start-up included), the
medians over runs are printed with the CPU model and load average.

    .venv/bin/python bench/bench_eval_startup.py --runs=1
"""

from __future__ import annotations

import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_machine import console_tool, machine_line
from miga_cli import Names, parse

WORKERS = ["--eval.use_async_envs=true", "--env.async_min_envs=1"]
SETTINGS: dict[str, list[str]] = {
    "workers, no preload": [*WORKERS, "--env.preload_worker_modules=false"],
    "workers, preload": WORKERS,
    "default": [],
}


@dataclass
class EvalStartupConfig:
    """The flags of bench_eval_startup.py."""

    # a gvla checkpoint folder (else a tiny one is trained for two steps)
    checkpoint: str | None = None
    # the benchmark tasks of this category are the sweep's cells (flat, stacked, constrained, semantic)
    category: str = "flat"
    # the gripper instance of every cell
    gripper: str = "franka_hand"
    # the arm of every cell
    platform: str = "franka_panda"
    # episodes per cell, all at once (lerobot-eval's --eval.batch_size: the worker processes per cell)
    episodes: int = 2
    # control steps per episode
    episode_length: int = 10
    # camera image size in pixels
    image_size: int = 64
    # rounds of every setting (medians)
    runs: int = 1
    # the settings to compare (the first is the reference of the ratios)
    settings: Names = field(default_factory=lambda: Names(list(SETTINGS)))
    # also write the results to this JSON file
    json: str | None = None

    def __post_init__(self) -> None:
        for name in ("episodes", "episode_length", "image_size", "runs"):
            if getattr(self, name) < 1:
                raise ValueError(f"--{name}={getattr(self, name)}: give a positive number")
        unknown = [s for s in self.settings if s not in SETTINGS]
        if unknown or not self.settings:
            raise ValueError(f"--settings={unknown or '[]'}: valid settings are {', '.join(SETTINGS)}")


def _run(cmd: list[str], what: str) -> str:
    env = dict(os.environ, HF_HUB_OFFLINE="1", WANDB_MODE="disabled")
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env)
    if proc.returncode != 0:
        raise SystemExit(f"{what} failed ({' '.join(cmd)}):\n{(proc.stdout + proc.stderr)[-4000:]}")
    return proc.stdout + proc.stderr


def make_checkpoint(cfg: EvalStartupConfig, scratch: Path) -> Path:
    data, out = scratch / "dataset", scratch / "train"
    _run(
        [
            console_tool("miga-generate"),
            "--repo_id=local/bench_eval_startup",
            f"--root={data}",
            "--tasks=[Minimal]",
            f"--platforms=[{cfg.platform}]",
            f"--grippers=[{cfg.gripper}]",
            "--episodes_per_cell=2",
            f"--image_size={cfg.image_size}",
            "--num_workers=0",
        ],
        "miga-generate",
    )
    _run(
        [
            console_tool("lerobot-train"),
            "--policy.type=gvla",
            "--policy.backbone_size=tiny",
            "--policy.device=cpu",
            "--policy.push_to_hub=false",
            "--policy.chunk_size=10",
            "--policy.n_action_steps=10",
            "--dataset.repo_id=local/bench_eval_startup",
            f"--dataset.root={data}",
            "--dataset.video_backend=pyav",
            "--batch_size=2",
            "--steps=2",
            "--save_freq=2",
            "--num_workers=0",
            "--wandb.enable=false",
            f"--output_dir={out}",
        ],
        "lerobot-train",
    )
    return out / "checkpoints" / "last" / "pretrained_model"


def sweep_once(cfg: EvalStartupConfig, ckpt: Path, flags: list[str], out: Path) -> dict:
    cmd = [
        console_tool("miga-benchmark"),
        f"--policy.path={ckpt}",
        "--policy.device=cpu",
        f"--env.task={cfg.category}",
        f"--env.grippers=[{cfg.gripper}]",
        f"--env.platforms=[{cfg.platform}]",
        f"--env.image_size={cfg.image_size}",
        f"--env.episode_length={cfg.episode_length}",
        f"--eval.n_episodes={cfg.episodes}",
        f"--eval.batch_size={cfg.episodes}",
        *flags,
        f"--output_dir={out}",
    ]
    start = time.perf_counter()
    _run(cmd, "miga-benchmark")
    wall = time.perf_counter() - start
    info = json.loads((out / "eval_info.json").read_text())
    cells = len(info.get("per_group") or info.get("per_task") or {})
    shutil.rmtree(out, ignore_errors=True)
    return {"wall_s": wall, "cells": cells, "cells_per_min": 60.0 * cells / wall}


def main(argv: Sequence[str] | None = None) -> int:
    cfg = parse(EvalStartupConfig, argv, prog="bench/bench_eval_startup.py", description=__doc__)
    scratch = Path(tempfile.mkdtemp(prefix="bench_eval_startup_"))
    try:
        ckpt = Path(cfg.checkpoint) if cfg.checkpoint else make_checkpoint(cfg, scratch)
        machine = machine_line()
        print(
            f"# miga-benchmark --env.task={cfg.category}, {cfg.gripper} on {cfg.platform}, {cfg.episodes} "
            f"episodes per cell at once, {cfg.episode_length} steps each; {machine}",
            flush=True,
        )
        names = list(cfg.settings)
        runs: dict[str, list[dict]] = {n: [] for n in names}
        for r in range(cfg.runs):
            for name in names if r % 2 == 0 else names[::-1]:
                runs[name].append(
                    sweep_once(cfg, ckpt, SETTINGS[name], scratch / f"eval_{r}_{len(runs[name])}")
                )
                res = runs[name][-1]
                print(f"  round {r}: {name}: {res['cells']} cells in {res['wall_s']:.1f} s", flush=True)
        ref = names[0]
        print(f"{'setting':<20}{'cells':>6}{'wall s':>9}{'cells/min':>11}{'x ' + ref:>22}")
        results = {}
        for name in names:
            med = {k: statistics.median(run[k] for run in runs[name]) for k in runs[name][0]}
            med["ratio"] = statistics.median(
                a["cells_per_min"] / b["cells_per_min"] for a, b in zip(runs[name], runs[ref], strict=True)
            )
            results[name] = med
            print(
                f"{name:<20}{med['cells']:>6.0f}{med['wall_s']:>9.1f}{med['cells_per_min']:>11.2f}{med['ratio']:>22.2f}"
            )
        if cfg.json:
            Path(cfg.json).write_text(
                json.dumps({"machine": machine, "results": results, "runs": runs}, indent=2)
            )
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
