"""Samples per second of a real ``lerobot-train`` of tiny GVLA on a MiGA dataset with depth videos.

Two settings, in alternating order, a few runs each:

* ``all streams`` (before): ``--policy.decode_unused_streams=true``, LeRobot's reader decodes every
  video stream of every sample (RGB and depth);
* ``used streams`` (after, the default): only the streams the policy reads (its RGB cameras).

for ``--num_workers`` 0 and 1. Each run trains ``--steps`` steps at ``--batch_size`` and logs every
``--log_freq`` steps; ``lerobot-train`` logs the mean update time (``updt_s``) and the mean time
spent waiting for data (``data_s``) of each log period. A run's samples/s is
``batch_size / (updt_s + data_s)`` over its log periods after the first (start-up, worker spawn and
warm-up are in the first). The figures are medians over the runs of each setting.

The dataset is made by ``miga-generate`` (Minimal task, two grippers, RGB + depth cameras) unless
``--dataset_root`` names one.

    .venv/bin/python bench/bench_train_throughput.py --runs 2
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

BIN = Path(sys.executable).parent
PERIOD = re.compile(r"step:(\S+) .*?updt_s:([0-9.]+) data_s:([0-9.]+)")
SETTINGS = {"all streams": "true", "used streams": "false"}


def _tool(name: str) -> str:
    return shutil.which(name, path=str(BIN)) or name


def make_dataset(root: Path, repo_id: str, image_size: int, episodes_per_cell: int) -> None:
    cmd = [
        _tool("miga-generate"),
        f"--repo_id={repo_id}",
        f"--root={root}",
        "--tasks=[Minimal]",
        "--platforms=[franka_panda]",
        "--grippers=[franka_hand,ur10_suction_cup]",
        f"--episodes_per_cell={episodes_per_cell}",
        "--failure_rate=0",
        f"--image_size={image_size}",
        "--depth=true",
        "--num_workers=0",
    ]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise SystemExit(f"miga-generate failed:\n{(proc.stdout + proc.stderr)[-3000:]}")


def video_streams(root: Path) -> tuple[list[str], list[str]]:
    info = json.loads((root / "meta" / "info.json").read_text())
    videos = [k for k, ft in info["features"].items() if ft.get("dtype") == "video"]
    depth = [k for k in videos if (info["features"][k].get("info") or {}).get("is_depth_map")]
    return videos, depth


def train_once(args, root: Path, repo_id: str, decode_all: str, workers: int, out: Path) -> dict:
    cmd = [
        _tool("lerobot-train"),
        "--policy.type=gvla",
        "--policy.backbone_size=tiny",
        "--policy.device=cpu",
        "--policy.push_to_hub=false",
        f"--policy.decode_unused_streams={decode_all}",
        f"--dataset.repo_id={repo_id}",
        f"--dataset.root={root}",
        f"--batch_size={args.batch_size}",
        f"--num_workers={workers}",
        f"--steps={args.steps}",
        f"--log_freq={args.log_freq}",
        f"--save_freq={args.steps * 10}",
        "--save_checkpoint=false",
        "--wandb.enable=false",
        f"--output_dir={out}",
    ]
    env = dict(os.environ, HF_HUB_OFFLINE="1", WANDB_MODE="disabled")
    if args.threads:
        env["OMP_NUM_THREADS"] = str(args.threads)
    start = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env)
    wall = time.perf_counter() - start
    log = proc.stdout + proc.stderr
    if proc.returncode != 0:
        raise SystemExit(f"lerobot-train failed ({' '.join(cmd)}):\n{log[-4000:]}")
    periods = [(float(u), float(d)) for _, u, d in PERIOD.findall(log)]
    if len(periods) < 2:
        raise SystemExit(f"lerobot-train logged {len(periods)} period(s); raise --steps / lower --log_freq")
    steady = periods[1:]
    update = statistics.mean(u for u, _ in steady)
    data = statistics.mean(d for _, d in steady)
    return {
        "update_s": update,
        "data_s": data,
        "samples_per_s": args.batch_size / (update + data),
        "wall_s": wall,
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dataset_root", type=Path, default=None, help="an existing MiGA dataset with depth")
    parser.add_argument("--repo_id", default="local/bench_train_throughput")
    parser.add_argument("--image_size", type=int, default=64)
    parser.add_argument("--episodes_per_cell", type=int, default=2)
    parser.add_argument("--batch_size", type=int, default=8)
    parser.add_argument("--steps", type=int, default=30)
    parser.add_argument("--log_freq", type=int, default=10)
    parser.add_argument("--runs", type=int, default=3, help="runs of each setting (medians)")
    parser.add_argument("--workers", default="0,1", help="num_workers values, comma-separated")
    parser.add_argument("--threads", type=int, default=0, help="OMP_NUM_THREADS of the runs (0: unset)")
    parser.add_argument("--json", default=None, help="also write the results to this file")
    args = parser.parse_args()

    scratch = Path(tempfile.mkdtemp(prefix="bench_train_throughput_"))
    try:
        root = args.dataset_root
        if root is None:
            root = scratch / "dataset"
            make_dataset(root, args.repo_id, args.image_size, args.episodes_per_cell)
        videos, depth = video_streams(root)
        if not depth:
            raise SystemExit(
                f"{root} has no depth video stream (video streams: {videos}): nothing to compare"
            )
        load = os.getloadavg()
        results: dict = {}
        for workers in [int(w) for w in args.workers.split(",")]:
            runs: dict[str, list[dict]] = {name: [] for name in SETTINGS}
            for r in range(args.runs):
                order = list(SETTINGS) if r % 2 == 0 else list(reversed(list(SETTINGS)))
                for name in order:
                    out = scratch / f"run_{workers}_{r}_{name.split()[0]}"
                    runs[name].append(train_once(args, root, args.repo_id, SETTINGS[name], workers, out))
                    shutil.rmtree(out, ignore_errors=True)
            results[workers] = {
                name: {k: statistics.median(run[k] for run in v) for k in v[0]} for name, v in runs.items()
            }
        print(
            f"# lerobot-train, tiny gvla, batch {args.batch_size}, {args.steps} steps, medians of {args.runs} runs; "
            f"dataset {root} ({len(videos)} video streams, {len(depth)} of them depth); "
            "load average before: " + ", ".join(f"{v:.2f}" for v in load) + f" on {os.cpu_count()} CPUs"
        )
        for workers, res in results.items():
            before, after = res["all streams"], res["used streams"]
            print(
                f"num_workers={workers}: every stream decoded {before['samples_per_s']:.2f} samples/s "
                f"(update {before['update_s']:.3f} s + data {before['data_s']:.3f} s per step); only the "
                f"policy's streams {after['samples_per_s']:.2f} samples/s (update {after['update_s']:.3f} s + "
                f"data {after['data_s']:.3f} s); ratio x{after['samples_per_s'] / before['samples_per_s']:.2f}"
            )
        if args.json:
            Path(args.json).write_text(json.dumps({str(k): v for k, v in results.items()}, indent=2))
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
