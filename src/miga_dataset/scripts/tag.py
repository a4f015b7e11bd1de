"""``miga-tag --repo_id=... --root=... --platform=ur10 --gripper=ur10_suction_cup``.

Makes an existing LeRobotDataset v3.0 a MiGA dataset in place, atomically: every episode gets the
platform, the gripper instance and its type (from the taxonomy). ``--retag=true`` replaces that
identity of a MiGA dataset and keeps every other per-episode field (success, failure mode, task,
category, strategy, origin, seed); ``--overwrite_episode_fields=true`` lets the flags overwrite them.
An unnamed 8-D state / 7-D action needs ``--state_layout`` / ``--action_layout``.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from miga_dataset.scripts._common import run


@dataclass
class TagConfig:
    repo_id: str = ""
    root: Path | None = None
    # taxonomy platform name, e.g. franka_panda
    platform: str = ""
    # taxonomy gripper instance name, e.g. robotiq_2f85 (its type comes from the taxonomy)
    gripper: str = ""
    # task category of every episode: flat, stacked, constrained, semantic or other (default: other;
    # on a retag, each episode's own)
    category: str | None = None
    # strategy of every episode (default: demonstration; on a retag, each episode's own)
    strategy: str | None = None
    # task name for miga-info (default: each episode's LeRobot task; on a retag, each episode's own)
    task_name: str | None = None
    # success flag of every episode (default: true; on a retag, each episode's own)
    success: bool | None = None
    # the gripper-specific text of every episode (miga/gripper_description; default: the taxonomy's
    # description of --gripper). The LeRobot task stays the episode's instruction.
    gripper_description: str | None = None
    # replace the identity of a dataset that is already MiGA (the other per-episode fields are kept)
    retag: bool = False
    # on a retag, let --category / --strategy / --task_name / --success overwrite each episode's own
    # values (no copy of the old ones is kept)
    overwrite_episode_fields: bool = False
    # layout of an unnamed observation.state: miga_eef8 (MiGA's eef pose) or native (the robot's
    # own); writes the names into meta/info.json. Named features say their layout themselves.
    state_layout: str | None = None
    # layout of an unnamed action: miga_eef_delta7 (MiGA's eef delta) or native
    action_layout: str | None = None
    # after tagging, push to this hub id or folder
    push_to: str | None = None


def _body(cfg: TagConfig) -> int:
    from miga_dataset.hub import push_dataset, resolve_root
    from miga_dataset.schema import MigaFormatError
    from miga_dataset.tagger import tag_dataset

    if not cfg.platform or not cfg.gripper:
        raise MigaFormatError("--platform and --gripper are required (taxonomy names)")
    root = resolve_root(cfg.repo_id, cfg.root)
    tag_dataset(
        root,
        platform=cfg.platform,
        gripper=cfg.gripper,
        category=cfg.category,
        strategy=cfg.strategy,
        task_name=cfg.task_name,
        success=cfg.success,
        retag=cfg.retag,
        gripper_description=cfg.gripper_description,
        progress=sys.stderr.isatty(),
        state_layout=cfg.state_layout,
        action_layout=cfg.action_layout,
        overwrite_episode_fields=cfg.overwrite_episode_fields,
    )
    print(f"{root}: tagged with platform {cfg.platform}, gripper {cfg.gripper}")
    if cfg.push_to:
        print(f"pushed to {push_dataset(root, cfg.push_to)}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    return run(TagConfig, _body, argv, "miga-tag")


if __name__ == "__main__":
    sys.exit(main())
