"""The analysis knobs that ``gvla-analyze``'s flags and :class:`AnalysisOptions` share.

One dataclass holds each knob's default and its help comment, so the CLI config and the runner's
options cannot drift apart. It imports nothing heavy: ``gvla-analyze --help`` stays fast.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any


@dataclass(kw_only=True)
class AnalysisSettings:
    batch_size: int = 8
    # at most this many frames (evenly spread over the selection); None: all of them
    max_samples: int | None = 256
    # every n-th frame of the selected episodes
    frame_stride: int = 1
    seed: int = 0
    # CAPD's gripper identities ("instance" keeps each sample's platform, or "platform/instance");
    # default: the grippers of the checkpoint's training dataset (train_config.json), else those analysed
    capd_grippers: list[str] | None = None
    # GCS's fixed identity fed to every sample ("platform/instance" or "instance"); default: the first CAPD gripper
    fixed_gripper: str | None = None
    # the probe's held-out gripper instance (its type must have another instance in the data); default: chosen
    probe_holdout: str | None = None
    # VLM pooling: "observation" (image + language tokens) or "all" (gripper prompt tokens too)
    probe_pool: str = "observation"
    probe_l2: float = 1e-2
    progress: bool = True


def settings_of(config: AnalysisSettings) -> dict[str, Any]:
    """The shared knobs of ``config`` (a CLI config or runner options) as keyword arguments."""
    return {f.name: getattr(config, f.name) for f in fields(AnalysisSettings)}
