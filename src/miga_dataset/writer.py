"""Write a MiGA dataset with LeRobot's own writer (``LeRobotDataset.create`` / ``add_frame`` /
``save_episode`` / ``finalize``).

The dataset is written into a hidden staging folder beside ``root`` and renamed into place by
:meth:`MigaDatasetWriter.commit`, after LeRobot's ``finalize`` and after the MiGA metadata are
attached; an error (or :meth:`abort`) removes the staging folder. ``root`` therefore either does
not exist or holds a complete dataset: nothing half-written is ever left at ``root``.
"""

from __future__ import annotations

import contextlib
import functools
import glob
import logging
import os
import queue
import re
import shutil
import socket
import tempfile
import threading
import uuid
from collections.abc import Mapping, Sequence
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np

from miga_dataset.atomic import follow_umask_tree
from miga_dataset.metadata import MigaInfo, write_miga_info
from miga_dataset.schema import (
    ACTION_KEY,
    DEFAULT_CAMERAS,
    ENV_STATE_KEY,
    GRIPPER_KEYS,
    GRIPPER_LEVELS,
    ORIGINS,
    STATE_KEY,
    SUBSTEP_KEY,
    TASK_CATEGORIES,
    MigaFormatError,
    depth_key,
    features_layouts,
    miga_features,
    rgb_key,
)
from miga_taxonomy import Taxonomy, default_taxonomy

logger = logging.getLogger(__name__)

#: decoding backend used by this project's tools (torchcodec needs system FFmpeg libraries)
VIDEO_BACKEND = "pyav"

# SVT-AV1 prints its whole configuration at info level for every video; keep errors only.
os.environ.setdefault("SVT_LOG", "1")


#: RGB codecs of the writer (``vcodec``): name -> LeRobot ``RGBEncoderConfig`` fields
RGB_CODECS: dict[str, dict[str, Any]] = {
    # libx264 at its fastest preset: ~10x less encoding time than AV1 for ~1.5x the bytes
    "h264": {"vcodec": "h264", "crf": 23, "preset": "ultrafast"},
    # LeRobot's default: AV1 (SVT-AV1), crf 30, preset 12 (SVT-AV1 3.0 maps 12 and 13 to 10,
    # its fastest preset)
    "libsvtav1": {},
}
RGB_CODEC_ALIASES = {"av1": "libsvtav1"}
#: RGB codec used when none is given: the cheapest to write (docs/dataset_format.md, Throughput)
DEFAULT_VCODEC = "h264"
#: streaming encoding (LeRobot's ``streaming_encoding``) when not given: frames go straight to
#: one encoder thread per camera, with no PNG / TIFF staging and no encoding pass at save time
DEFAULT_STREAMING_ENCODING = True


def resolve_vcodec(vcodec: str | None, image_size: int | tuple[int, int] | None = None) -> str:
    """The RGB codec the writer uses for ``vcodec`` (``None``: :data:`DEFAULT_VCODEC`).

    libx264 needs even frame sizes (4:2:0 chroma): odd sizes fall back to AV1 when no codec was
    asked for, and are an error when h264 was. A name LeRobot does not know is an error listing
    the valid ones.
    """
    from lerobot.configs import VALID_VIDEO_CODECS

    asked = vcodec not in (None, "")
    name = RGB_CODEC_ALIASES.get(vcodec, vcodec) if asked else DEFAULT_VCODEC
    if name not in VALID_VIDEO_CODECS:
        valid = [*RGB_CODECS, *sorted(set(VALID_VIDEO_CODECS) - set(RGB_CODECS)), *RGB_CODEC_ALIASES]
        raise MigaFormatError(f"--vcodec {vcodec!r} is not a known video codec; valid: {', '.join(valid)}")
    if name == "h264" and image_size is not None:
        h, w = (image_size, image_size) if isinstance(image_size, int) else tuple(image_size)
        if h % 2 or w % 2:
            if asked:
                raise MigaFormatError(
                    f"--vcodec=h264 needs even image sizes, got {h}x{w}; use --vcodec=libsvtav1"
                )
            logger.info("image size %dx%d is odd: RGB videos use libsvtav1 (h264 needs even sizes)", h, w)
            name = "libsvtav1"
    return name


def default_rgb_encoder(vcodec: str | None = None, encoder_threads: int | None = None):
    """LeRobot's RGB encoder config for ``vcodec`` (``None``: :data:`DEFAULT_VCODEC`).

    ``encoder_threads`` is accepted for backward compatibility; LeRobot passes its own global
    ``encoder_threads`` to the codec.
    """
    from lerobot.configs import RGBEncoderConfig

    name = resolve_vcodec(vcodec)
    if name in RGB_CODECS:
        return RGBEncoderConfig(**RGB_CODECS[name])
    return RGBEncoderConfig(vcodec=name)


def default_depth_encoder(depth_max_m: float | None = None, encoder_threads: int | None = None):
    """LeRobot's depth encoder (12-bit log quantisation, lossless HEVC), tuned for speed.

    The stream is lossless, so the encoder settings change only encoding speed and file size:
    x265's ``ultrafast`` preset (2.5x less CPU than its default preset at 128 px, for 2.4x the
    bytes) with 16 x 16 coding tree units (``ctu=16``: 40 % less again, 1-4 % more bytes). With
    ``encoder_threads=1`` x265 also runs without its thread pool (``pools=none``), which saves its
    synchronisation where one process already runs one encoder per camera.
    """
    from lerobot.configs import DepthEncoderConfig

    params = "lossless=1:log-level=error:ctu=16"
    if encoder_threads == 1:
        params += ":pools=none:frame-threads=1"
    kwargs: dict[str, Any] = {"preset": "ultrafast", "extra_options": {"x265-params": params}}
    if depth_max_m is not None:
        kwargs["depth_max"] = float(depth_max_m)
    return DepthEncoderConfig(**kwargs)


# --- streaming encoder -----------------------------------------------------------------------
_END, _CANCEL = object(), object()


class _CameraStream(threading.Thread):
    """One camera of one episode: encodes the frames it is fed into an MP4 file (PyAV releases the
    GIL while encoding) and accumulates exact histograms for the episode's statistics."""

    def __init__(
        self,
        key: str,
        path: Path,
        fps: int,
        encoder,
        encoder_threads: int | None,
        is_depth: bool,
        queue_size: int,
    ) -> None:
        super().__init__(name=f"miga-encode-{key}", daemon=True)
        self.key, self.path, self.fps, self.encoder, self.is_depth = key, path, fps, encoder, is_depth
        self.options = encoder.get_codec_options(encoder_threads, as_strings=True)
        self.frames: queue.Queue = queue.Queue(maxsize=queue_size)
        self.error: BaseException | None = None
        self.count = 0
        self.hist: np.ndarray | None = None  # RGB: (channels, 256) value counts; depth: 12-bit code counts
        self.depth_scale = 1.0  # depth statistics in the input's unit: metres (floats) or mm (integers)
        self.finished = False

    def put(self, item) -> None:
        """Queue a frame; blocks while the queue is full (never drops one)."""
        while True:
            if self.error is not None or not self.is_alive():
                raise RuntimeError(f"video encoder of {self.key} stopped: {self.error!r}")
            try:
                self.frames.put(item, timeout=0.5)
                return
            except queue.Full:
                continue

    def run(self) -> None:
        import av

        container = stream = None
        try:
            while True:
                item = self.frames.get()
                if item is _CANCEL:
                    return
                if item is _END:
                    break
                frame = self._depth_frame(item) if self.is_depth else self._rgb_frame(item)
                if container is None:
                    container = av.open(str(self.path), "w")
                    stream = container.add_stream(self.encoder.vcodec, self.fps, options=self.options)
                    stream.pix_fmt = self.encoder.pix_fmt
                    stream.width, stream.height = frame.width, frame.height
                    stream.time_base = Fraction(1, self.fps)
                frame.pts = self.count
                frame.time_base = Fraction(1, self.fps)
                for packet in stream.encode(frame):
                    container.mux(packet)
                self.count += 1
            if container is not None:
                for packet in stream.encode():  # flush
                    container.mux(packet)
                container, done = None, container
                done.close()
            self.finished = True
        except BaseException as err:  # raised in the caller by put() / finish_episode()
            self.error = err
        finally:
            if container is not None:
                with contextlib.suppress(Exception):
                    container.close()

    def _rgb_frame(self, image: np.ndarray):
        import av

        if image.ndim == 3 and image.shape[-1] != 3 and image.shape[0] == 3:
            image = image.transpose(1, 2, 0)  # CHW -> HWC
        if image.ndim != 3 or image.shape[-1] != 3:
            raise ValueError(f"RGB frames are (H, W, 3) or (3, H, W), got shape {image.shape}")
        if image.dtype != np.uint8:  # LeRobot's convention for float images: [0, 1]
            image = (image * 255).astype(np.uint8)
        image = np.ascontiguousarray(image)
        counts = np.stack([np.bincount(image[..., c].ravel(), minlength=256) for c in range(3)])
        self.hist = counts if self.hist is None else self.hist + counts
        return av.VideoFrame.from_ndarray(image, format="rgb24")

    def _depth_frame(self, depth: np.ndarray):
        import av
        from lerobot.datasets.depth_utils import quantize_depth
        from lerobot.datasets.pyav_utils import write_u16_plane

        enc = self.encoder
        if self.count == 0 and not np.issubdtype(depth.dtype, np.floating):
            self.depth_scale = 1000.0  # integer depth is millimetres (LeRobot's convention)
        codes = quantize_depth(
            depth,
            depth_min=enc.depth_min,
            depth_max=enc.depth_max,
            shift=enc.shift,
            use_log=enc.use_log,
            pix_fmt=enc.pix_fmt,
            video_backend=None,
        )
        counts = np.bincount(codes.ravel(), minlength=4096)
        self.hist = counts if self.hist is None else self.hist + counts
        frame = av.VideoFrame.from_ndarray(codes, format=enc.pix_fmt)
        write_u16_plane(frame.planes[0], codes)
        return frame

    def statistics(self) -> dict[str, np.ndarray]:
        """LeRobot's per-episode image statistics, per channel, in the input's units (0-255 for
        RGB, metres for float depth), exact over every pixel of every frame.

        RGB from the value counts; depth from the counts of the stored 12-bit codes, i.e. the
        statistics of the depth the dataset returns (quantised, clipped to [depth_min, depth_max]).
        Quantiles are the inverse of the empirical distribution function (LeRobot interpolates a
        5000-bin histogram: the same within 1/5000 of the value range); ``count`` is the number of
        frames, as for every other feature.
        """
        from lerobot.datasets.compute_stats import DEFAULT_QUANTILES

        if self.is_depth:
            from lerobot.datasets.depth_utils import dequantize_depth

            enc = self.encoder
            codes = np.arange(self.hist.size, dtype=np.uint16).reshape(1, -1)
            values = (
                dequantize_depth(
                    codes,
                    depth_min=enc.depth_min,
                    depth_max=enc.depth_max,
                    shift=enc.shift,
                    use_log=enc.use_log,
                    output_unit="m",
                    output_tensor=False,
                )
                .astype(np.float64)
                .reshape(-1)
                * self.depth_scale
            )
            hist = self.hist.reshape(1, -1)
        else:
            values = np.arange(256, dtype=np.float64)
            hist = self.hist
        n = hist.sum(axis=1, keepdims=True).astype(np.float64)
        mean = (hist @ values) / n[:, 0]
        var = (hist @ values**2) / n[:, 0] - mean**2
        cum = np.cumsum(hist, axis=1)
        present = hist > 0
        stats = {
            "min": values[np.argmax(present, axis=1)],
            "max": values[hist.shape[1] - 1 - np.argmax(present[:, ::-1], axis=1)],
            "mean": mean,
            "std": np.sqrt(np.maximum(var, 0.0)),
            "count": np.array([self.count]),
        }
        for q in DEFAULT_QUANTILES:
            stats[f"q{int(q * 100):02d}"] = values[np.argmax(cum >= q * n, axis=1)]
        return stats


class MigaStreamingEncoder:
    """Streaming video encoder for LeRobot's writer (its ``StreamingVideoEncoder`` interface).

    Like LeRobot's, it encodes each camera in its own thread as frames arrive, so there is no PNG /
    TIFF staging and ``save_episode`` does not encode. It differs in what makes offline generation
    cheap and safe:

    * statistics come from exact per-channel histograms (a ``bincount`` per frame) instead of
      LeRobot's per-frame 5000-bin running histograms, which cost more than the encoding itself
      (about 1.7 ms per 128 x 128 RGB frame against 0.14 ms);
    * a full queue blocks the caller instead of dropping the frame;
    * an encoder error is raised by the next ``feed_frame`` / ``finish_episode`` instead of being
      logged, and ``finish_episode`` waits for the encoders however long they take.

    The videos are the same: same codec options, pixel formats, time base and depth quantisation
    (LeRobot's ``quantize_depth``).
    """

    def __init__(
        self,
        fps: int,
        rgb_encoder=None,
        depth_encoder=None,
        queue_maxsize: int = 256,
        encoder_threads: int | None = None,
    ) -> None:
        from lerobot.configs import DepthEncoderConfig, RGBEncoderConfig

        self.fps = fps
        self.rgb_encoder = rgb_encoder or RGBEncoderConfig()
        self.depth_encoder = depth_encoder or DepthEncoderConfig()
        self.queue_maxsize = max(1, int(queue_maxsize))
        self.encoder_threads = encoder_threads
        self._streams: dict[str, _CameraStream] = {}

    def start_episode(
        self, video_keys: list[str], temp_dir: Path, depth_video_keys: list[str] | None = None
    ) -> None:
        self.cancel_episode()
        depth = set(depth_video_keys or ())
        for key in video_keys:
            # one folder per video: LeRobot removes the video's folder once it is moved in place
            folder = Path(tempfile.mkdtemp(dir=temp_dir, prefix=".miga-encode-"))
            stream = _CameraStream(
                key,
                folder / f"{key.replace('/', '_')}.mp4",
                self.fps,
                self.depth_encoder if key in depth else self.rgb_encoder,
                self.encoder_threads,
                key in depth,
                self.queue_maxsize,
            )
            stream.start()
            self._streams[key] = stream

    def feed_frame(self, video_key: str, image: np.ndarray) -> None:
        if video_key not in self._streams:
            raise RuntimeError("no episode in progress: start_episode() first")
        # a copy: the caller (a renderer, a camera driver) may reuse its buffer
        self._streams[video_key].put(np.array(image, copy=True))

    def finish_episode(self) -> dict[str, tuple[Path, dict | None]]:
        if not self._streams:
            raise RuntimeError("no episode in progress")
        streams, self._streams = self._streams, {}
        try:
            for s in streams.values():
                s.put(_END)
            for s in streams.values():
                s.join()
            for s in streams.values():
                if not s.finished or s.count == 0:
                    raise RuntimeError(f"video encoder of {s.key} failed: {s.error!r}")
            return {key: (s.path, s.statistics()) for key, s in streams.items()}
        except BaseException:
            self._stop(streams)
            raise

    def cancel_episode(self) -> None:
        streams, self._streams = self._streams, {}
        self._stop(streams)

    @staticmethod
    def _stop(streams: Mapping[str, _CameraStream]) -> None:
        for s in streams.values():
            with contextlib.suppress(queue.Empty):
                while True:  # drop what is queued, so the cancel marker gets in at once
                    s.frames.get_nowait()
            if s.is_alive():
                s.frames.put(_CANCEL)
        for s in streams.values():
            s.join()
            shutil.rmtree(s.path.parent, ignore_errors=True)

    def close(self) -> None:
        self.cancel_episode()


def _dataset_class(streaming_encoder: str):
    """``LeRobotDataset``, or a subclass that builds a :class:`MigaStreamingEncoder`."""
    from lerobot.datasets import LeRobotDataset

    if streaming_encoder == "lerobot":
        return LeRobotDataset
    if streaming_encoder != "miga":
        raise MigaFormatError(f"streaming_encoder must be 'miga' or 'lerobot', got {streaming_encoder!r}")
    return _miga_dataset_class()


@functools.cache
def _miga_dataset_class():
    from lerobot.datasets import LeRobotDataset

    class MigaLeRobotDataset(LeRobotDataset):
        """LeRobot's dataset, with MiGA's streaming encoder (LeRobot's own construction hook)."""

        @staticmethod
        def _build_streaming_encoder(fps, rgb_encoder, depth_encoder, encoder_queue_maxsize, encoder_threads):
            return MigaStreamingEncoder(
                fps,
                rgb_encoder=rgb_encoder,
                depth_encoder=depth_encoder,
                queue_maxsize=encoder_queue_maxsize,
                encoder_threads=encoder_threads,
            )

    return MigaLeRobotDataset


#: LeRobot's streaming encoder drops frames when a camera's queue is full; with it, the queue is
#: sized to hold this many frames (a whole episode) and longer episodes are refused
MAX_STREAMED_EPISODE_FRAMES = 100_000


@contextlib.contextmanager
def _skip_noop_image_embedding():
    """Skip LeRobot's ``embed_images`` where it has nothing to embed.

    ``DatasetWriter.save_episode`` passes every episode through ``embed_images``, a per-row
    ``datasets.Dataset.map(embed_table_storage)``. With no image column stored in the parquet
    files (cameras are videos) the map only rebuilds the same table, row by row: about 1 ms of CPU
    per frame at 128 px, a quarter of what the streaming encoders cost. While this context is
    active, ``embed_images`` returns the episode unchanged when no column needs embedding
    (``datasets.features.require_storage_embed``, the test ``embed_table_storage`` applies itself)
    and runs LeRobot's otherwise. The parquet data are the same; only the ``datasets`` cache
    fingerprint the map adds to the schema metadata is absent.
    """
    from datasets.features.features import require_storage_embed
    from lerobot.datasets import dataset_writer

    original = getattr(dataset_writer, "embed_images", None)
    if original is None:  # another LeRobot layout: nothing to skip
        yield
        return

    def embed_images(dataset):
        if any(require_storage_embed(ft) for ft in dataset.features.values()):
            return original(dataset)
        return dataset

    dataset_writer.embed_images = embed_images
    try:
        yield
    finally:
        dataset_writer.embed_images = original


def staging_path(root: Path, tag: str = "writing") -> Path:
    """A hidden sibling of ``root`` to build it in: ``.<name>.<tag>-<pid>-<random>-<host>``.

    The process id and host in the name let :func:`clean_stale_staging` tell the leftovers of a
    killed run from the folder of a run still going.
    """
    host = re.sub(r"[^A-Za-z0-9_.]", "_", socket.gethostname())
    return root.parent / f".{root.name}.{tag}-{os.getpid()}-{uuid.uuid4().hex[:8]}-{host}"


_STAGING_RE = re.compile(r"^-(?P<pid>\d+)-[0-9a-f]{8}(?:-(?P<host>.+))?$")


def clean_stale_staging(root: Path, tags: Sequence[str]) -> list[Path]:
    """Remove the :func:`staging_path` folders of ``root`` left by killed runs; returns them.

    A folder whose process still runs on this host, or that was made on another host, is kept.
    """
    from miga_dataset.swap import pid_alive

    root = Path(root)
    removed = []
    if not root.parent.is_dir():
        return removed
    here = re.sub(r"[^A-Za-z0-9_.]", "_", socket.gethostname())
    for tag in tags:
        prefix = f".{root.name}.{tag}"
        for path in root.parent.glob(f"{glob.escape(prefix)}-*"):
            m = _STAGING_RE.match(path.name[len(prefix) :])
            if m is None:
                continue
            host = m.group("host")
            if host is not None and host != here:
                logger.warning("kept %s: it belongs to a run on host %s", path, host)
                continue
            if pid_alive(int(m.group("pid"))):
                continue
            shutil.rmtree(path, ignore_errors=True)
            logger.warning("removed %s, left by an interrupted run", path.name)
            removed.append(path)
    return removed


def ensure_writable_parent(root: Path, flag: str = "--root") -> None:
    """Fail early, naming the folder, when ``root`` cannot be created in its parent folder."""
    parent = Path(root).absolute().parent
    try:
        parent.mkdir(parents=True, exist_ok=True)
        probe = Path(tempfile.mkdtemp(prefix=f".{Path(root).name}.probe-", dir=parent))
        probe.rmdir()
    except OSError as err:
        raise MigaFormatError(
            f"{flag} {root}: cannot write into {parent} ({err.strerror or err}); choose a writable folder"
        ) from None


class MigaDatasetWriter:
    """Record MiGA episodes frame by frame into a new dataset folder.

    Usage::

        with MigaDatasetWriter("me/miga", root, fps=10, image_size=64) as w:
            w.begin_episode(platform="ur10", instance="ur10_suction_cup", task="lift the box from above",
                            task_name="FlatBox", category="flat", strategy="top_suction")
            for obs, action, substep in ...:
                w.add_frame(images=obs["pixels"], depth=obs["depth"], state=obs["agent_pos"],
                            action=action, substep=substep)
            w.end_episode(success=True)
        # leaving the block commits (or removes everything on an exception)

    Encoding (docs/dataset_format.md, Throughput): by default videos are encoded while the frames
    arrive (``streaming_encoding=True``), one thread per camera, by :class:`MigaStreamingEncoder`
    (``streaming_encoder="lerobot"``: LeRobot's own), RGB as h264 (``vcodec="libsvtav1"``: LeRobot's
    AV1), depth as lossless HEVC. ``streaming_encoding=False`` is LeRobot's default path: every
    frame staged as PNG / TIFF, encoded in ``end_episode``.
    """

    def __init__(
        self,
        repo_id: str,
        root: str | os.PathLike,
        *,
        fps: int,
        image_size: int | tuple[int, int] | None,
        cameras: Sequence[str] = DEFAULT_CAMERAS,
        depth_cameras: Sequence[str] = DEFAULT_CAMERAS,
        env_state_dim: int | None = None,
        use_videos: bool = True,
        taxonomy: Taxonomy | None = None,
        info: MigaInfo | None = None,
        vocabulary: Mapping[str, Sequence[str]] | None = None,
        substep_vocabulary: Sequence[str] | None = None,
        origin: str = "generated",
        robot_type: str | None = None,
        vcodec: str | None = None,
        depth_max_m: float | None = None,
        encoder_threads: int | None = None,
        image_writer_threads: int = 0,
        streaming_encoding: bool | None = None,
        streaming_encoder: str = "miga",
        staging: str | os.PathLike | None = None,
        state_names: Sequence[str] | None = None,
        action_names: Sequence[str] | None = None,
    ) -> None:
        self.root = Path(root)
        if self.root.exists():
            raise MigaFormatError(
                f"dataset folder {self.root} already exists; choose another --root or remove it first"
            )
        if origin not in ORIGINS:
            raise MigaFormatError(f"origin must be one of {ORIGINS}, got {origin!r}")
        self.repo_id = repo_id
        self.taxonomy = taxonomy or default_taxonomy()
        self.origin = origin
        self.cameras = list(cameras)
        self.depth_cameras = list(depth_cameras)
        self.env_state_dim = env_state_dim
        if info is None:
            info = MigaInfo.for_vocabulary(vocabulary, substep_vocabulary, self.taxonomy)
        elif vocabulary is not None or substep_vocabulary is not None:
            raise MigaFormatError("give either info or vocabulary / substep_vocabulary, not both")
        self.info = info
        self.features = miga_features(
            image_size,
            self.cameras,
            self.depth_cameras,
            env_state_dim,
            use_videos,
            vocabulary=self.info.vocabulary,
            substep_vocabulary=self.info.substep_vocabulary,
            state_names=state_names,
            action_names=action_names,
        )
        self.state_dim = int(self.features[STATE_KEY]["shape"][0])
        self.action_dim = int(self.features[ACTION_KEY]["shape"][0])
        self.info.state_layout, self.info.action_layout = features_layouts(self.features)
        self.info.cameras = list(self.cameras)
        self.info.depth_cameras = list(self.depth_cameras)
        if self.depth_cameras and image_size is not None and min(np.atleast_1d(image_size)) < 48:
            logger.warning(
                "depth images smaller than 48 px: x265's lossless HEVC was seen to alter a few depth codes "
                "on 32x32 frames; use an image size of at least 48 for exact depth"
            )
        self.vcodec = resolve_vcodec(vcodec, image_size if self.cameras else None)
        self.streaming_encoding = (
            DEFAULT_STREAMING_ENCODING if streaming_encoding is None else bool(streaming_encoding)
        )
        # LeRobot's own streaming encoder drops frames when its queue is full: give it room for
        # a whole episode; MiGA's blocks instead, so a short queue bounds the memory
        self._lerobot_streaming = self.streaming_encoding and streaming_encoder == "lerobot"
        dataset_class = _dataset_class(streaming_encoder)
        if staging is None:
            clean_stale_staging(self.root, ("writing",))
        self._staging = Path(staging) if staging is not None else staging_path(self.root)
        self._staging.parent.mkdir(parents=True, exist_ok=True)
        self.ds = dataset_class.create(
            repo_id,
            fps=fps,
            features=self.features,
            root=self._staging,
            robot_type=robot_type,
            use_videos=use_videos,
            video_backend=VIDEO_BACKEND,
            rgb_encoder=default_rgb_encoder(self.vcodec),
            depth_encoder=default_depth_encoder(depth_max_m, encoder_threads),
            encoder_threads=encoder_threads,
            image_writer_threads=image_writer_threads,
            streaming_encoding=self.streaming_encoding,
            encoder_queue_maxsize=MAX_STREAMED_EPISODE_FRAMES if self._lerobot_streaming else 256,
        )
        self._episodes: dict[int, dict[str, Any]] = {}
        self._current: dict[str, Any] | None = None
        self._closed = False

    # --- episodes ------------------------------------------------------------------------------
    @property
    def num_episodes(self) -> int:
        return self.ds.meta.total_episodes

    def begin_episode(
        self,
        *,
        platform: str,
        instance: str,
        task: str,
        task_name: str | None = None,
        category: str = "other",
        strategy: str = "unspecified",
        seed: int = -1,
        origin: str | None = None,
        gripper_description: str | None = None,
    ) -> None:
        """Start an episode of ``instance`` on ``platform``.

        ``task`` is the language instruction that reaches every policy: the objective only, the
        same for every gripper. ``gripper_description`` is the gripper-specific text (the
        ``language`` baseline's prompt); ``None`` takes the instance's taxonomy description.
        """
        if self._current is not None:
            raise RuntimeError("begin_episode() called twice without end_episode() / abort_episode()")
        if not isinstance(task, str) or not task.strip():
            raise MigaFormatError(f"task (the language instruction) must be a non-empty string, got {task!r}")
        if category not in TASK_CATEGORIES:
            raise MigaFormatError(f"unknown task category {category!r}; valid: {', '.join(TASK_CATEGORIES)}")
        if not isinstance(strategy, str) or not strategy:
            raise MigaFormatError(f"strategy must be a non-empty string, got {strategy!r}")
        if gripper_description is not None and (
            not isinstance(gripper_description, str) or not gripper_description.strip()
        ):
            raise MigaFormatError(
                f"gripper_description must be a non-empty string, got {gripper_description!r}"
            )
        indices = {"platform": self.info.index("platform", platform)}
        indices["instance"] = self.info.index("instance", instance)
        gtype = self.info.type_of(instance)
        indices["type"] = self.info.index("type", gtype)
        self._current = {
            "platform": platform,
            "type": gtype,
            "instance": instance,
            "task": task,
            "task_name": task_name or task,
            "category": category,
            "strategy": strategy,
            "seed": int(seed),
            "origin": origin or self.origin,
            "gripper_description": gripper_description or self.info.description_of(instance),
            "frames": 0,
            "indices": {
                GRIPPER_KEYS[level]: np.array([indices[level]], dtype=np.int64) for level in GRIPPER_LEVELS
            },
        }

    def add_frame(
        self,
        *,
        state: np.ndarray,
        action: np.ndarray,
        substep: str,
        images: Mapping[str, np.ndarray] | None = None,
        depth: Mapping[str, np.ndarray] | None = None,
        environment_state: np.ndarray | None = None,
        substep_description: str | None = None,
    ) -> None:
        """Add one frame: the observation at step t and the action taken at step t."""
        cur = self._require_episode()
        if self._lerobot_streaming and cur["frames"] >= MAX_STREAMED_EPISODE_FRAMES:
            raise MigaFormatError(
                f"episode longer than {MAX_STREAMED_EPISODE_FRAMES} frames: LeRobot's streaming encoder "
                f"would drop frames; use streaming_encoder='miga' or streaming_encoding=False"
            )
        frame: dict[str, Any] = {"task": cur["task"]}
        images = images or {}
        depth = depth or {}
        for cam in self.cameras:
            if cam not in images:
                raise MigaFormatError(f"frame is missing camera {cam!r}; got {sorted(images)}")
            frame[rgb_key(cam)] = np.asarray(images[cam])
        for cam in self.depth_cameras:
            if cam not in depth:
                raise MigaFormatError(f"frame is missing depth of camera {cam!r}; got {sorted(depth)}")
            d = np.asarray(depth[cam], dtype=np.float32)
            frame[depth_key(cam)] = d[..., None] if d.ndim == 2 else d
        frame[STATE_KEY] = _vector(state, self.state_dim, "state")
        frame[ACTION_KEY] = _vector(action, self.action_dim, "action")
        if self.env_state_dim:
            if environment_state is None:
                raise MigaFormatError("frame is missing environment_state (the dataset records it)")
            frame[ENV_STATE_KEY] = _vector(environment_state, self.env_state_dim, "environment_state")
        frame.update(cur["indices"])
        frame[SUBSTEP_KEY] = np.array([self.info.add_substep(substep, substep_description)], dtype=np.int64)
        self.ds.add_frame(frame)
        cur["frames"] += 1

    def end_episode(self, *, success: bool, failure_mode: str = "") -> int:
        """Save the episode (LeRobot ``save_episode``); returns its episode index."""
        cur = self._require_episode()
        if cur["frames"] == 0:
            raise MigaFormatError("cannot save an episode without frames")
        index = self.ds.meta.total_episodes
        with _skip_noop_image_embedding():
            self.ds.save_episode(parallel_encoding=False)
        self._episodes[index] = {
            **{k: cur[k] for k in ("platform", "type", "instance", "task_name", "category", "strategy")},
            "success": bool(success),
            "failure_mode": failure_mode or "",
            "origin": cur["origin"],
            "seed": cur["seed"],
            "gripper_description": cur["gripper_description"],
        }
        self._current = None
        return index

    def abort_episode(self) -> None:
        """Drop the frames of the episode in progress."""
        if self._current is not None:
            self.ds.clear_episode_buffer()
            self._current = None

    def _require_episode(self) -> dict[str, Any]:
        if self._current is None:
            raise RuntimeError("no episode in progress: call begin_episode() first")
        return self._current

    # --- commit / abort -----------------------------------------------------------------------
    def commit(self, provenance: Mapping[str, Any] | None = None) -> Path:
        """Finalize with LeRobot, attach the MiGA metadata and move the dataset to ``root``."""
        from miga_dataset.episodes import write_episode_columns

        if self._closed:
            raise RuntimeError("writer already closed")
        if self._current is not None:
            self.abort_episode()
        if self.num_episodes == 0:
            self.abort()
            raise MigaFormatError(f"no episode was saved; nothing written to {self.root}")
        try:
            self.ds.finalize()
            # LeRobot's PNG / TIFF staging (streaming_encoding=False) leaves its empty folders
            images = self._staging / "images"
            if images.is_dir() and not any(p.is_file() for p in images.rglob("*")):
                shutil.rmtree(images)
            write_episode_columns(self._staging, self._episodes)
            if provenance:
                self.info.provenance.update(provenance)
            write_miga_info(self._staging, self.info)
            # LeRobot concatenates each episode's video into the file of its chunk through a
            # NamedTemporaryFile (mode 0600) that it then moves into place: every file of the
            # dataset gets the umask's mode, as LeRobot's other files (and a group folder) expect
            follow_umask_tree(self._staging)
            if self.root.exists():
                raise MigaFormatError(
                    f"dataset folder {self.root} appeared while writing; not overwriting it"
                )
            os.rename(self._staging, self.root)
        except BaseException:
            self.abort()
            raise
        self._closed = True
        return self.root

    def abort(self) -> None:
        """Remove everything written so far (the staging folder)."""
        if self._closed:
            return
        self._closed = True
        # Close LeRobot's writers first: a buffered metadata flush at garbage collection would
        # otherwise recreate the staging folder after it is removed.
        try:
            self.ds.finalize()
        except Exception:  # pragma: no cover - best effort
            logger.debug("finalize during abort failed", exc_info=True)
        shutil.rmtree(self._staging, ignore_errors=True)

    def __enter__(self) -> MigaDatasetWriter:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if self._closed:
            return
        if exc_type is None:
            self.commit()
        else:
            self.abort()


def _vector(value: Any, dim: int, name: str) -> np.ndarray:
    arr = np.asarray(value, dtype=np.float32).reshape(-1)
    if arr.shape != (dim,):
        raise MigaFormatError(f"{name} must have shape ({dim},), got {np.shape(value)}")
    if not np.all(np.isfinite(arr)):
        raise MigaFormatError(f"{name} has non-finite values: {arr.tolist()}")
    return arr
