"""Which video streams a LeRobotDataset decodes for a GVLA training run.

LeRobot 0.6.1's ``DatasetReader.get_item`` decodes every stream of ``meta.video_keys`` for every
sample, and neither ``make_dataset`` nor ``LeRobotDataset`` takes a list of streams to load. pi0 /
pi0.5 read RGB cameras only, so for a MiGA dataset half the decoding work (its depth streams) is
thrown away. This module is the one place where GVLA narrows that:

* :func:`skip_unused_streams` is called by ``GVLAPolicy`` when it is built on a dataset's metadata
  (``lerobot-train`` builds the policy on ``dataset.meta``, the object the dataset's reader reads).
  It records on that metadata the video streams the policy reads, as a :class:`DecodedStreams`.
  ``--policy.decode_unused_streams=true`` leaves the dataset alone.
* A wrapper of ``DatasetReader._get_query_timestamps`` (installed when this module is imported)
  drops the other streams from the per-sample query, so ``_query_videos`` never decodes them. A
  reader whose metadata carries no :class:`DecodedStreams` (any other policy, any other tool) is
  unchanged.

What is skipped: every depth stream (``meta.depth_keys``, or a one-channel video: what GVLA drops
from its inputs), and an RGB camera the policy does not take as input, the latter only when every
camera the policy reads is found under its own name in the dataset (with a ``rename_map`` in play
only depth is skipped) and the reader has no image transforms (LeRobot's transform loop reads every
RGB camera of the sample).

The selection travels to ``DataLoader`` workers with the dataset: unpickling a
:class:`DecodedStreams` imports this module, which installs the wrapper in the worker.
:func:`check_lerobot_seam` raises when LeRobot's reader no longer has the shape the wrapper relies on.
"""

from __future__ import annotations

import inspect
import logging
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

from lerobot.datasets import dataset_reader
from lerobot.datasets.dataset_reader import DatasetReader

from lerobot_gvla.lerobot_seams import missing_calls

logger = logging.getLogger(__name__)

#: attribute of a ``LeRobotDatasetMetadata`` holding its :class:`DecodedStreams`
SELECTION_ATTR = "gvla_decoded_streams"
#: the config switch that turns the selection off (named in messages)
SWITCH = "--policy.decode_unused_streams=true"
EMPTY_CAMERA_PREFIX = "observation.images.empty_camera_"


class StreamSelectionError(RuntimeError):
    """LeRobot's dataset reader changed shape: the stream selection cannot be applied."""


@dataclass(frozen=True)
class DecodedStreams:
    """The video streams of a dataset that its reader decodes (the others are skipped)."""

    keep: frozenset[str]
    skipped: tuple[str, ...]
    #: RGB cameras skipped; they are decoded again while the reader applies image transforms
    skipped_rgb: tuple[str, ...] = ()

    def __reduce__(self):  # unpickling (a spawned DataLoader worker) imports this module
        return (_rebuild, (sorted(self.keep), self.skipped, self.skipped_rgb))


def _rebuild(keep: list[str], skipped: tuple[str, ...], skipped_rgb: tuple[str, ...]) -> DecodedStreams:
    return DecodedStreams(frozenset(keep), tuple(skipped), tuple(skipped_rgb))


def is_depth_stream(meta: Any, key: str) -> bool:
    """A depth map: LeRobot's ``depth_keys``, or any one-channel video (GVLA never reads those)."""
    if key in (getattr(meta, "depth_keys", None) or []):
        return True
    shape = tuple(meta.features[key].get("shape") or ())
    return len(shape) == 3 and 1 in (shape[0], shape[-1])


def streams_to_skip(meta: Any, used_keys: Iterable[str]) -> tuple[list[str], list[str]]:
    """(depth streams, RGB cameras) of ``meta.video_keys`` that a policy reading ``used_keys`` skips."""
    # the policy's empty cameras (``empty_cameras``) are made by the policy, not read from the data
    used = {k for k in used_keys if not k.startswith(EMPTY_CAMERA_PREFIX)}
    videos = list(meta.video_keys)
    depth = [k for k in videos if k not in used and is_depth_stream(meta, k)]
    # Only when every camera the policy reads is in the dataset under its own name: otherwise a
    # rename_map may feed one of these streams to the policy under another name.
    cameras_by_name = used <= set(meta.camera_keys)
    rgb = [k for k in videos if k not in used and k not in depth] if cameras_by_name else []
    return depth, rgb


def skip_unused_streams(meta: Any, used_keys: Iterable[str]) -> DecodedStreams:
    """Make readers of ``meta`` decode only the video streams in ``used_keys`` (see the module doc).

    Returns the selection (also stored on ``meta``); a dataset with nothing to skip is left as is.
    """
    check_lerobot_seam()
    depth, rgb = streams_to_skip(meta, used_keys)
    skipped = tuple(depth + rgb)
    keep = frozenset(k for k in meta.video_keys if k not in skipped)
    selection = DecodedStreams(keep=keep, skipped=skipped, skipped_rgb=tuple(rgb))
    if skipped:
        setattr(meta, SELECTION_ATTR, selection)
        logger.info(
            "GVLA: the dataset's video streams %s are not decoded (the policy does not read them; "
            "%s decodes them)",
            list(skipped),
            SWITCH,
        )
    return selection


def select_streams_for(config: Any, meta: Any | None) -> DecodedStreams | None:
    """What ``GVLAPolicy`` calls with the dataset metadata it is built on: skip the streams its
    cameras (``config.image_features``) do not include, unless ``config.decode_unused_streams``."""
    if meta is None or not hasattr(meta, "video_keys") or getattr(config, "decode_unused_streams", False):
        return None
    return skip_unused_streams(meta, config.image_features)


def decode_all_streams(meta: Any) -> None:
    """Undo :func:`skip_unused_streams`: readers of ``meta`` decode every stream again."""
    if hasattr(meta, SELECTION_ATTR):
        delattr(meta, SELECTION_ATTR)


def decoded_streams(meta: Any) -> DecodedStreams | None:
    """The selection recorded on ``meta`` (None: every stream is decoded)."""
    return getattr(meta, SELECTION_ATTR, None)


# --------------------------------------------------------------------------------------------------
# The seam in LeRobot's DatasetReader
# --------------------------------------------------------------------------------------------------
# (a re-import must not wrap the wrapper)
_original_query_timestamps = getattr(
    DatasetReader._get_query_timestamps, "__wrapped__", DatasetReader._get_query_timestamps
)


def _selected_query_timestamps(self, current_ts, query_indices=None):
    timestamps = _original_query_timestamps(self, current_ts, query_indices)
    selection = getattr(self._meta, SELECTION_ATTR, None)
    if selection is None:
        return timestamps
    # LeRobot's image-transform loop indexes every RGB camera of the sample: decode those then.
    rgb_needed = set(selection.skipped_rgb) if self._image_transforms is not None else set()
    return {k: v for k, v in timestamps.items() if k in selection.keep or k in rgb_needed}


_selected_query_timestamps.__wrapped__ = _original_query_timestamps  # type: ignore[attr-defined]


def check_lerobot_seam() -> None:
    """Raise :class:`StreamSelectionError` if ``DatasetReader`` no longer works the way the wrapper needs:
    ``get_item`` decodes exactly the streams ``_get_query_timestamps`` returns, via ``_query_videos``."""
    problems = [
        f"DatasetReader.get_item no longer calls {call[5:]}...)"
        for call in missing_calls(
            DatasetReader.get_item, ("self._get_query_timestamps(", "self._query_videos(query_timestamps")
        )
    ]
    params = list(inspect.signature(_original_query_timestamps).parameters)
    if params[:3] != ["self", "current_ts", "query_indices"]:
        problems.append(f"DatasetReader._get_query_timestamps takes {params}")
    if not hasattr(dataset_reader, "decode_video_frames"):
        problems.append("lerobot.datasets.dataset_reader has no decode_video_frames")
    if DatasetReader._get_query_timestamps is not _selected_query_timestamps:
        problems.append("the wrapper of DatasetReader._get_query_timestamps is not installed")
    if problems:
        raise StreamSelectionError(
            "GVLA cannot limit which video streams LeRobot decodes: "
            + "; ".join(problems)
            + f". Train with {SWITCH} (decode every stream) until lerobot_gvla.dataset_streams is updated."
        )


def install() -> None:
    """Install the wrapper (idempotent; done when this module is imported)."""
    if DatasetReader._get_query_timestamps is not _selected_query_timestamps:
        DatasetReader._get_query_timestamps = _selected_query_timestamps


install()
