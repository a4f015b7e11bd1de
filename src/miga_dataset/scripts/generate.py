"""``miga-generate``: scripted experts over tasks x grippers x platforms into a MiGA dataset.

Example (one machine, two worker processes)::

    miga-generate --repo_id=me/miga_flat --root=data/miga_flat --tasks='[flat]' \\
        --platforms='[franka_panda,ur10]' --grippers='[franka_hand,robotiq_2f85]' \\
        --episodes_per_cell=50 --num_workers=2

``--action_layout=joint_pos`` records LeRobot's joint-position layout of one arm (e.g.
``--platforms='[so101]'``: the ``so101_follower`` feature names) instead of the eef layout.

The plan runs as datatrove tasks, one per shard: ``--executor=local`` (default, ``--num_workers``
processes), ``--executor=slurm`` (a job array: ``--partition``, ``--time``, ``--cpus_per_task``,
``--mem``, ``--sbatch_args``) or ``--executor=ray`` (``--ray_address``). Interrupted, the same
command resumes: finished shards are skipped. ``--num_shards=N --shard_index=i`` still writes
shard ``i`` alone as an independent dataset (put ``{shard_index}`` in ``--root``) for
schedulers of your own; merge those with ``miga-merge``. See docs/scale.md.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from miga_dataset.executor_options import ExecutorOptions
from miga_dataset.scripts._common import run


@dataclass
class PlanFlags:
    """What ``miga-generate`` writes: tasks x platforms x grippers, the episodes and their files."""

    repo_id: str = ""
    # output dataset folder; "{shard_index}" is replaced by the shard index
    root: Path | None = None
    # task names, task categories (flat, stacked, constrained, semantic) or "all"
    tasks: list[str] = field(default_factory=lambda: ["Minimal"])
    platforms: list[str] = field(default_factory=lambda: ["franka_panda"])
    # gripper instance names of the taxonomy
    grippers: list[str] = field(default_factory=lambda: ["franka_hand"])
    episodes_per_cell: int = 10
    # share of episodes drawn as annotated failure demonstrations
    failure_rate: float = 0.05
    seed: int = 0
    # expert (the miga_envs experts) or synthetic (no simulator)
    source: str = "expert"
    image_size: int = 128
    # render cameras (false: state-only episodes, as obs_type=state)
    render: bool = True
    depth: bool = True
    # action / state layout recorded: eef_delta (8-D eef state, 7-D eef-delta action) or joint_pos
    # (LeRobot's <joint>.pos layout of the arm: measured joints and servo targets in degrees, then
    # gripper.pos 0..100; one platform per dataset; the expert source)
    action_layout: str = "eef_delta"
    # the simulator's blind-gripper mode (the expert source): the gripper drawn by no camera, one
    # wrist-camera pose for every gripper, gripper-agnostic state dims; recorded in meta/miga.json
    # (hide_gripper), so that a policy trained on it is evaluated with --env.hide_gripper=true
    hide_gripper: bool = False
    # expert action noise
    noise: float = 0.0
    # failure modes of the miga_envs experts used for failure demonstrations (first that applies):
    # early_release, missed_grasp, wrong_strategy; none given or none that applies to a task /
    # gripper: the gripper is forced open a few steps after it closes (an injected drop)
    failure_modes: list[str] = field(default_factory=lambda: ["early_release", "missed_grasp"])
    # cap on control steps per episode, >= 1 (default: the task's time limit)
    max_steps: int | None = None
    # retries (new derived seeds) of an episode that fails without an injected failure
    max_retries: int = 2
    # episodes per part: a run of episodes of one (task, platform, gripper) cell
    episodes_per_part: int = 10
    # shards (executor tasks, the unit of parallel work and of resume), each a run of whole parts;
    # 0: one shard per part
    num_shards: int = 0
    # write only this shard, as an independent dataset (your own scheduler; merge with miga-merge)
    shard_index: int | None = None
    # validate the merged dataset (videos decoded)
    validate: bool = True
    # RGB video codec: h264 (libx264 ultrafast, the cheapest to write) or libsvtav1 (LeRobot's
    # default, AV1: ~1/3 smaller files, ~10x the encoding time)
    vcodec: str = "h264"
    # encode videos while episodes are played, one thread per camera (false: LeRobot's default,
    # PNG / TIFF staging of every frame and encoding at the end of each episode)
    streaming_encoding: bool = True
    # keep the work folder (<root>.miga-parts: shard datasets, executor logs) after merging
    keep_parts: bool = False
    # after generating, push to this hub id or folder
    push_to: str | None = None


@dataclass
class GenerateConfig(ExecutorOptions, PlanFlags):
    """The flags of ``miga-generate``: the plan's (:class:`PlanFlags`), then where the shard tasks run
    (:class:`ExecutorOptions`: ``--executor``, ``--num_workers``, the Slurm and Ray options)."""


def _body(cfg: GenerateConfig) -> int:
    from miga_dataset.generate import GenerationPlan, check_source_option, generate
    from miga_dataset.hub import push_dataset
    from miga_dataset.schema import MigaFormatError
    from miga_dataset.sources import check_source

    if not cfg.repo_id:
        raise MigaFormatError("--repo_id is required")
    check_source(cfg.source)
    # the synthetic source takes neither: a value no source could take is refused all the same
    # (the other options are checked with the plan, before anything is written)
    check_source_option("noise", cfg.noise)
    check_source_option("max_steps", cfg.max_steps)
    root = cfg.root
    if root is None:
        from lerobot.utils.constants import HF_LEROBOT_HOME

        root = Path(HF_LEROBOT_HOME) / cfg.repo_id
    if "{shard_index}" in str(root):
        if cfg.shard_index is None:
            raise MigaFormatError("--root contains {shard_index} but no --shard_index is given")
        root = Path(str(root).replace("{shard_index}", str(cfg.shard_index)))
    if cfg.push_to and cfg.executor == "slurm":
        raise MigaFormatError(
            "--push_to cannot follow --executor=slurm (the jobs finish later): push with miga-hub when the merge job is done"
        )
    executor = ExecutorOptions.of(cfg)
    if cfg.source == "synthetic":
        options = {"image_size": cfg.image_size, "render": cfg.render, "depth": cfg.depth}
    else:
        options = {
            "image_size": cfg.image_size,
            "render": cfg.render,
            "depth": cfg.depth,
            "noise": cfg.noise,
            "max_steps": cfg.max_steps,
        }
        if cfg.source == "expert":
            options["failure_modes"] = list(cfg.failure_modes)
    if cfg.action_layout != "eef_delta":  # the default leaves the plan (and its digest) as it was
        options["action_layout"] = cfg.action_layout
    if cfg.hide_gripper:  # likewise
        options["hide_gripper"] = True
    plan = GenerationPlan(
        repo_id=cfg.repo_id,
        tasks=list(cfg.tasks),
        platforms=list(cfg.platforms),
        grippers=list(cfg.grippers),
        episodes_per_cell=cfg.episodes_per_cell,
        failure_rate=cfg.failure_rate,
        seed=cfg.seed,
        episodes_per_part=cfg.episodes_per_part,
        num_shards=cfg.num_shards,
        shard_index=cfg.shard_index,
        source=cfg.source,
        source_options=options,
        max_retries=cfg.max_retries,
        vcodec=cfg.vcodec,
        streaming_encoding=cfg.streaming_encoding,
    )
    summary = generate(plan, root, keep_parts=cfg.keep_parts, executor=executor, validate=cfg.validate)
    print(json.dumps(summary, indent=2))
    if cfg.push_to:
        print(f"pushed to {push_dataset(root, cfg.push_to)}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    return run(GenerateConfig, _body, argv, "miga-generate")


if __name__ == "__main__":
    sys.exit(main())
