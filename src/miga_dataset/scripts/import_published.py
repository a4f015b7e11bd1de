"""``miga-import --src_root=<published layout> --gripper_map=map.json --repo_id=... --root=...``.

The published layout is a LeRobot-format dataset (v2.x or v3.0) with the LIBERO-style keys
``image``, ``wrist_image``, ``state`` (8,), ``actions`` (7,) and an integer ``gripper_id``; the map
is ``{"<gripper_id>": {"platform": ..., "type": ..., "instance": ...}, ...}``.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from miga_dataset.scripts._common import run


@dataclass
class ImportConfig:
    repo_id: str = ""
    # output folder (must not exist)
    root: Path | None = None
    # folder of the dataset in the published layout
    src_root: Path | None = None
    # JSON file mapping each gripper_id to {"platform", "type", "instance"}
    gripper_map: Path | None = None
    category: str = "other"
    strategy: str = "demonstration"
    # RGB video codec: libsvtav1 (LeRobot's default) or h264
    vcodec: str | None = None
    push_to: str | None = None


def _body(cfg: ImportConfig) -> int:
    from miga_dataset.hub import push_dataset
    from miga_dataset.importer import import_published
    from miga_dataset.schema import MigaFormatError

    if cfg.src_root is None or cfg.gripper_map is None or not cfg.repo_id:
        raise MigaFormatError("--repo_id, --src_root and --gripper_map are required")
    root = cfg.root
    if root is None:
        from lerobot.utils.constants import HF_LEROBOT_HOME

        root = Path(HF_LEROBOT_HOME) / cfg.repo_id
    out = import_published(
        cfg.src_root,
        cfg.gripper_map,
        cfg.repo_id,
        root,
        category=cfg.category,
        strategy=cfg.strategy,
        vcodec=cfg.vcodec,
    )
    print(f"imported {cfg.src_root} into {out}")
    if cfg.push_to:
        print(f"pushed to {push_dataset(out, cfg.push_to)}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    return run(ImportConfig, _body, argv, "miga-import")


if __name__ == "__main__":
    sys.exit(main())
