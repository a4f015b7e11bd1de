"""Keep decoded video frames (and queried rows) of a training dataset: each is read once per run.

A ``lerobot-train`` run of a small policy visits every frame of its dataset many times (3000 steps
at batch 8 over a 1500-frame dataset is 16 epochs), and LeRobot 0.6.1's ``DatasetReader`` decodes the
frame's video again at every visit. On a 2-core CPU that decoding, in the loader worker, takes a
core from the update. This module keeps what ``DatasetReader._query_videos`` returned, per
(episode, stream, query timestamps), up to a byte budget, and answers later queries from it:

* The cache changes nothing that is computed: a hit returns a new tensor equal, bit for bit, to what
  decoding returns. RGB frames are stored as the ``uint8`` values they were decoded from (a quarter
  of the float32 bytes) only when converting back reproduces the decoded tensor exactly; otherwise
  the decoded tensor itself is stored. Image transforms run after ``_query_videos``, on every visit.
* The budget is ``GVLAConfig.decoded_frame_cache_mb``, recorded on the dataset's metadata when
  ``GVLAPolicy`` is built on it (as :mod:`lerobot_gvla.dataset_streams` records its stream
  selection). When the budget is full, nothing more is added: a run's random access gains as much
  from a fixed subset as from any eviction order. 0 turns the cache off.
* Each reader (each ``DataLoader`` worker's copy of the dataset) has its own cache, held outside the
  reader so that pickling a dataset into a worker never copies frames. ``lerobot-train``'s loader
  workers persist across epochs (``persistent_workers``), so their caches do too.

* The rows a sample queries besides its frames (the action chunk and any other ``delta_timestamps``
  key, ``DatasetReader._query_hf_dataset``) are kept too, under the same budget: reading them back
  through the ``datasets`` library costs more than the update of a tiny policy's sample on a CPU
  (most of it copying the table's feature schema), and they are a few hundred bytes each.

A reader whose metadata carries no budget (any other policy, any other tool) is unchanged.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass, field
from typing import Any

import torch
from lerobot.datasets.dataset_reader import DatasetReader

from lerobot_gvla.lerobot_seams import missing_calls

#: attribute of a ``LeRobotDatasetMetadata`` holding the cache budget in bytes
BUDGET_ATTR = "gvla_frame_cache_bytes"
#: the config switch that turns the cache off (named in messages)
SWITCH = "--policy.decoded_frame_cache_mb=0"


@dataclass
class FrameCache:
    """Decoded frames of one reader, by (episode index, stream, query timestamps)."""

    budget_bytes: int
    entries: dict[tuple, tuple[torch.Tensor, bool]] = field(default_factory=dict)
    nbytes: int = 0
    hits: int = 0
    misses: int = 0

    def get(self, key: tuple) -> torch.Tensor | None:
        entry = self.entries.get(key)
        if entry is None:
            self.misses += 1
            return None
        self.hits += 1
        stored, as_uint8 = entry
        # uint8 -> float32 / 255 is the conversion LeRobot's decoders apply, so the values are the
        # decoded ones bit for bit; either way the caller gets a tensor of its own.
        return stored.to(torch.float32) / 255 if as_uint8 else stored.clone()

    def put(self, key: tuple, frames: torch.Tensor, compact: bool = True) -> None:
        """Keep ``frames`` under ``key`` if the budget allows; ``compact``: as uint8 where exact."""
        stored, as_uint8 = _compact(frames) if compact else (frames.detach().clone(), False)
        size = stored.numel() * stored.element_size()
        if self.nbytes + size > self.budget_bytes:
            return
        self.entries[key] = (stored, as_uint8)
        self.nbytes += size


def _compact(frames: torch.Tensor) -> tuple[torch.Tensor, bool]:
    """``frames`` as uint8 when that round trip is exact, else an independent copy of them."""
    if frames.dtype == torch.float32 and frames.numel():
        as_uint8 = torch.round(frames * 255).clamp_(0, 255).to(torch.uint8)
        if torch.equal(as_uint8.to(torch.float32) / 255, frames):
            return as_uint8, True
    return frames.detach().clone(), False


# One cache per reader, kept out of the reader's __dict__: a dataset pickled into a DataLoader
# worker must not carry (or share) the main process's frames.
_caches: weakref.WeakKeyDictionary[DatasetReader, FrameCache] = weakref.WeakKeyDictionary()


def cache_of(reader: DatasetReader) -> FrameCache | None:
    """The cache of ``reader`` (None when its dataset has no budget or nothing was queried yet)."""
    return _caches.get(reader)


@dataclass(frozen=True)
class FrameCacheBudget:
    """The budget recorded on a dataset's metadata. Being an instance of a class of this module, it
    makes a spawned ``DataLoader`` worker import the module (and so install the wrapper) when it
    unpickles the dataset."""

    nbytes: int


def set_budget(meta: Any, megabytes: int) -> None:
    """Give readers of ``meta`` a decoded-frame cache of ``megabytes`` MiB (0: none)."""
    if megabytes < 0:
        raise ValueError(f"decoded_frame_cache_mb={megabytes}: give 0 (no cache) or a positive number of MiB")
    if megabytes:
        setattr(meta, BUDGET_ATTR, FrameCacheBudget(int(megabytes) * 2**20))
    elif hasattr(meta, BUDGET_ATTR):
        delattr(meta, BUDGET_ATTR)


def budget_for(config: Any, meta: Any | None) -> None:
    """What ``GVLAPolicy`` calls with the dataset metadata it is built on."""
    if meta is not None and hasattr(meta, "video_keys"):
        if config.decoded_frame_cache_mb:
            check_lerobot_seam()
        set_budget(meta, config.decoded_frame_cache_mb)


def check_lerobot_seam() -> None:
    """Raise ``RuntimeError`` if ``DatasetReader.get_item`` no longer reads a sample through the two
    methods the cache wraps (a LeRobot upgrade): then the cache would silently do nothing."""
    missing = missing_calls(DatasetReader.get_item, ("self._query_hf_dataset(", "self._query_videos("))
    if missing:
        raise RuntimeError(
            f"GVLA's decoded-frame cache cannot work with this LeRobot: DatasetReader.get_item no longer "
            f"calls {', '.join(m[5:] + '...)' for m in missing)}. Train with {SWITCH} until "
            "lerobot_gvla.frame_cache is updated."
        )


# --------------------------------------------------------------------------------------------------
# The seam in LeRobot's DatasetReader
# --------------------------------------------------------------------------------------------------
def _cache_for(reader: DatasetReader) -> FrameCache | None:
    """The reader's cache, made on its first query; None when its dataset has no budget."""
    budget = getattr(reader._meta, BUDGET_ATTR, None)
    if budget is None:
        return None
    cache = _caches.get(reader)
    if cache is None:
        cache = _caches[reader] = FrameCache(budget.nbytes)
    return cache


# (a re-import must not wrap the wrapper)
_original_query_videos = getattr(DatasetReader._query_videos, "__wrapped__", DatasetReader._query_videos)


def _cached_query_videos(
    self, query_timestamps: dict[str, list[float]], ep_idx: int
) -> dict[str, torch.Tensor]:
    cache = _cache_for(self)
    if cache is None:
        return _original_query_videos(self, query_timestamps, ep_idx)
    ep = int(ep_idx)
    found = {k: cache.get((ep, k, tuple(ts))) for k, ts in query_timestamps.items()}
    missing = {k: ts for k, ts in query_timestamps.items() if found[k] is None}
    if missing:
        decoded = _original_query_videos(self, missing, ep_idx)
        for k, frames in decoded.items():
            cache.put((ep, k, tuple(missing[k])), frames)
            found[k] = frames
    return {k: found[k] for k in query_timestamps}


_cached_query_videos.__wrapped__ = _original_query_videos  # type: ignore[attr-defined]

_original_query_rows = getattr(
    DatasetReader._query_hf_dataset, "__wrapped__", DatasetReader._query_hf_dataset
)


def _cached_query_rows(self, query_indices: dict[str, list[int]]) -> dict:
    cache = _cache_for(self)
    if cache is None:
        return _original_query_rows(self, query_indices)
    # The video keys are skipped by the original too; a key is (column, the indices it reads).
    wanted = {k: q for k, q in query_indices.items() if k not in self._meta.video_keys}
    found = {k: cache.get(("rows", k, tuple(int(i) for i in q))) for k, q in wanted.items()}
    missing = {k: q for k, q in wanted.items() if found[k] is None}
    if missing:
        for k, rows in _original_query_rows(self, missing).items():
            # rows are kept as they are (a zero of a float row could come back with another sign)
            cache.put(("rows", k, tuple(int(i) for i in missing[k])), rows, compact=False)
            found[k] = rows
    return {k: found[k] for k in wanted}


_cached_query_rows.__wrapped__ = _original_query_rows  # type: ignore[attr-defined]


def install() -> None:
    """Install the wrappers (idempotent; done when this module is imported)."""
    if DatasetReader._query_videos is not _cached_query_videos:
        DatasetReader._query_videos = _cached_query_videos
    if DatasetReader._query_hf_dataset is not _cached_query_rows:
        DatasetReader._query_hf_dataset = _cached_query_rows


install()
