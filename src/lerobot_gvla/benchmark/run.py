"""``miga-benchmark``: lerobot-eval over the MiGA benchmark, rolled up into the paper's Table 2.

    miga-benchmark --policy.path=<checkpoint> --preset=paper_sim --policy.device=cuda
    miga-benchmark --policy.path=<checkpoint> --env.task=flat --env.grippers=[franka_hand] \\
        --eval.n_episodes=10 --output_dir=outputs/bench
    miga-benchmark --policy.path=<checkpoint> --preset=paper_sim \\
        --sweep.executor=local --sweep.tasks=8 --sweep.workers=2        # cells over 8 datatrove tasks
    miga-benchmark --rollup=outputs/eval/.../eval_info.json            # roll up a lerobot-eval run

It takes lerobot-eval's own flags (``--policy.*``, ``--env.*``, ``--eval.*``, ``--seed``,
``--output_dir``; ``--env.type`` defaults to ``miga``) and runs lerobot-eval's own functions
(``make_env``, ``make_policy``, ``make_pre_post_processors``, ``make_env_pre_post_processors``,
``run_one``): the same rollouts, the same ``eval_info.json`` (per cell, per group, overall), plus
each episode's protocol seed, a digest of its state trajectory and a trace of what the policy did
(task parts reached, lift, the gripper's contact mode when it lifted the object:
:class:`lerobot_gvla.benchmark.envs.RolloutTrace`). Then it writes the roll-up
(:mod:`lerobot_gvla.benchmark.rollup`) beside ``eval_info.json``.

Each cell re-seeds LeRobot's RNGs with its first protocol seed before its rollouts, so a cell's
result does not depend on which cells ran before it in the same process: split over executor
tasks (``--sweep.executor=local|slurm|ray``, ``--sweep.tasks``), the merged result is the
unsharded one. Datatrove records each finished task; a re-run of the same command skips them.
"""

from __future__ import annotations

import json
import logging
import sys
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from datatrove.pipeline.base import PipelineStep
from lerobot import envs
from lerobot.configs.eval import EvalPipelineConfig

from lerobot_gvla.env_config import MigaEnvConfig

from .protocol import BenchmarkError, eval_seed, get_preset
from .rollup import write_rollup

logger = logging.getLogger(__name__)

EXECUTORS = ("none", "local", "slurm", "ray")
SHARDS_DIR = "shards"


@dataclass
class SweepOptions:
    """Where the cells run: ``none`` (this process, as lerobot-eval) or datatrove executor tasks."""

    executor: str = "none"
    #: executor tasks the cells are split into (round robin, in the selection's order)
    tasks: int = 1
    #: local: tasks running at once; slurm / ray: most tasks at once (-1: no limit)
    workers: int = 1
    #: local: how worker processes start (spawn: a fresh interpreter, safe with MuJoCo's EGL)
    start_method: str = "spawn"
    #: slurm: partition and time limit per task (both required for slurm)
    partition: str | None = None
    time: str | None = None
    cpus_per_task: int = 1
    mem_per_cpu_gb: float = 4.0
    gpus_per_task: int = 0
    #: slurm: command that prepares each job's environment (default: activate this venv)
    env_command: str | None = None
    #: ray: cluster address (None: RAY_ADDRESS or a new local instance)
    ray_address: str | None = None

    def check(self) -> None:
        if self.executor not in EXECUTORS:
            raise BenchmarkError(f"unknown --sweep.executor {self.executor!r}; valid: {', '.join(EXECUTORS)}")
        if self.tasks < 1:
            raise BenchmarkError(f"--sweep.tasks must be at least 1, got {self.tasks}")
        if self.executor == "none" and self.tasks != 1:
            raise BenchmarkError("--sweep.tasks > 1 needs an executor: --sweep.executor=local, slurm or ray")
        if self.executor == "slurm" and (not self.partition or not self.time):
            raise BenchmarkError(
                "--sweep.executor=slurm needs --sweep.partition and --sweep.time (e.g. 04:00:00)"
            )
        if self.executor == "ray":
            try:
                import ray  # noqa: F401
            except ImportError:
                raise BenchmarkError(
                    "--sweep.executor=ray needs the ray extra: pip install 'lerobot_policy_gvla[ray]'"
                ) from None


@dataclass
class BenchmarkPipelineConfig(EvalPipelineConfig):
    """lerobot-eval's config, plus a preset, the sweep options and a roll-up-only mode."""

    env: envs.EnvConfig = field(default_factory=MigaEnvConfig)
    #: a benchmark preset (protocol.PRESETS); sets --env.task/grippers/platforms and --eval.n_episodes
    #: unless those flags are given
    preset: str | None = None
    sweep: SweepOptions = field(default_factory=SweepOptions)
    #: only roll up this existing eval_info.json (a lerobot-eval --env.type=miga run) and exit
    rollup: str | None = None

    def __post_init__(self) -> None:
        if self.rollup:
            return  # nothing else is used
        super().__post_init__()
        if not isinstance(self.env, MigaEnvConfig):
            raise BenchmarkError(f"miga-benchmark evaluates --env.type=miga, got --env.type={self.env.type}")
        self.sweep.check()
        if self.preset:
            preset = get_preset(self.preset)
            given = {a.split("=", 1)[0] for a in sys.argv[1:]}
            env_changes = {
                k: v
                for k, v in (
                    ("task", preset.task),
                    ("platforms", list(preset.platforms)),
                    ("grippers", preset.resolved_grippers()),
                )
                if f"--env.{k}" not in given
            }
            self.env = replace(self.env, **env_changes)
            if "--eval.n_episodes" not in given:
                self.eval = replace(self.eval, n_episodes=preset.n_episodes, batch_size=self.eval.batch_size)


# --- evaluation of a list of cells in this process --------------------------------------------------
def evaluate_cells(cfg: EvalPipelineConfig, cells: list[str] | None = None) -> dict[str, Any]:
    """Evaluate ``cells`` (task group names; None: all of ``cfg.env``) with lerobot-eval's functions.

    Returns an ``eval_info`` dict (``per_task``, ``per_group``, ``overall``) whose per-task
    metrics also hold each episode's protocol ``seeds``, ``episode_digests`` and ``episode_traces``.
    """
    import torch
    from lerobot.envs import make_env, make_env_pre_post_processors
    from lerobot.policies import make_policy, make_pre_post_processors
    from lerobot.scripts.lerobot_eval import run_one
    from lerobot.utils.device_utils import get_safe_torch_device
    from lerobot.utils.random_utils import set_seed

    start = time.time()
    device = get_safe_torch_device(cfg.policy.device, log=True)
    set_seed(cfg.seed)
    all_envs = make_env(cfg.env, n_envs=cfg.eval.batch_size, use_async_envs=cfg.eval.use_async_envs)
    wanted = list(all_envs) if cells is None else list(cells)
    unknown = [c for c in wanted if c not in all_envs]
    if unknown:
        raise BenchmarkError(f"cells {unknown} are not in the selection; selected: {', '.join(all_envs)}")
    policy = make_policy(cfg=cfg.policy, env_cfg=cfg.env, rename_map=cfg.rename_map)
    policy.eval()
    preprocessor, postprocessor = make_pre_post_processors(
        policy_cfg=cfg.policy,
        pretrained_path=cfg.policy.pretrained_path,
        preprocessor_overrides={
            "device_processor": {"device": str(policy.config.device)},
            "rename_observations_processor": {"rename_map": cfg.rename_map},
        },
    )
    env_pre, env_post = make_env_pre_post_processors(env_cfg=cfg.env, policy_cfg=cfg.policy)
    videos_dir = Path(cfg.output_dir) / "videos" if cfg.eval.n_episodes and _render(cfg) else None
    per_task = []
    try:
        for group in wanted:
            env = all_envs[group][0]
            set_seed(eval_seed(group, cfg.seed))  # the cell's result does not depend on earlier cells
            try:
                with torch.no_grad():
                    _, _, metrics = run_one(
                        group,
                        0,
                        env,
                        policy=policy,
                        env_preprocessor=env_pre,
                        env_postprocessor=env_post,
                        preprocessor=preprocessor,
                        postprocessor=postprocessor,
                        n_episodes=cfg.eval.n_episodes,
                        max_episodes_rendered=_render(cfg),
                        videos_dir=videos_dir,
                        return_episode_data=False,
                        start_seed=cfg.seed,
                    )
                metrics = dict(metrics)
                metrics.update(_episode_log(env, group, cfg.seed, cfg.eval.n_episodes))
            finally:
                env.close()
            per_task.append({"task_group": group, "task_id": 0, "metrics": metrics})
            logger.info("%s: %d/%d", group, sum(metrics["successes"]), len(metrics["successes"]))
    finally:
        for group, by_id in all_envs.items():
            if group not in wanted:
                by_id[0].close()
    del device
    return aggregate(per_task, time.time() - start)


def _render(cfg: EvalPipelineConfig) -> int:
    return int(getattr(cfg.eval, "max_episodes_rendered", 0) or 0)


def _episode_log(env, group: str, start_seed: int, n_episodes: int) -> dict[str, list]:
    """The protocol seed, state digest and rollout trace of each episode, in episode order."""
    from .protocol import cell_seeds

    seeds = cell_seeds(group, n_episodes, start_seed)
    by_seed: dict[int, int] = {}
    for log in env.call("episode_log"):
        for seed, digest, _ in log:
            by_seed[seed] = digest
    traces: dict[int, dict] = {}
    for log in env.call("episode_traces"):
        for seed, trace in log:
            traces[seed] = trace
    return {
        "seeds": seeds,
        "episode_digests": [by_seed.get(s) for s in seeds],
        "episode_traces": [traces.get(s) for s in seeds],
    }


def aggregate(per_task: list[dict], eval_s: float) -> dict[str, Any]:
    """``per_group`` and ``overall`` of ``per_task`` entries, as lerobot-eval's eval_policy_all writes them."""
    import numpy as np

    def agg(xs: list) -> float:
        return float(np.nanmean(np.asarray(xs, dtype=float))) if xs else float("nan")

    groups: dict[str, dict[str, list]] = {}
    for entry in per_task:
        acc = groups.setdefault(entry["task_group"], {"sum_rewards": [], "max_rewards": [], "successes": []})
        for key in acc:
            acc[key].extend(entry["metrics"][key])
    every = {
        k: [x for a in groups.values() for x in a[k]] for k in ("sum_rewards", "max_rewards", "successes")
    }

    def block(acc: dict[str, list]) -> dict[str, Any]:
        return {
            "avg_sum_reward": agg(acc["sum_rewards"]),
            "avg_max_reward": agg(acc["max_rewards"]),
            "pc_success": agg(acc["successes"]) * 100 if acc["successes"] else float("nan"),
            "n_episodes": len(acc["sum_rewards"]),
            "video_paths": [],
            "predicted_video_paths": [],
        }

    overall = block(every)
    overall.update(eval_s=eval_s, eval_ep_s=eval_s / max(1, overall["n_episodes"]))
    return {"per_task": per_task, "per_group": {g: block(a) for g, a in groups.items()}, "overall": overall}


# --- datatrove sweep ------------------------------------------------------------------------------------
def shard_cells(cells: list[str], rank: int, world_size: int) -> list[str]:
    """The cells of executor task ``rank``: every ``world_size``-th cell, starting at ``rank``."""
    return cells[rank::world_size]


def shard_path(output_dir: str | Path, rank: int) -> Path:
    return Path(output_dir) / SHARDS_DIR / f"shard-{rank:05d}.json"


class EvaluateCells(PipelineStep):
    """Executor task ``rank`` evaluates its cells and writes ``shards/shard-<rank>.json``."""

    name = "MiGA benchmark cells"
    type = "🤖 - EVALUATE"

    def __init__(self, cfg: EvalPipelineConfig, cells: list[str]) -> None:
        super().__init__()
        self.cfg, self.cells = cfg, list(cells)

    def run(self, data: Any = None, rank: int = 0, world_size: int = 1) -> None:
        from lerobot.utils.import_utils import register_third_party_plugins

        register_third_party_plugins()
        mine = shard_cells(self.cells, rank, world_size)
        result = evaluate_cells(self.cfg, mine) if mine else aggregate([], 0.0)
        self.stat_update("episodes", value=result["overall"]["n_episodes"], unit="task")
        path = shard_path(self.cfg.output_dir, rank)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(".tmp")
        tmp.write_text(json.dumps(result, indent=2))
        tmp.replace(path)


def merge_shards(output_dir: str | Path, cells: list[str], world_size: int) -> dict[str, Any]:
    """One eval_info from the shard files, its per-task entries in the selection's order."""
    entries: dict[str, dict] = {}
    eval_s = 0.0
    for rank in range(world_size):
        path = shard_path(output_dir, rank)
        if not path.is_file():
            raise BenchmarkError(f"{path} is missing: executor task {rank} did not finish; re-run to resume")
        part = json.loads(path.read_text())
        eval_s += part["overall"].get("eval_s", 0.0)
        for entry in part["per_task"]:
            entries[entry["task_group"]] = entry
    missing = [c for c in cells if c not in entries]
    if missing:
        raise BenchmarkError(f"cells {missing} are in no shard result under {output_dir}/{SHARDS_DIR}")
    return aggregate([entries[c] for c in cells], eval_s)


def _executor(opts: SweepOptions, step: PipelineStep, logging_dir: str):
    if opts.executor == "local":
        from datatrove.executor import LocalPipelineExecutor

        return LocalPipelineExecutor(
            [step],
            tasks=opts.tasks,
            workers=max(1, min(opts.workers, opts.tasks)),
            logging_dir=logging_dir,
            start_method=opts.start_method,
        )
    if opts.executor == "ray":
        from datatrove.executor import RayPipelineExecutor

        return RayPipelineExecutor(
            [step],
            tasks=opts.tasks,
            workers=opts.workers,
            logging_dir=logging_dir,
            cpus_per_task=opts.cpus_per_task,
            mem_per_cpu_gb=opts.mem_per_cpu_gb,
        )
    from datatrove.executor import SlurmPipelineExecutor

    env_command = opts.env_command
    if env_command is None and sys.prefix != sys.base_prefix:
        env_command = f"source {Path(sys.prefix) / 'bin' / 'activate'}"
    return SlurmPipelineExecutor(
        [step],
        tasks=opts.tasks,
        time=opts.time,
        partition=opts.partition,
        cpus_per_task=opts.cpus_per_task,
        mem_per_cpu_gb=opts.mem_per_cpu_gb,
        gpus_per_task=opts.gpus_per_task,
        workers=opts.workers,
        job_name="miga-benchmark",
        env_command=env_command,
        logging_dir=logging_dir,
    )


def run_benchmark(cfg: BenchmarkPipelineConfig) -> dict[str, Any]:
    """Evaluate (in this process or over executor tasks), write eval_info.json and the roll-up."""
    out = Path(cfg.output_dir)
    out.mkdir(parents=True, exist_ok=True)
    cells = [name for name in _cell_names(cfg.env)]
    opts = cfg.sweep
    if opts.executor == "none":
        info = evaluate_cells(cfg, cells)
    else:
        ex = _executor(opts, EvaluateCells(cfg, cells), str(out / SHARDS_DIR / "logs"))
        ex.run()
        if opts.executor == "slurm":
            print(f"submitted {opts.tasks} slurm tasks; when they are done, re-run this command to merge")
            return {"status": "submitted"}
        info = merge_shards(out, cells, opts.tasks)
    path = out / "eval_info.json"
    path.write_text(json.dumps(info, indent=2))
    r = write_rollup(path)
    o = r["overall"]
    print(
        f"{o['successes']}/{o['n']} episodes succeeded ({100 * o['success_rate']:.1f} %, 95 % CI "
        f"{100 * o['ci95'][0]:.1f}-{100 * o['ci95'][1]:.1f}) over {len(cells)} cells; "
        f"table: {out / 'benchmark.md'}"
    )
    return info


def _cell_names(env_cfg: MigaEnvConfig) -> list[str]:
    from .protocol import cell_name

    return [cell_name(t["name"], p, g) for t, p, g in env_cfg.cells()]


def main() -> None:
    from lerobot.configs import parser
    from lerobot.utils.import_utils import register_third_party_plugins
    from lerobot.utils.utils import init_logging

    from lerobot_gvla import cli_hooks

    init_logging()
    register_third_party_plugins()
    # the plugin import installs them too; installed here as well, so that a mistyped
    # --policy.path is one line even if LeRobot's plugin discovery skipped this package
    cli_hooks.install()

    def _main(cfg: BenchmarkPipelineConfig) -> None:
        if cfg.rollup:
            r = write_rollup(cfg.rollup)
            print(f"roll-up of {r['overall']['n']} episodes written beside {cfg.rollup}")
            return
        run_benchmark(cfg)

    if not any(a.startswith("--env.type") for a in sys.argv[1:]):
        sys.argv.insert(1, "--env.type=miga")  # the default env of the benchmark
    _main.__annotations__["cfg"] = BenchmarkPipelineConfig  # LeRobot's parser reads the real class
    parser.wrap()(_main)()


if __name__ == "__main__":
    main()
