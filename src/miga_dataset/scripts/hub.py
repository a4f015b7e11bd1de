"""``miga-hub --action=push|pull --repo_id=<hub id or folder> --root=...``.

``push`` validates the dataset first (as ``miga-validate``) and refuses an invalid one, exit 1,
before any network call; ``--force=true`` pushes it anyway. A hub push is LeRobot's
``LeRobotDataset.push_to_hub`` (``--tags``, ``--license``, ``--push_videos``,
``--upload_large_folder``, ``--revision`` as the branch) with the MiGA composition on the dataset
card; ``pull`` restores a dataset that ``miga-validate`` accepts.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from miga_dataset.scripts._common import run


@dataclass
class HubConfig:
    # push: upload --root to --repo_id; pull: download --repo_id into --root
    action: str = "push"
    # a hub dataset id (user/name) or a local folder
    repo_id: str = ""
    root: Path | None = None
    private: bool | None = None
    revision: str | None = None
    # push a dataset that miga-validate rejects (by default it is refused, exit 1)
    force: bool = False
    # push to the hub (LeRobot's LeRobotDataset.push_to_hub): extra dataset-card tags, the card's
    # license, whether videos/ is uploaded, and huggingface_hub's upload_large_folder for big datasets
    tags: list[str] | None = None
    license: str | None = "apache-2.0"
    push_videos: bool = True
    upload_large_folder: bool = False


def _body(cfg: HubConfig) -> int:
    from miga_dataset.hub import InvalidDatasetError, pull_dataset, push_dataset
    from miga_dataset.schema import MigaFormatError

    if cfg.root is None or not cfg.repo_id:
        raise MigaFormatError("--repo_id and --root are required")
    if cfg.action == "push":
        try:
            where = push_dataset(
                cfg.root,
                cfg.repo_id,
                private=cfg.private,
                branch=cfg.revision,
                force=cfg.force,
                tags=cfg.tags,
                license=cfg.license,
                push_videos=cfg.push_videos,
                upload_large_folder=cfg.upload_large_folder,
            )
        except InvalidDatasetError as err:
            print(
                f"refusing to push {err.root}: {len(err.problems)} problem(s) (pass --force=true to push anyway)"
            )
            for p in err.problems:
                print(f"  - {p}")
            return 1
        print(f"pushed {cfg.root} to {where}")
    elif cfg.action == "pull":
        print(f"pulled {cfg.repo_id} into {pull_dataset(cfg.repo_id, cfg.root, revision=cfg.revision)}")
    else:
        raise MigaFormatError(f"--action must be push or pull, got {cfg.action!r}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    return run(HubConfig, _body, argv, "miga-hub")


if __name__ == "__main__":
    sys.exit(main())
