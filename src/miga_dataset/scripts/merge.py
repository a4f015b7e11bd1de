"""``python -m miga_dataset.scripts.merge --sources='[a,b]' --repo_id=... --root=out``.

Merges MiGA datasets (generation shards, tagged recordings with different grippers) into one
through LeRobot's aggregation, vocabularies merged by name.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from miga_dataset.scripts._common import run


@dataclass
class MergeConfig:
    repo_id: str = ""
    # output folder (must not exist)
    root: Path | None = None
    # dataset folders to merge, in order
    sources: list[str] = field(default_factory=list)
    # validate the result
    validate: bool = True


def _body(cfg: MergeConfig) -> int:
    from miga_dataset.aggregate import aggregate_miga
    from miga_dataset.schema import MigaFormatError
    from miga_dataset.validate import validate_dataset

    if not cfg.sources or cfg.root is None or not cfg.repo_id:
        raise MigaFormatError("--repo_id, --root and --sources are required")
    out = aggregate_miga([Path(s) for s in cfg.sources], cfg.repo_id, cfg.root, progress=sys.stderr.isatty())
    print(f"merged {len(cfg.sources)} datasets into {out}")
    if cfg.validate:
        problems = validate_dataset(out)
        for p in problems:
            print(f"  - {p}")
        return 1 if problems else 0
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    return run(MergeConfig, _body, argv, "miga-merge")


if __name__ == "__main__":
    sys.exit(main())
