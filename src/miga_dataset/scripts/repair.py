"""``miga-repair --repo_id=... --root=...``: rebuild what LeRobot's tools dropped from a MiGA dataset.

Rebuilds ``meta/miga.json`` from the features and the taxonomy, restores the
``miga/platform|type|instance`` episode columns from the frames' ids where they were dropped,
upgrades a 1.x dataset in place, and says exactly which per-episode fields it could not restore
(``--reference=<the dataset this one was edited from>`` restores those too). Atomic; exits 2 with
a clear message on unusable input.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from miga_dataset.scripts._common import run


@dataclass
class RepairConfig:
    repo_id: str = ""
    # dataset folder (default: $HF_LEROBOT_HOME/<repo_id>)
    root: Path | None = None
    # the MiGA dataset this one was edited from (e.g. before lerobot-edit-dataset delete_episodes):
    # its per-episode columns are copied to the episodes with the same frames
    reference: Path | None = None
    # validate the result
    validate: bool = True


def _body(cfg: RepairConfig) -> int:
    from miga_dataset.hub import resolve_root
    from miga_dataset.repair import repair_dataset
    from miga_dataset.validate import validate_dataset

    root = resolve_root(cfg.repo_id, cfg.root)
    report = repair_dataset(root, reference=cfg.reference)
    print(report.summary())
    if cfg.validate:
        lost = {f"miga/{f}" for f in report.lost}
        problems = [
            p
            for p in validate_dataset(root)
            if not (p.where == "meta/episodes" and lost and "missing" in p.message)
        ]
        if problems:
            print(f"{root}: {len(problems)} problem(s) remain")
            for p in problems:
                print(f"  - {p}")
            return 1
        print(f"{root}: valid" + (" except for the fields reported as not restored" if lost else ""))
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    return run(RepairConfig, _body, argv, "miga-repair")


if __name__ == "__main__":
    sys.exit(main())
