"""The writer's encoding options: codecs, streaming encoders, their statistics and failure paths."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from miga_testlib import IMAGE_SIZE

from miga_dataset.schema import MigaFormatError, depth_key, rgb_key
from miga_dataset.sources import Cell, EpisodeSpec, make_source
from miga_dataset.validate import validate_dataset
from miga_dataset.writer import (
    MigaDatasetWriter,
    MigaStreamingEncoder,
    _skip_noop_image_embedding,
    default_depth_encoder,
    default_rgb_encoder,
    resolve_vcodec,
)

CELL = Cell("SyntheticLift", "franka_panda", "franka_hand")


def _episodes(n: int = 2, length: int = 14, size: int = IMAGE_SIZE):
    src = make_source("synthetic", image_size=size, episode_length=[length, length])
    src.open(CELL)
    out = []
    for k in range(n):
        ep = src.episode(EpisodeSpec(CELL, k, 100 + k, False))
        out.append((ep.header, list(ep.frames())))
    return out


def _write(root: Path, episodes, **options) -> Path:
    w = MigaDatasetWriter("test/enc", root, fps=10, image_size=IMAGE_SIZE, env_state_dim=7, **options)
    for header, frames in episodes:
        w.begin_episode(
            platform=CELL.platform,
            instance=CELL.gripper,
            task=header.instruction,
            task_name=header.task_name,
            category=header.category,
            strategy=header.strategy,
        )
        for fr in frames:
            w.add_frame(
                state=fr.state,
                action=fr.action,
                substep=fr.substep,
                images=fr.images,
                depth=fr.depth,
                environment_state=fr.environment_state,
            )
        w.end_episode(success=True)
    return w.commit()


VARIANTS = {
    "default": {},
    "staged_av1": {"streaming_encoding": False, "vcodec": "libsvtav1"},
    "staged_h264": {"streaming_encoding": False, "vcodec": "h264"},
    "lerobot_streaming_h264": {"streaming_encoder": "lerobot", "vcodec": "h264"},
    "streaming_av1": {"vcodec": "av1"},
}


@pytest.mark.parametrize("variant", list(VARIANTS))
def test_roundtrip_per_encoding(variant, tmp_path):
    """Every configuration stores what was written: RGB within the codec's loss, depth to the
    quantisation, and a valid MiGA dataset (statistics included)."""
    from lerobot.datasets import LeRobotDataset

    episodes = _episodes()
    root = _write(tmp_path / "ds", episodes, **VARIANTS[variant])
    assert validate_dataset(root) == []
    assert not [p.name for p in root.iterdir() if p.name not in ("data", "meta", "videos")]
    info = json.loads((root / "meta" / "info.json").read_text())
    codec = info["features"][rgb_key("front")]["info"]["video.codec"]
    assert codec == ("av1" if "av1" in variant else "h264")
    assert info["features"][depth_key("front")]["info"]["video.codec"] == "hevc"
    ds = LeRobotDataset("test/enc", root=root, video_backend="pyav", depth_output_unit="m")
    frames = [fr for _, ep in episodes for fr in ep]
    assert len(ds) == len(frames)
    for i, fr in enumerate(frames):
        item = ds[i]
        for cam, img in fr.images.items():
            got = item[rgb_key(cam)].numpy().transpose(1, 2, 0) * 255
            assert np.abs(got - img).mean() < 12.0, (variant, i, cam)
        for cam, d in fr.depth.items():
            np.testing.assert_allclose(item[depth_key(cam)].numpy()[0], d, atol=2e-3, rtol=2e-3)


def test_streaming_statistics_are_exact(tmp_path):
    """MiGA's streaming encoder: per-episode image statistics over every pixel of every frame
    (RGB from the values written, depth from the stored, quantised depth)."""
    from lerobot.configs import DepthEncoderConfig
    from lerobot.datasets.depth_utils import dequantize_depth, quantize_depth

    rng = np.random.default_rng(0)
    rgb = [rng.integers(0, 256, (IMAGE_SIZE, IMAGE_SIZE, 3), dtype=np.uint8) for _ in range(9)]
    depth = [rng.uniform(0.2, 14.0, (IMAGE_SIZE, IMAGE_SIZE, 1)).astype(np.float32) for _ in range(9)]
    enc = MigaStreamingEncoder(10, default_rgb_encoder(), default_depth_encoder(), queue_maxsize=2)
    enc.start_episode(["rgb", "depth"], tmp_path, depth_video_keys=["depth"])
    for im, d in zip(rgb, depth, strict=True):
        enc.feed_frame("rgb", im)
        enc.feed_frame("depth", d)
    out = enc.finish_episode()
    assert all(path.is_file() for path, _ in out.values())

    stats = out["rgb"][1]
    px = np.stack(rgb).reshape(-1, 3).astype(np.float64)
    np.testing.assert_array_equal(stats["min"], px.min(0))
    np.testing.assert_array_equal(stats["max"], px.max(0))
    np.testing.assert_allclose(stats["mean"], px.mean(0), rtol=1e-9)
    np.testing.assert_allclose(stats["std"], px.std(0), rtol=1e-9)
    for q in (1, 10, 50, 90, 99):
        np.testing.assert_array_equal(
            stats[f"q{q:02d}"], np.quantile(px, q / 100, axis=0, method="inverted_cdf")
        )
    assert stats["count"].tolist() == [9]

    cfg = DepthEncoderConfig()
    codes = quantize_depth(np.stack(depth).reshape(1, -1), video_backend=None)  # elementwise
    stored = dequantize_depth(codes, output_unit="m", output_tensor=False).astype(np.float64).reshape(-1)
    assert stored.max() == np.float32(cfg.depth_max)  # 14 m reads 10 m: the statistics say so too
    stats = out["depth"][1]
    assert stats["min"][0] == stored.min() and stats["max"][0] == stored.max()
    np.testing.assert_allclose(stats["mean"], [stored.mean()], rtol=1e-9)
    np.testing.assert_allclose(stats["std"], [stored.std()], rtol=1e-6)
    for q in (1, 10, 50, 90, 99):
        assert stats[f"q{q:02d}"][0] == np.quantile(stored, q / 100, method="inverted_cdf")


def test_streaming_statistics_match_lerobot(tmp_path):
    """On real frames the statistics agree with LeRobot's streaming encoder (same frames, all of
    them; LeRobot interpolates quantiles in a 5000-bin histogram) up to the count, which is the
    number of frames here and of pixels there."""
    episodes = _episodes(n=1, length=20)
    ours = json.loads((_write(tmp_path / "a", episodes) / "meta" / "stats.json").read_text())
    theirs = _write(tmp_path / "b", episodes, streaming_encoder="lerobot")
    theirs = json.loads((theirs / "meta" / "stats.json").read_text())
    for cam in ("front", "wrist"):
        a, b = ours[rgb_key(cam)], theirs[rgb_key(cam)]
        for s in ("min", "max", "mean", "std", "q01", "q10", "q50", "q90", "q99"):
            np.testing.assert_allclose(a[s], b[s], atol=2e-3, err_msg=f"{cam} {s}")
        assert a["count"] == [20]
        a, b = ours[depth_key(cam)], theirs[depth_key(cam)]  # in range: same up to the quantisation
        for s in ("min", "max", "mean", "std", "q50"):
            np.testing.assert_allclose(a[s], b[s], atol=2e-3, rtol=2e-3, err_msg=f"{cam} depth {s}")


def test_streaming_encoder_error_is_raised(tmp_path):
    enc = MigaStreamingEncoder(10, default_rgb_encoder(), default_depth_encoder())
    enc.start_episode(["rgb"], tmp_path)
    enc.feed_frame("rgb", np.zeros((IMAGE_SIZE, IMAGE_SIZE, 3), np.uint8))
    enc.feed_frame("rgb", np.zeros((IMAGE_SIZE, IMAGE_SIZE), np.uint8))  # not an RGB frame
    with pytest.raises(RuntimeError, match="video encoder of rgb"):
        for _ in range(100):  # the error surfaces at the latest in finish_episode()
            enc.feed_frame("rgb", np.zeros((IMAGE_SIZE, IMAGE_SIZE, 3), np.uint8))
        enc.finish_episode()
    enc.cancel_episode()  # what LeRobot's writer does on an error (clear_episode_buffer / finalize)
    assert list(tmp_path.iterdir()) == []  # the episode's temporary videos are gone


def test_abort_episode_while_streaming(tmp_path):
    episodes = _episodes(n=2)
    w = MigaDatasetWriter("test/enc", tmp_path / "ds", fps=10, image_size=IMAGE_SIZE, env_state_dim=7)
    for n, (header, frames) in enumerate(episodes):
        w.begin_episode(platform=CELL.platform, instance=CELL.gripper, task=header.instruction)
        for fr in frames:
            w.add_frame(
                state=fr.state,
                action=fr.action,
                substep=fr.substep,
                images=fr.images,
                depth=fr.depth,
                environment_state=fr.environment_state,
            )
        if n == 0:
            w.abort_episode()  # e.g. a failed attempt that is retried
        else:
            w.end_episode(success=True)
    root = w.commit()
    assert validate_dataset(root) == []
    assert sorted(p.name for p in root.iterdir()) == ["data", "meta", "videos"]
    assert json.loads((root / "meta" / "info.json").read_text())["total_frames"] == len(episodes[1][1])


def test_codec_choice():
    assert resolve_vcodec(None) == "h264" and resolve_vcodec("av1") == "libsvtav1"
    assert resolve_vcodec(None, 47) == "libsvtav1"  # libx264 needs even sizes
    with pytest.raises(MigaFormatError, match="even image sizes"):
        resolve_vcodec("h264", (48, 47))
    assert default_rgb_encoder().preset == "ultrafast"
    assert default_rgb_encoder("libsvtav1").vcodec == "libsvtav1"
    assert "pools=none" in default_depth_encoder(encoder_threads=1).extra_options["x265-params"]


def test_skip_noop_image_embedding_is_exact():
    """Skipping LeRobot's ``embed_images`` changes nothing where there is no image to embed, and
    it still runs where there is."""
    import datasets
    from lerobot.datasets.io_utils import embed_images

    plain = datasets.Dataset.from_dict(
        {"a": [[1.0, 2.0], [3.0, 4.0]], "b": [1, 2]},
        features=datasets.Features(
            {"a": datasets.List(datasets.Value("float32")), "b": datasets.Value("int64")}
        ),
    )
    with _skip_noop_image_embedding():
        from lerobot.datasets import dataset_writer

        assert dataset_writer.embed_images(plain) is plain
    assert embed_images(plain).with_format("arrow")[:].equals(plain.with_format("arrow")[:])
    from lerobot.datasets import dataset_writer

    assert dataset_writer.embed_images is embed_images  # restored


def test_images_in_parquet_still_embedded(tmp_path):
    """``use_videos=False``: images go into the parquet files (LeRobot's embedding still runs)."""
    from lerobot.datasets import LeRobotDataset

    episodes = _episodes(n=1, length=6)
    root = _write(tmp_path / "ds", episodes, use_videos=False, cameras=("front",), depth_cameras=())
    assert not (root / "videos").exists()
    ds = LeRobotDataset("test/enc", root=root)
    for i, fr in enumerate(episodes[0][1]):
        got = (ds[i][rgb_key("front")].numpy().transpose(1, 2, 0) * 255).round()
        np.testing.assert_array_equal(got, fr.images["front"])


def test_generate_flags(tmp_path):
    """``--vcodec`` / ``--streaming_encoding`` reach the datasets and the plan."""
    from miga_dataset.generate import GenerationPlan
    from miga_dataset.scripts.generate import main as generate_main

    a = GenerationPlan(repo_id="x", tasks=["t"], platforms=["p"], grippers=["g"])
    b = GenerationPlan(repo_id="x", tasks=["t"], platforms=["p"], grippers=["g"], streaming_encoding=False)
    assert a.vcodec == "h264" and a.streaming_encoding and a.digest() != b.digest()
    root = tmp_path / "gen"
    args = [
        "--repo_id",
        "test/flags",
        "--root",
        str(root),
        "--source",
        "synthetic",
        "--tasks",
        "[SyntheticLift]",
    ]
    args += ["--episodes_per_cell", "2", "--image_size", str(IMAGE_SIZE), "--num_workers", "0"]
    assert generate_main([*args, "--vcodec", "libsvtav1", "--streaming_encoding", "false"]) == 0
    assert validate_dataset(root) == []
    info = json.loads((root / "meta" / "info.json").read_text())
    assert info["features"][rgb_key("front")]["info"]["video.codec"] == "av1"
