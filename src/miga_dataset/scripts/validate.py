"""``miga-validate --repo_id=... --root=... [--quick=true]``: every format problem, with where it is.

Exit 0 when valid, 1 when problems were found (each listed with where it is), 2 on unusable input
(no dataset at the folder, a bad ``MIGA_TAXONOMY_PATH``). Every video is decoded unless
``--quick=true``; the parquet checks run either way: every meta file LeRobot reads (info.json,
tasks.parquet, the episodes table, stats.json), the data files' columns against the features, and
the columns LeRobotDataset indexes by without checking them (``index`` and the episodes' frame
ranges, ``frame_index``, ``timestamp`` against ``frame_index / fps``, ``task_index`` against
tasks.parquet). An in-place update a kill interrupted (``miga-tag``, ``miga-repair``) is completed
or undone first.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from miga_dataset.scripts._common import run


@dataclass
class ValidateConfig:
    repo_id: str = ""
    # dataset folder (default: $HF_LEROBOT_HOME/<repo_id>, pulled from the hub id or folder repo_id if absent)
    root: Path | None = None
    # also read every data file (columns against the features; index, frame_index, timestamp and
    # task_index as LeRobot indexes by them; sub-steps, finite values, statistics against the data)
    check_data: bool = True
    # skip decoding the videos (frame counts and timestamps are then checked from the metadata and
    # the data files only; the data files are still read)
    quick: bool = False


def _body(cfg: ValidateConfig) -> int:
    from miga_dataset.hub import resolve_root
    from miga_dataset.validate import validate_dataset

    root = resolve_root(cfg.repo_id, cfg.root)
    problems = validate_dataset(
        root, check_data=cfg.check_data, decode_videos=not cfg.quick, progress=sys.stderr.isatty()
    )
    if problems:
        print(f"{root}: {len(problems)} problem(s)")
        for p in problems:
            print(f"  - {p}")
        return 1
    info = json.loads((root / "meta" / "info.json").read_text())
    print(f"{root}: valid MiGA dataset ({info['total_episodes']} episodes, {info['total_frames']} frames)")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    return run(ValidateConfig, _body, argv, "miga-validate")


if __name__ == "__main__":
    sys.exit(main())
