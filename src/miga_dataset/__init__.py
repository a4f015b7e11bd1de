"""The MiGA dataset format on LeRobotDataset v3 (docs/dataset_format.md).

A MiGA dataset loads with plain ``LeRobotDataset(repo_id, root=...)``; this package adds typed
access to its metadata and the tools that write, check and convert it:

* :class:`MigaMetadata` / :class:`MigaInfo` / :class:`MigaEpisode`: format version, vocabularies,
  gripper descriptors, per-episode gripper / strategy / success, sub-step descriptions;
* :class:`MigaDatasetWriter` (LeRobot's writer + MiGA metadata, committed atomically);
* :func:`aggregate_miga` (LeRobot's aggregation, vocabularies merged by name);
* :func:`validate_dataset`, :func:`import_published`, :func:`tag_dataset`, :func:`view_episode`,
  :func:`push_dataset` / :func:`pull_dataset`, :func:`generate`.

It never imports MuJoCo: only ``sources.ExpertSource`` touches ``miga_envs``, lazily.
"""

from __future__ import annotations

from typing import Any

from miga_dataset.metadata import MigaEpisode, MigaInfo, MigaMetadata, read_miga_info, write_miga_info
from miga_dataset.schema import FORMAT_VERSION, MigaFormatError

_LAZY = {
    "MigaDatasetWriter": "miga_dataset.writer",
    "aggregate_miga": "miga_dataset.aggregate",
    "validate_dataset": "miga_dataset.validate",
    "import_published": "miga_dataset.importer",
    "tag_dataset": "miga_dataset.tagger",
    "view_episode": "miga_dataset.viewer",
    "push_dataset": "miga_dataset.hub",
    "pull_dataset": "miga_dataset.hub",
    "generate": "miga_dataset.generate",
    "GenerationPlan": "miga_dataset.generate",
}

__all__ = [
    "FORMAT_VERSION",
    "MigaEpisode",
    "MigaFormatError",
    "MigaInfo",
    "MigaMetadata",
    "read_miga_info",
    "write_miga_info",
    *_LAZY,
]


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'miga_dataset' has no attribute {name!r}")
