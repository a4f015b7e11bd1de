"""``miga-view --repo_id=... --root=... --episode_index=0 [--save=episode.rrd]``: an episode in rerun."""

from __future__ import annotations

import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from miga_dataset.scripts._common import run


@dataclass
class ViewConfig:
    repo_id: str = ""
    root: Path | None = None
    episode_index: int = 0
    # write a .rrd file (open it later with `rerun file.rrd`) instead of spawning the viewer
    save: Path | None = None


def _body(cfg: ViewConfig) -> int:
    from miga_dataset.hub import resolve_root
    from miga_dataset.viewer import view_episode

    out = view_episode(cfg.repo_id, resolve_root(cfg.repo_id, cfg.root), cfg.episode_index, save=cfg.save)
    if out is not None:
        print(f"wrote {out}")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    return run(ViewConfig, _body, argv, "miga-view")


if __name__ == "__main__":
    sys.exit(main())
