"""``miga-generate`` throughput: datatrove's local executor against the former worker pool.

Variants, each run as a fresh ``python`` process on the same plan (one cell, ``--episodes``
episodes in parts of ``--episodes_per_part``; the datatrove runs use one shard per part):

* ``pool``: the worker pool ``miga-generate`` had before it ran on datatrove
  (``concurrent.futures.ProcessPoolExecutor``, spawn, one part per task, parts merged at the end),
  loaded from the commit :data:`POOL_COMMIT` of this repository (``git show``);
* ``local``: ``--executor=local`` (datatrove's ``LocalPipelineExecutor``, spawn, one shard per
  task, the shards merged and validated at the end);
* ``local_novalidate``: the same without the final validation (the pool did not validate);
* ``inprocess``: ``--num_workers=0``, every shard in the driver process (one core).

Figures per variant, the median of ``--repeats`` interleaved runs: episodes per minute over the
generation phase (``generation_seconds`` of the summary: worker start-up included, merge
excluded) and end to end (process start to exit: imports, merge, validation included), and CPU
seconds per episode of the whole process tree (``getrusage(RUSAGE_CHILDREN)``: the driver, its
workers and their encoder threads), the figure to trust on a shared machine.

Run: ``python bench/bench_generate_executors.py`` (``--source=synthetic`` for a quick check
without the simulator; ``--out=result.json`` keeps the numbers).
"""

from __future__ import annotations

import json
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

os.environ.setdefault("HF_HUB_OFFLINE", "1")
os.environ.setdefault("SVT_LOG", "1")
os.environ.setdefault("MUJOCO_GL", "egl")

#: the last commit whose ``src/miga_dataset/generate.py`` has the home-made worker pool
POOL_COMMIT = "b354848"
REPO = Path(__file__).resolve().parents[1]
VARIANTS = ("pool", "local", "local_novalidate", "inprocess")


@dataclass
class BenchConfig:
    # expert (miga_envs experts, rendering) or synthetic (no simulator)
    source: str = "expert"
    task: str = "Minimal"
    platform: str = "franka_panda"
    gripper: str = "franka_hand"
    # enough episodes that the workers' start-up (imports: seconds each) does not dominate
    episodes: int = 40
    episodes_per_part: int = 5
    image_size: int = 128
    num_workers: int = 2
    repeats: int = 3
    variants: list[str] = field(default_factory=lambda: list(VARIANTS))
    workdir: str | None = None
    out: str | None = None


def _plan(cfg: BenchConfig) -> dict:
    options = {"image_size": cfg.image_size, "render": True, "depth": True}
    if cfg.source == "synthetic":
        options["episode_length"] = [60, 60]
    return dict(
        repo_id="bench/executors",
        tasks=[cfg.task if cfg.source != "synthetic" else "SyntheticLift"],
        platforms=[cfg.platform],
        grippers=[cfg.gripper],
        episodes_per_cell=cfg.episodes,
        episodes_per_part=cfg.episodes_per_part,
        failure_rate=0.0,
        seed=1,
        source=cfg.source,
        source_options=options,
        max_retries=0,
    )


_POOL_RUN = """
import json, sys
import miga_generate_pool as g
from miga_dataset.scripts._common import quiet_codecs
quiet_codecs()
plan = g.GenerationPlan(**json.loads(sys.argv[1]))
print(json.dumps(g.generate(plan, sys.argv[2], num_workers=int(sys.argv[3]), progress=False)))
"""

_LOCAL_RUN = """
import json, sys
from miga_dataset.executors import ExecutorOptions
from miga_dataset.generate import GenerationPlan, generate
from miga_dataset.scripts._common import quiet_codecs
quiet_codecs()
plan = GenerationPlan(**json.loads(sys.argv[1]))
opts = ExecutorOptions(num_workers=int(sys.argv[3]))
print(json.dumps(generate(plan, sys.argv[2], executor=opts, validate=sys.argv[4] == "1")))
"""


def _pool_module(work: Path) -> Path | None:
    """The former ``generate.py`` as ``miga_generate_pool``, or ``None`` without the git history."""
    src = subprocess.run(
        ["git", "-C", str(REPO), "show", f"{POOL_COMMIT}:src/miga_dataset/generate.py"],
        capture_output=True,
        text=True,
    )
    if src.returncode != 0:
        return None
    folder = work / "pool_module"
    folder.mkdir(exist_ok=True)
    (folder / "miga_generate_pool.py").write_text(src.stdout)
    return folder


def run_variant(cfg: BenchConfig, variant: str, root: Path, pool_dir: Path | None) -> dict:
    plan = json.dumps(_plan(cfg))
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join(filter(None, [str(pool_dir or ""), str(REPO / "src")])),
    }
    workers = 0 if variant == "inprocess" else cfg.num_workers
    if variant == "pool":
        argv = [sys.executable, "-c", _POOL_RUN, plan, str(root), str(workers)]
    else:
        argv = [
            sys.executable,
            "-c",
            _LOCAL_RUN,
            plan,
            str(root),
            str(workers),
            str(int(variant != "local_novalidate")),
        ]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(argv, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        raise RuntimeError(f"{variant} failed:\n{proc.stderr[-3000:]}")
    summary = json.loads(proc.stdout.strip().splitlines()[-1])
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    n = cfg.episodes
    return {
        "episodes_per_min_generation": 60 * n / summary["generation_seconds"],
        "episodes_per_min_end_to_end": 60 * n / wall,
        "cpu_seconds_per_episode": cpu / n,
        "generation_seconds": summary["generation_seconds"],
        "end_to_end_seconds": wall,
    }


def main(argv: list[str] | None = None) -> dict:
    import draccus

    cfg = draccus.parse(BenchConfig, args=sys.argv[1:] if argv is None else argv)
    unknown = [v for v in cfg.variants if v not in VARIANTS]
    if unknown:
        raise SystemExit(f"unknown --variants {unknown}; valid: {', '.join(VARIANTS)}")
    work = Path(cfg.workdir or tempfile.mkdtemp(prefix="bench_executors_"))
    work.mkdir(parents=True, exist_ok=True)
    pool_dir = _pool_module(work) if "pool" in cfg.variants else None
    variants = [v for v in cfg.variants if v != "pool" or pool_dir is not None]
    if "pool" in cfg.variants and pool_dir is None:
        print(f"pool skipped: commit {POOL_COMMIT} is not in this clone's history", file=sys.stderr)
    runs: dict[str, list[dict]] = {v: [] for v in variants}
    try:
        for r in range(cfg.repeats):  # interleaved: the machine's load drifts alike for every variant
            for v in variants:
                root = work / f"{v}_{r}"
                runs[v].append(run_variant(cfg, v, root, pool_dir))
                shutil.rmtree(root, ignore_errors=True)
                print(f"repeat {r} {v}: {json.dumps(runs[v][-1])}", file=sys.stderr)
    finally:
        if cfg.workdir is None:
            shutil.rmtree(work, ignore_errors=True)
    result = {
        "config": asdict(cfg),
        "cpus": os.cpu_count(),
        "load_average_1min": os.getloadavg()[0],
        "median": {v: {k: statistics.median(x[k] for x in rs) for k in rs[0]} for v, rs in runs.items()},
        "runs": runs,
    }
    print(json.dumps(result["median"], indent=2))
    if cfg.out:
        Path(cfg.out).write_text(json.dumps(result, indent=2))
    return result


if __name__ == "__main__":
    main()
