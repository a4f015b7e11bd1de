"""``gvla-analyze``: the paper's analysis metrics of a GVLA checkpoint on a MiGA dataset split.

    gvla-analyze --policy.path=outputs/gvla_tiny/checkpoints/last/pretrained_model \\
        --dataset.repo_id=local/miga --dataset.root=data/miga --dataset.heldout_fraction=0.2 \\
        --output_dir=outputs/analysis/gvla_tiny

writes ``analysis.json``, ``summary.md`` and PNG figures (``lpa_gcs.png``, ``s_type.png``,
``embedding_heatmap.png``) into ``output_dir`` and prints the wall time. Exit code 2 with one line
on stderr for unusable input.
"""

from __future__ import annotations

import json
import logging
import os
import sys
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from miga_cli import parse as parse_flags

from .settings import AnalysisSettings, settings_of


@dataclass
class PolicyArgs:
    # the checkpoint folder (lerobot-train's .../checkpoints/<step>/pretrained_model)
    path: str = ""
    # override the checkpoint's device (cpu, cuda, mps); None keeps the saved one
    device: str | None = None


@dataclass
class DatasetArgs:
    repo_id: str = ""
    # the dataset folder (None: LeRobot's cache for repo_id)
    root: str | None = None
    # the held-out episodes to analyse (default: every episode)
    episodes: list[int] | None = None
    # or: the last fraction of each gripper instance's episodes (e.g. 0.2 after a train split of the first 80 percent)
    heldout_fraction: float | None = None
    video_backend: str | None = None


@dataclass
class AnalyzeConfig(AnalysisSettings):
    policy: PolicyArgs = field(default_factory=PolicyArgs)
    dataset: DatasetArgs = field(default_factory=DatasetArgs)
    output_dir: str = "outputs/analysis"


def analyze(cfg: AnalyzeConfig) -> dict:
    """Run the analysis and write its outputs; returns the result written to ``analysis.json``."""
    from .data import AnalysisError
    from .plots import write_plots
    from .report import summary_markdown
    from .runner import AnalysisOptions, run_analysis

    if not cfg.policy.path:
        raise AnalysisError("--policy.path is required (a checkpoint folder)")
    if not cfg.dataset.repo_id:
        raise AnalysisError("--dataset.repo_id is required (with --dataset.root for a local folder)")
    out = Path(cfg.output_dir)
    out.mkdir(parents=True, exist_ok=True)
    if not os.access(out, os.W_OK):
        raise AnalysisError(f"--output_dir={cfg.output_dir!r} is not writable")
    opts = AnalysisOptions(
        policy_path=cfg.policy.path,
        repo_id=cfg.dataset.repo_id,
        root=cfg.dataset.root,
        episodes=cfg.dataset.episodes,
        heldout_fraction=cfg.dataset.heldout_fraction,
        device=cfg.policy.device,
        video_backend=cfg.dataset.video_backend,
        **settings_of(cfg),
    )
    if opts.probe_pool not in ("observation", "all"):
        raise AnalysisError(f"--probe_pool={opts.probe_pool!r}; valid: observation, all")
    result = run_analysis(opts)
    plots = write_plots(result, out)
    result["plots"] = plots
    (out / "analysis.json").write_text(json.dumps(result, indent=2, default=_json_default))
    (out / "summary.md").write_text(summary_markdown(result, plots))
    return result


def _json_default(value):
    import numpy as np

    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def main(argv: Sequence[str] | None = None) -> int:
    """Console entry point of ``gvla-analyze``."""
    from miga_taxonomy import TaxonomyError

    from .data import AnalysisError

    logging.basicConfig(
        level=os.environ.get("GVLA_LOG_LEVEL", "WARNING"), format="%(levelname)s %(name)s: %(message)s"
    )
    # a bad value: one line, exit 2; flags read as draccus reads them (a repeated flag overrides)
    cfg = parse_flags(AnalyzeConfig, argv, prog="gvla-analyze", argparse_forms=False)
    try:
        result = analyze(cfg)
    except (AnalysisError, TaxonomyError, FileNotFoundError) as err:
        print(f"gvla-analyze: error: {' '.join(str(err).split())}", file=sys.stderr)
        return 2
    t = result["timing"]
    print(
        f"gvla-analyze: {result['samples']} samples, {t['passes']} prediction passes, wall time {t['wall_s']:.1f} s; "
        f"PE {_fmt(result['pe']['overall'])} (raw {_fmt(result['pe_raw']['overall'])}), "
        f"CAPD {_fmt(result['capd']['overall'])} (raw {_fmt(result['capd_raw']['overall'])}), "
        f"GCS {_fmt(result['gcs']['mean'])}; wrote {Path(cfg.output_dir) / 'summary.md'}"
    )
    return 0


def _fmt(v) -> str:
    return "n/a" if v is None else f"{v:.4f}"


if __name__ == "__main__":
    sys.exit(main())
