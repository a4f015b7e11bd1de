"""Samples per second of a real ``lerobot-train`` of tiny GVLA, with and without each speed-up.

The training run is the main job's (``scripts/main.sh``): tiny GVLA over pi0.5, two 64 px cameras,
batch 8, chunk 10, on a MiGA dataset of FlatCan made by ``miga-generate`` (franka_hand and
ur10_suction_cup, 12 episodes, 602 frames) unless ``--dataset_root`` names one. Settings
(``--settings``):

* ``before``: the path before the speed-ups: ``--policy.trim_language_padding=false
  --policy.attention_implementation=eager --policy.optimizer_fused=false
  --policy.cpu_allocator_tuning=false --policy.decoded_frame_cache_mb=0``, ``--num_workers`` (1);
* ``+trim``, ``+sdpa``, ``+fused_adamw``, ``+allocator``, ``+frame_cache``: ``before`` with that one
  speed-up on;
* ``after``: the defaults (every speed-up on), ``--num_workers`` (1);
* ``after_in_process``: the defaults with ``--num_workers=0`` (the main job's loader: with decoded
  frames kept, a loader process has too little left to do to pay for the core it takes);
* ``before_in_process``: ``before`` with ``--num_workers=0`` (with ``after_in_process`` in the loss
  check: the speed-ups on the in-process loader's data order);
* ``all_streams``: the defaults, but the loader decodes every video stream of a sample (depth too),
  as LeRobot does without the plugin (``--policy.decode_unused_streams=true``).

The settings run in turn, ``--runs`` rounds, each round in the reverse order of the one before (a
change of the machine's load hits every setting alike). A run's samples/s is
``batch_size / (updt_s + data_s)`` over its log periods after the first (start-up and warm-up are in
the first), and again over the periods that start after the first epoch (once every frame has
been read: what a long run settles to); the figures are medians over runs, and each ratio is the
median of the per-round ratios to the first setting. A run is ``--steps`` long (240: 3.2 epochs of the default dataset; the
decoded-frame cache helps from the second epoch on, so shorter runs understate it and longer ones,
such as the main job's 800 steps, gain more).

``--loss_steps`` (default 0: off) also trains each of ``--loss_settings`` for that many steps on each
of ``--loss_seeds`` and prints the loss of the last log period of each run. The speed-ups compute the
same thing, so at one ``--num_workers`` the losses agree with ``before``'s. From the second epoch on,
the data order and the noise draws of a ``lerobot-train`` run depend on its number of loader workers
(PyTorch's single-process loader starts a new iterator, which takes one draw of the global RNG, at
every epoch; a persistent worker's iterator is reused), so ``after_in_process`` trains on another
order of the same samples and its loss should agree within the spread between seeds. The CPU model and
load average are printed.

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

PERIOD = re.compile(r"step:(\S+) .*?epch:([0-9.]+) loss:([0-9.]+) .*?updt_s:([0-9.]+) data_s:([0-9.]+)")
BEFORE = [
    "--policy.trim_language_padding=false",
    "--policy.attention_implementation=eager",
    "--policy.optimizer_fused=false",
    "--policy.cpu_allocator_tuning=false",
    "--policy.decoded_frame_cache_mb=0",
]
#: setting name -> the policy flags of its runs
SETTINGS: dict[str, list[str]] = {
    "before": BEFORE,
    "+trim": [f for f in BEFORE if "trim_language_padding" not in f],
    "+sdpa": [f for f in BEFORE if "attention_implementation" not in f],
    "+fused_adamw": [f for f in BEFORE if "optimizer_fused" not in f],
    "+allocator": [f for f in BEFORE if "cpu_allocator_tuning" not in f],
    "+frame_cache": [f for f in BEFORE if "decoded_frame_cache_mb" not in f],
    "after": [],
    "after_in_process": [],
    "before_in_process": BEFORE,
    "all_streams": ["--policy.decode_unused_streams=true"],
}
#: settings whose runs load in the training process (--num_workers=0) whatever --num_workers says
IN_PROCESS = {"after_in_process", "before_in_process"}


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
    # training steps of each throughput run (the default dataset's 602 frames are 75 steps at batch 8:
    # 240 steps are 3.2 epochs, the first of which the decoded-frame cache cannot help)
    steps: int = 240
    # lerobot-train's log period (steps)
    log_freq: int = 10
    # rounds of every setting (medians); 0 skips the throughput runs
    runs: int = 3
    # lerobot-train --num_workers of every run
    num_workers: int = 1
    # the settings to compare (the first is the reference of the ratios)
    settings: Names = field(
        default_factory=lambda: Names(["before", "+frame_cache", "after", "after_in_process"])
    )
    # steps of each loss-check run (0: no loss check)
    loss_steps: int = 0
    # training seeds of the loss check
    loss_seeds: Names = field(default_factory=lambda: Names(["1000", "1001", "1002"]))
    # the settings of the loss check (the first is the reference)
    loss_settings: Names = field(default_factory=lambda: Names(["before", "after", "after_in_process"]))
    # also write the results to this JSON file
    json: str | None = None

    def __post_init__(self) -> None:
        for name in ("image_size", "episodes_per_cell", "batch_size", "steps", "log_freq"):
            if getattr(self, name) < 1:
                raise ValueError(f"--{name}={getattr(self, name)}: give a positive number")
        if self.runs < 0 or self.loss_steps < 0:
            raise ValueError("--runs and --loss_steps must be >= 0")
        for flag in ("settings", "loss_settings"):
            names = getattr(self, flag)
            unknown = [s for s in names if s not in SETTINGS]
            if unknown or not names:
                raise ValueError(f"--{flag}={unknown or '[]'}: valid settings are {', '.join(SETTINGS)}")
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


def train_once(cfg: ThroughputConfig, root: Path, setting: str, steps: int, seed: int, out: Path) -> dict:
    """One ``lerobot-train`` run of ``setting`` at the main job's settings; its periods' figures."""
    flags = SETTINGS[setting]
    workers = 0 if setting in IN_PROCESS else cfg.num_workers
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
        f"--num_workers={workers}",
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
    periods = [(float(e), float(loss), float(u), float(d)) for _, e, loss, u, d in PERIOD.findall(log)]
    if len(periods) < 2:
        raise SystemExit(f"lerobot-train logged {len(periods)} period(s); raise --steps / lower --log_freq")
    after_first = periods[1:]
    update = statistics.mean(u for _, _, u, _ in after_first)
    data = statistics.mean(d for _, _, _, d in after_first)
    # the periods that start after the first epoch: what a long run settles to once every frame
    # has been read (the decoded-frame cache's steady state)
    per_period = periods[1][0] - periods[0][0]
    later = [p for p in after_first if p[0] - per_period >= 1.0]
    later_s = statistics.mean(u + d for _, _, u, d in later) if later else float("nan")
    return {
        "update_s": update,
        "data_s": data,
        "samples_per_s": cfg.batch_size / (update + data),
        "samples_per_s_after_epoch_1": cfg.batch_size / later_s,
        "last_loss": periods[-1][1],
        "wall_s": wall,
    }


def throughput(cfg: ThroughputConfig, root: Path, scratch: Path) -> dict:
    names = list(cfg.settings)
    runs: dict[str, list[dict]] = {name: [] for name in names}
    for r in range(cfg.runs):
        for name in names if r % 2 == 0 else names[::-1]:
            out = scratch / f"run_{r}_{len(runs[name])}_{abs(hash(name))}"
            runs[name].append(train_once(cfg, root, name, cfg.steps, 1000, out))
            last = runs[name][-1]
            print(
                f"  round {r}: {name}: {last['samples_per_s']:.2f} samples/s "
                f"({last['samples_per_s_after_epoch_1']:.2f} after the first epoch)",
                flush=True,
            )
    ref = names[0]
    results = {}
    for name in names:
        res = {k: statistics.median(run[k] for run in runs[name]) for k in runs[name][0]}
        for metric, label in (
            ("samples_per_s", "ratio_to_"),
            ("samples_per_s_after_epoch_1", "late_ratio_to_"),
        ):
            res[label + ref] = statistics.median(
                a[metric] / b[metric] for a, b in zip(runs[name], runs[ref], strict=True)
            )
        res["runs"] = runs[name]
        results[name] = res
    return results


def loss_check(cfg: ThroughputConfig, root: Path, scratch: Path) -> dict:
    out: dict = {}
    for seed in [int(s) for s in cfg.loss_seeds]:
        for name in cfg.loss_settings:
            run = train_once(cfg, root, name, cfg.loss_steps, seed, scratch / f"loss_{seed}_{name}")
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
            print(
                f"{'setting':<18}{'samples/s':>10}{'update s':>10}{'data s':>9}{'x ' + ref:>10}"
                f"{'after epoch 1':>15}{'x ' + ref:>10}"
            )
            for name, res in results.items():
                print(
                    f"{name:<18}{res['samples_per_s']:>10.2f}{res['update_s']:>10.3f}{res['data_s']:>9.3f}"
                    f"{res['ratio_to_' + ref]:>10.2f}{res['samples_per_s_after_epoch_1']:>15.2f}"
                    f"{res['late_ratio_to_' + ref]:>10.2f}"
                )
            report["throughput"] = results
        if cfg.loss_steps:
            losses = loss_check(cfg, root, scratch)
            ref, others = cfg.loss_settings[0], list(cfg.loss_settings)[1:]
            refs = [v[ref] for v in losses.values()]
            spread = statistics.pstdev(refs) if len(refs) > 1 else float("nan")
            print(
                f"loss at step {cfg.loss_steps} (last log period), per seed: " + " / ".join(cfg.loss_settings)
            )
            for seed, v in losses.items():
                print(f"  seed {seed}: " + " / ".join(f"{v[n]:.4f}" for n in cfg.loss_settings))
            largest = {n: max(abs(v[n] - v[ref]) for v in losses.values()) for n in others}
            for n, d in largest.items():
                print(f"largest |{n} - {ref}| {d:.4f}")
            print(f"spread of '{ref}' between seeds (std) {spread:.4f}")
            report["loss_check"] = {
                "steps": cfg.loss_steps,
                "per_seed": losses,
                "reference": ref,
                "reference_std": spread,
                "largest_difference": largest,
            }
        if cfg.json:
            Path(cfg.json).write_text(json.dumps(report, indent=2))
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
