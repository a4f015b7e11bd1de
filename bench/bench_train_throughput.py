"""Samples per second of a real ``lerobot-train`` of tiny GVLA, with and without each speed-up.

The training run is the main job's (``scripts/main.sh``): tiny GVLA over pi0.5, two 64 px cameras,
batch 8, chunk 10, ``--num_workers=1``, on a MiGA dataset of FlatCan made by ``miga-generate``
(franka_hand and ur10_suction_cup) unless ``--dataset_root`` names one. Settings (``--settings``):

* ``before``: today's path before the speed-ups: ``--policy.trim_language_padding=false
  --policy.attention_implementation=eager --policy.optimizer_fused=false
  --policy.cpu_allocator_tuning=false``;
* ``+trim``, ``+sdpa``, ``+fused_adamw``, ``+allocator``: ``before`` with that one speed-up on;
* ``after``: the defaults (every speed-up on);
* ``all_streams``: the defaults, but the loader decodes every video stream of a sample (depth too),
  as LeRobot does without the plugin (``--policy.decode_unused_streams=true``).

The settings run in turn, ``--runs`` rounds, each round in the reverse order of the one before (a
change of the machine's load hits every setting alike). A run's samples/s is
``batch_size / (updt_s + data_s)`` over its log periods after the first (start-up and warm-up are in
the first); the figures are medians over runs, and each ratio is the median of the per-round ratios
to ``before``. ``--loss_steps`` (default 0: off) also trains ``before`` and ``after`` for that many
steps on each of ``--loss_seeds`` and prints the loss of the last log period of each run: the
speed-ups compute the same thing, so the two paths' losses on one seed should agree within the spread
between seeds. The CPU model and load average are printed.

    .venv/bin/python bench/bench_train_throughput.py --runs=3
    .venv/bin/python bench/bench_train_throughput.py --runs=0 --loss_steps=200 --loss_seeds=1000,1001,1002
"""

from __future__ import annotations

import json
import os
import re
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

PERIOD = re.compile(r"step:(\S+) .*?loss:([0-9.]+) .*?updt_s:([0-9.]+) data_s:([0-9.]+)")
BEFORE = [
    "--policy.trim_language_padding=false",
    "--policy.attention_implementation=eager",
    "--policy.optimizer_fused=false",
    "--policy.cpu_allocator_tuning=false",
]
#: setting name -> the policy flags of its runs
SETTINGS: dict[str, list[str]] = {
    "before": BEFORE,
    "+trim": [f for f in BEFORE if "trim_language_padding" not in f],
    "+sdpa": [f for f in BEFORE if "attention_implementation" not in f],
    "+fused_adamw": [f for f in BEFORE if "optimizer_fused" not in f],
    "+allocator": [f for f in BEFORE if "cpu_allocator_tuning" not in f],
    "after": [],
    "all_streams": ["--policy.decode_unused_streams=true"],
}


@dataclass
class ThroughputConfig:
    """The flags of bench_train_throughput.py."""

    # an existing MiGA dataset (else one is generated: FlatCan, two grippers)
    dataset_root: str | None = None
    # the dataset's repo id (LeRobot's name for it; nothing is fetched)
    repo_id: str = "local/bench_train_throughput"
    # pixels of each camera image of the generated dataset
    image_size: int = 64
    # episodes per gripper of the generated dataset
    episodes_per_cell: int = 6
    # lerobot-train --batch_size (the main job's: 8)
    batch_size: int = 8
    # training steps of each throughput run
    steps: int = 60
    # lerobot-train's log period (steps)
    log_freq: int = 10
    # rounds of every setting (medians); 0 skips the throughput runs
    runs: int = 3
    # lerobot-train --num_workers of every run
    num_workers: int = 1
    # the settings to compare (the first is the reference of the ratios)
    settings: Names = field(
        default_factory=lambda: Names(["before", "+trim", "+sdpa", "+fused_adamw", "+allocator", "after"])
    )
    # steps of each loss-check run (0: no loss check)
    loss_steps: int = 0
    # training seeds of the loss check
    loss_seeds: Names = field(default_factory=lambda: Names(["1000", "1001", "1002"]))
    # also write the results to this JSON file
    json: str | None = None

    def __post_init__(self) -> None:
        for name in ("image_size", "episodes_per_cell", "batch_size", "steps", "log_freq"):
            if getattr(self, name) < 1:
                raise ValueError(f"--{name}={getattr(self, name)}: give a positive number")
        if self.runs < 0 or self.loss_steps < 0:
            raise ValueError("--runs and --loss_steps must be >= 0")
        unknown = [s for s in self.settings if s not in SETTINGS]
        if unknown or not self.settings:
            raise ValueError(f"--settings={unknown or '[]'}: valid settings are {', '.join(SETTINGS)}")
        if self.steps < 2 * self.log_freq:
            raise ValueError(f"--steps={self.steps}: needs at least two log periods of {self.log_freq}")


def make_dataset(root: Path, cfg: ThroughputConfig) -> None:
    cmd = [
        console_tool("miga-generate"),
        f"--repo_id={cfg.repo_id}",
        f"--root={root}",
        "--tasks=[FlatCan]",
        "--platforms=[franka_panda]",
        "--grippers=[franka_hand,ur10_suction_cup]",
        f"--episodes_per_cell={cfg.episodes_per_cell}",
        f"--image_size={cfg.image_size}",
        "--num_workers=0",
        "--seed=0",
    ]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise SystemExit(f"miga-generate failed:\n{(proc.stdout + proc.stderr)[-3000:]}")


def train_once(cfg: ThroughputConfig, root: Path, flags: list[str], steps: int, seed: int, out: Path) -> dict:
    """One ``lerobot-train`` run at the main job's settings; its periods' figures."""
    cmd = [
        console_tool("lerobot-train"),
        "--policy.type=gvla",
        "--policy.backbone=pi05",
        "--policy.backbone_size=tiny",
        "--policy.device=cpu",
        "--policy.push_to_hub=false",
        "--policy.chunk_size=10",
        "--policy.n_action_steps=10",
        "--policy.optimizer_lr=3e-4",
        "--policy.scheduler_warmup_steps=100",
        f"--policy.scheduler_decay_steps={max(steps, 800)}",
        *flags,
        f"--dataset.repo_id={cfg.repo_id}",
        f"--dataset.root={root}",
        "--dataset.video_backend=pyav",
        f"--batch_size={cfg.batch_size}",
        f"--num_workers={cfg.num_workers}",
        f"--steps={steps}",
        f"--log_freq={cfg.log_freq}",
        "--save_checkpoint=false",
        "--wandb.enable=false",
        f"--seed={seed}",
        f"--output_dir={out}",
    ]
    env = dict(os.environ, HF_HUB_OFFLINE="1", WANDB_MODE="disabled")
    start = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env)
    wall = time.perf_counter() - start
    shutil.rmtree(out, ignore_errors=True)
    log = proc.stdout + proc.stderr
    if proc.returncode != 0:
        raise SystemExit(f"lerobot-train failed ({' '.join(cmd)}):\n{log[-4000:]}")
    periods = [(float(loss), float(u), float(d)) for _, loss, u, d in PERIOD.findall(log)]
    if len(periods) < 2:
        raise SystemExit(f"lerobot-train logged {len(periods)} period(s); raise --steps / lower --log_freq")
    steady = periods[1:]
    update = statistics.mean(u for _, u, _ in steady)
    data = statistics.mean(d for _, _, d in steady)
    return {
        "update_s": update,
        "data_s": data,
        "samples_per_s": cfg.batch_size / (update + data),
        "last_loss": periods[-1][0],
        "wall_s": wall,
    }


def throughput(cfg: ThroughputConfig, root: Path, scratch: Path) -> dict:
    names = list(cfg.settings)
    runs: dict[str, list[dict]] = {name: [] for name in names}
    for r in range(cfg.runs):
        for name in names if r % 2 == 0 else names[::-1]:
            out = scratch / f"run_{r}_{len(runs[name])}_{abs(hash(name))}"
            runs[name].append(train_once(cfg, root, SETTINGS[name], cfg.steps, 1000, out))
            print(f"  round {r}: {name}: {runs[name][-1]['samples_per_s']:.2f} samples/s", flush=True)
    ref = names[0]
    results = {}
    for name in names:
        res = {k: statistics.median(run[k] for run in runs[name]) for k in runs[name][0]}
        res["ratio_to_" + ref] = statistics.median(
            a["samples_per_s"] / b["samples_per_s"] for a, b in zip(runs[name], runs[ref], strict=True)
        )
        res["runs"] = runs[name]
        results[name] = res
    return results


def loss_check(cfg: ThroughputConfig, root: Path, scratch: Path) -> dict:
    out: dict = {}
    for seed in [int(s) for s in cfg.loss_seeds]:
        for name in ("before", "after"):
            run = train_once(cfg, root, SETTINGS[name], cfg.loss_steps, seed, scratch / f"loss_{seed}_{name}")
            out.setdefault(str(seed), {})[name] = run["last_loss"]
            print(f"  seed {seed}: {name}: loss {run['last_loss']:.4f} at step {cfg.loss_steps}", flush=True)
    return out


def main(argv: Sequence[str] | None = None) -> int:
    cfg = parse(ThroughputConfig, argv, prog="bench/bench_train_throughput.py", description=__doc__)
    scratch = Path(tempfile.mkdtemp(prefix="bench_train_throughput_"))
    try:
        root = Path(cfg.dataset_root) if cfg.dataset_root else scratch / "dataset"
        if cfg.dataset_root is None:
            make_dataset(root, cfg)
        machine = machine_line()
        print(
            f"# lerobot-train, tiny gvla over pi0.5, batch {cfg.batch_size}, num_workers {cfg.num_workers}, "
            f"{cfg.steps} steps per run, medians of {cfg.runs} runs; dataset {root}; {machine}",
            flush=True,
        )
        report: dict = {"machine": machine, "config": {k: str(v) for k, v in vars(cfg).items()}}
        if cfg.runs:
            results = throughput(cfg, root, scratch)
            ref = cfg.settings[0]
            print(f"{'setting':<14}{'samples/s':>10}{'update s':>10}{'data s':>9}{'x ' + ref:>12}")
            for name, res in results.items():
                print(
                    f"{name:<14}{res['samples_per_s']:>10.2f}{res['update_s']:>10.3f}{res['data_s']:>9.3f}"
                    f"{res['ratio_to_' + ref]:>12.2f}"
                )
            report["throughput"] = results
        if cfg.loss_steps:
            losses = loss_check(cfg, root, scratch)
            before = [v["before"] for v in losses.values()]
            diffs = [v["after"] - v["before"] for v in losses.values()]
            spread = statistics.pstdev(before) if len(before) > 1 else float("nan")
            print(f"loss at step {cfg.loss_steps} (last log period), before -> after, per seed:")
            for seed, v in losses.items():
                print(
                    f"  seed {seed}: {v['before']:.4f} -> {v['after']:.4f} ({v['after'] - v['before']:+.4f})"
                )
            print(
                f"largest |after - before| {max(abs(d) for d in diffs):.4f}; spread of 'before' between "
                f"seeds (std) {spread:.4f}"
            )
            report["loss_check"] = {"steps": cfg.loss_steps, "per_seed": losses, "before_std": spread}
        if cfg.json:
            Path(cfg.json).write_text(json.dumps(report, indent=2))
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
