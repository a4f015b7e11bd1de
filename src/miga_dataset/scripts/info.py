"""``miga-info --repo_id=... --root=... [--plot=composition.png]``: episodes per gripper x task,
failure share, sub-steps, frames (as tables, JSON, and optionally a PNG plot)."""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from miga_dataset.scripts._common import run


@dataclass
class InfoConfig:
    repo_id: str = ""
    root: Path | None = None
    # print the counts as JSON instead of tables
    json: bool = False
    # also write a PNG plot of the composition (episodes per gripper x task, failure shares)
    plot: Path | None = None


def _body(cfg: InfoConfig) -> int:
    from miga_dataset.hub import resolve_root
    from miga_dataset.info import composition, format_composition, plot_composition
    from miga_dataset.schema import MigaFormatError

    if cfg.plot is not None and Path(cfg.plot).suffix.lower() != ".png":
        raise MigaFormatError(f"--plot={cfg.plot}: the plot is a PNG file, name it <something>.png")
    c = composition(resolve_root(cfg.repo_id, cfg.root))
    if cfg.plot is not None:
        print(f"plot: {plot_composition(c, cfg.plot)}", file=sys.stderr)
    if cfg.json:
        c = {**c, "cells": [{"gripper": g, "task": t, "episodes": n} for (g, t), n in c["cells"].items()]}
        print(json.dumps(c, indent=2))
    else:
        print(format_composition(c))
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    return run(InfoConfig, _body, argv, "miga-info")


if __name__ == "__main__":
    sys.exit(main())
