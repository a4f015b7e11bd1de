"""GVLA's fast paths keep their results, and a gvla run decodes only the streams the policy reads.

* Video streams: a LeRobotDataset with RGB and depth videos, the policy made the way
  ``lerobot-train`` makes it (``make_policy`` on ``dataset.meta``), samples read through LeRobot's
  own ``DatasetReader`` / ``DataLoader``; LeRobot's ``decode_video_frames`` is counted per stream.
* Model: the fused / dense MoA and the load-balance frequencies equal their plain definitions.
"""

from __future__ import annotations

import pickle
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
import torch
from gvla_helpers import tiny_kwargs
from lerobot.datasets import LeRobotDataset, LeRobotDatasetMetadata, dataset_reader
from lerobot.datasets.factory import resolve_delta_timestamps
from lerobot.policies.factory import make_policy, make_pre_post_processors

from lerobot_gvla import dataset_streams, frame_cache
from lerobot_gvla.configuration_gvla import GVLAConfig
from miga_taxonomy import GRIPPER_KEYS, GRIPPER_LEVELS, default_taxonomy, vocabulary_feature

IMG = 32
RGB = ["observation.images.front", "observation.images.wrist"]
DEPTH = ["observation.images.front_depth", "observation.images.wrist_depth"]
SIDE = "observation.images.side"  # an RGB camera a policy may leave out of its inputs
GRIPPERS = [("franka_panda", "franka_hand"), ("ur10", "ur10_suction_cup")]


def _video(channels: int, depth: bool = False) -> dict:
    ft = {"dtype": "video", "shape": (IMG, IMG, channels), "names": ["height", "width", "channels"]}
    if depth:
        ft["info"] = {"is_depth_map": True}
    return ft


def _make_video_dataset(root: Path, side_camera: bool = False) -> LeRobotDataset:
    """Two short episodes: RGB front / wrist videos, their depth videos, gripper ids with vocabularies."""
    tax = default_taxonomy()
    vocab = tax.vocabulary()
    feats = {key: _video(3) for key in RGB + ([SIDE] if side_camera else [])}
    feats.update({key: _video(1, depth=True) for key in DEPTH})
    feats["observation.state"] = {"dtype": "float32", "shape": (8,), "names": None}
    feats["action"] = {"dtype": "float32", "shape": (7,), "names": None}
    for level in GRIPPER_LEVELS:
        feats[GRIPPER_KEYS[level]] = vocabulary_feature(vocab[level])
    ds = LeRobotDataset.create("test/streams", fps=10, features=feats, root=root, use_videos=True)
    rng = np.random.default_rng(0)
    for platform, instance in GRIPPERS:
        for _ in range(6):
            frame = {key: rng.integers(0, 255, (IMG, IMG, 3), dtype=np.uint8) for key in feats if key in RGB}
            if side_camera:
                frame[SIDE] = rng.integers(0, 255, (IMG, IMG, 3), dtype=np.uint8)
            frame.update({key: rng.uniform(0.2, 2.0, (IMG, IMG, 1)).astype(np.float32) for key in DEPTH})
            ids = {"platform": platform, "type": tax.type_of(instance), "instance": instance}
            frame.update({GRIPPER_KEYS[lv]: np.array([vocab[lv].index(ids[lv])]) for lv in GRIPPER_LEVELS})
            frame["observation.state"] = rng.normal(size=8).astype(np.float32)
            frame["action"] = rng.normal(size=7).astype(np.float32)
            frame["task"] = "pick up the red cube"
            ds.add_frame(frame)
        ds.save_episode()
    ds.finalize()
    return LeRobotDataset("test/streams", root=root)


@pytest.fixture(scope="module")
def video_root(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("streams") / "ds"
    _make_video_dataset(root)
    return root


@pytest.fixture
def decoded(monkeypatch) -> Counter:
    """Counts LeRobot's decode_video_frames calls per stream, through the real decoder."""
    calls: Counter = Counter()
    real = dataset_reader.decode_video_frames

    def counting(video_path, *args, **kwargs):
        parts = Path(video_path).parts
        calls[parts[parts.index("videos") + 1]] += 1
        return real(video_path, *args, **kwargs)

    monkeypatch.setattr(dataset_reader, "decode_video_frames", counting)
    return calls


def _config(**overrides) -> GVLAConfig:
    return GVLAConfig(**tiny_kwargs(chunk_size=2, n_action_steps=2, **overrides))


def _dataset(root: Path, **kwargs) -> LeRobotDataset:
    """What lerobot-train's make_dataset builds: the policy's action chunk, uint8 frames."""
    meta = LeRobotDatasetMetadata("test/streams", root=root)
    delta = resolve_delta_timestamps(_config(), meta)
    return LeRobotDataset("test/streams", root=root, return_uint8=True, delta_timestamps=delta, **kwargs)


def _gvla(ds: LeRobotDataset, **overrides):
    torch.manual_seed(0)
    return make_policy(_config(**overrides), ds_meta=ds.meta)


def _first_batch(ds: LeRobotDataset, **loader_kwargs) -> dict:
    loader = torch.utils.data.DataLoader(ds, batch_size=4, shuffle=False, **loader_kwargs)
    return next(iter(loader))


def test_gvla_run_decodes_no_depth_and_batches_feed_the_policy(video_root, decoded):
    ds = _dataset(video_root)
    policy = _gvla(ds)
    assert set(policy.config.image_features) == set(RGB)
    assert dataset_streams.decoded_streams(ds.meta).skipped == tuple(DEPTH)
    batch = _first_batch(ds)
    assert decoded.keys() == set(RGB), decoded  # the depth decoder was never called
    assert all(decoded[key] == 4 for key in RGB), decoded
    assert not set(DEPTH) & set(batch)
    # everything the policy needs is there: the processed batch trains
    for key in RGB:
        batch[key] = batch[key].float() / 255.0  # as lerobot-train does for uint8 cameras
    pre, _ = make_pre_post_processors(policy.config, dataset_stats=ds.meta.stats)
    loss, parts = policy.forward(pre(batch))
    assert torch.isfinite(loss) and parts["loss_gripper"] > 0
    loss.backward()


def test_decode_unused_streams_true_decodes_every_stream(video_root, decoded):
    ds = _dataset(video_root)
    _gvla(ds, decode_unused_streams=True)
    assert dataset_streams.decoded_streams(ds.meta) is None
    batch = _first_batch(ds)
    assert decoded.keys() == set(RGB + DEPTH) and all(v == 4 for v in decoded.values()), decoded
    assert batch[DEPTH[0]].shape == (4, 1, IMG, IMG)


def test_datasets_without_a_gvla_policy_are_untouched(video_root, decoded):
    ds = _dataset(video_root)  # no GVLA policy built on this metadata (another policy, another tool)
    batch = _first_batch(ds)
    assert decoded.keys() == set(RGB + DEPTH), decoded
    assert set(RGB + DEPTH) <= set(batch)
    # and the selection can be lifted again
    dataset_streams.skip_unused_streams(ds.meta, RGB)
    dataset_streams.decode_all_streams(ds.meta)
    decoded.clear()
    _first_batch(ds)
    assert decoded.keys() == set(RGB + DEPTH), decoded


def test_selection_reaches_spawned_loader_workers(video_root):
    """lerobot-train's workers are spawned: they unpickle the dataset and must skip depth too."""
    ds = _dataset(video_root)
    _gvla(ds)
    restored = pickle.loads(pickle.dumps(ds.meta))
    assert dataset_streams.decoded_streams(restored).skipped == tuple(DEPTH)
    assert isinstance(restored.gvla_frame_cache_bytes, frame_cache.FrameCacheBudget)  # the default budget
    batch = _first_batch(ds, num_workers=1, multiprocessing_context="spawn")
    assert set(RGB) <= set(batch) and not set(DEPTH) & set(batch)
    assert torch.equal(batch[RGB[0]][0], ds[0][RGB[0]])  # the worker's (cached) frames are the decoded ones


def test_unused_rgb_camera_is_skipped_unless_transforms_need_it(tmp_path, decoded):
    root = tmp_path / "ds"
    _make_video_dataset(root, side_camera=True)
    ds = _dataset(root)
    dataset_streams.skip_unused_streams(ds.meta, RGB)  # a policy that reads front and wrist only
    _first_batch(ds)
    assert decoded.keys() == set(RGB), decoded
    # LeRobot's image-transform loop reads every RGB camera of a sample: then the side camera is decoded
    from lerobot.transforms import ImageTransforms, ImageTransformsConfig

    with_transforms = _dataset(root, image_transforms=ImageTransforms(ImageTransformsConfig(enable=True)))
    dataset_streams.skip_unused_streams(with_transforms.meta, RGB)
    decoded.clear()
    batch = _first_batch(with_transforms)
    assert decoded.keys() == set(RGB) | {SIDE}, decoded
    assert SIDE in batch and not set(DEPTH) & set(batch)


def test_rgb_cameras_are_kept_when_the_policy_names_cameras_the_dataset_lacks(video_root):
    """A renamed camera (rename_map) may be fed from any RGB stream: only depth is skipped then."""
    meta = _dataset(video_root).meta
    assert dataset_streams.streams_to_skip(meta, ["observation.images.top"]) == (DEPTH, [])
    assert dataset_streams.streams_to_skip(meta, [RGB[0]]) == (DEPTH, [RGB[1]])
    # the policy's own empty cameras are not dataset streams
    assert dataset_streams.streams_to_skip(meta, [*RGB, "observation.images.empty_camera_0"]) == (DEPTH, [])


def test_seam_in_lerobots_reader_is_intact():
    """Fails when a LeRobot upgrade changes the DatasetReader methods the selection wraps."""
    dataset_streams.check_lerobot_seam()
    from lerobot.datasets.dataset_reader import DatasetReader

    assert DatasetReader._get_query_timestamps.__wrapped__ is dataset_streams._original_query_timestamps


def test_stream_selection_refuses_a_reader_that_no_longer_calls_the_wrapped_methods(monkeypatch):
    from lerobot.datasets.dataset_reader import DatasetReader

    def get_item(self, idx):  # a future reader that decodes without asking for query timestamps
        return self._query_videos({}, 0)

    monkeypatch.setattr(DatasetReader, "get_item", get_item)
    with pytest.raises(dataset_streams.StreamSelectionError) as err:
        dataset_streams.check_lerobot_seam()
    message = str(err.value)
    assert "no longer calls _get_query_timestamps(...)" in message and "_query_videos" in message, message


def test_missing_calls_reads_the_source_and_reports_an_unreadable_one_as_missing():
    from lerobot_gvla.lerobot_seams import missing_calls

    def reader(self):
        return self._query_videos({}, 0)

    assert missing_calls(reader, ("self._query_videos(", "self._query_hf_dataset(")) == [
        "self._query_hf_dataset("
    ]
    assert missing_calls(len, ("len(",)) == ["len("]  # a builtin has no Python source


# --------------------------------------------------------------------------------------------------
# Decoded-frame cache
# --------------------------------------------------------------------------------------------------
def _all_items(ds: LeRobotDataset) -> list[dict]:
    return [ds[i] for i in range(len(ds))]


def test_frame_cache_decodes_each_frame_once_and_returns_the_decoded_frames(video_root, decoded):
    reference = _dataset(video_root)
    _gvla(reference, decoded_frame_cache_mb=0)  # decode at every visit, as LeRobot does
    expected = _all_items(reference)
    assert frame_cache.cache_of(reference.reader) is None
    decoded.clear()

    ds = _dataset(video_root)
    _gvla(ds)  # the default budget
    first = _all_items(ds)
    assert dict(decoded) == {key: len(ds) for key in RGB}, decoded
    second = _all_items(ds)
    assert dict(decoded) == {key: len(ds) for key in RGB}, decoded  # the second epoch decoded nothing
    cache = frame_cache.cache_of(ds.reader)
    frames = [key for key in cache.entries if key[0] != "rows"]
    rows = [key for key in cache.entries if key[0] == "rows"]  # the action chunk of each sample
    assert len(frames) == len(ds) * len(RGB) and len(rows) == len(ds)
    assert cache.hits == cache.misses == len(cache.entries)
    for want, a, b in zip(expected, first, second, strict=True):
        assert a.keys() == b.keys() == want.keys()
        for key, value in want.items():
            if isinstance(value, torch.Tensor):
                assert a[key].dtype == b[key].dtype == value.dtype, key
                assert torch.equal(a[key], value) and torch.equal(b[key], value), key
            else:
                assert a[key] == b[key] == value, key
        assert a[RGB[0]].dtype == torch.uint8  # lerobot-train's frames
    # a hit is the caller's own tensor: changing it in place (a transform) leaves the cache alone
    second[0][RGB[0]].zero_()
    assert torch.equal(ds[0][RGB[0]], expected[0][RGB[0]])


def test_frame_cache_keeps_float_frames_as_uint8_bit_for_bit(video_root):
    meta = LeRobotDatasetMetadata("test/streams", root=video_root)
    floats = LeRobotDataset(
        "test/streams", root=video_root, delta_timestamps=resolve_delta_timestamps(_config(), meta)
    )
    expected = _all_items(floats)
    frame_cache.set_budget(floats.meta, 16)
    dataset_streams.skip_unused_streams(floats.meta, RGB)
    _all_items(floats)
    cache = frame_cache.cache_of(floats.reader)
    frames = [stored for key, (stored, _) in cache.entries.items() if key[0] != "rows"]
    assert len(frames) == len(floats) * len(RGB)
    assert all(f.dtype == torch.uint8 and f.numel() == 3 * IMG * IMG for f in frames)  # one byte a value
    for want, got in zip(expected, _all_items(floats), strict=True):
        for key in RGB:
            assert got[key].dtype == torch.float32 and torch.equal(got[key], want[key])


def test_frame_cache_stops_adding_at_its_budget():
    cache = frame_cache.FrameCache(budget_bytes=10)
    cache.put((0, "a", (0.0,)), torch.zeros(6, dtype=torch.uint8))
    cache.put((0, "b", (0.0,)), torch.zeros(6, dtype=torch.uint8))  # would pass the budget: not kept
    assert cache.nbytes == 6 and cache.get((0, "b", (0.0,))) is None
    assert torch.equal(cache.get((0, "a", (0.0,))), torch.zeros(6, dtype=torch.uint8))
    # a float tensor that is not a uint8 image is kept as it is, exactly
    odd = torch.tensor([0.123456789, 2.5])
    big = frame_cache.FrameCache(budget_bytes=1 << 10)
    big.put(("x",), odd)
    assert torch.equal(big.get(("x",)), odd) and big.nbytes == odd.numel() * 4


def test_frame_cache_budget_reaches_spawned_workers_without_frames(video_root):
    ds = _dataset(video_root)
    _gvla(ds, decoded_frame_cache_mb=3)
    assert pickle.loads(pickle.dumps(ds.meta)).gvla_frame_cache_bytes == frame_cache.FrameCacheBudget(3 << 20)
    size_cold = len(pickle.dumps(ds))
    _all_items(ds)
    assert frame_cache.cache_of(ds.reader).nbytes > 0
    assert len(pickle.dumps(ds)) == size_cold  # a worker gets the budget, never the main process's frames
    # (a spawned worker reading through the budget: test_selection_reaches_spawned_loader_workers,
    # whose policy has the default budget)


def test_frame_cache_budget_is_validated_and_zero_turns_it_off(video_root, decoded):
    with pytest.raises(ValueError, match="decoded_frame_cache_mb=-1"):
        _config(decoded_frame_cache_mb=-1)
    ds = _dataset(video_root)
    _gvla(ds, decoded_frame_cache_mb=0)
    _all_items(ds)
    _all_items(ds)
    assert dict(decoded) == {key: 2 * len(ds) for key in RGB}, decoded
    assert not hasattr(ds.meta, frame_cache.BUDGET_ATTR)


def test_frame_cache_seam_in_lerobots_reader_is_intact():
    from lerobot.datasets.dataset_reader import DatasetReader

    assert DatasetReader._query_videos is frame_cache._cached_query_videos
    assert DatasetReader._query_videos.__wrapped__ is frame_cache._original_query_videos
    assert DatasetReader._query_hf_dataset.__wrapped__ is frame_cache._original_query_rows
    frame_cache.check_lerobot_seam()


def test_frame_cache_refuses_a_reader_that_no_longer_calls_the_wrapped_methods(monkeypatch, video_root):
    from lerobot.datasets.dataset_reader import DatasetReader

    def get_item(self, idx):  # a future reader that decodes some other way
        return {}

    monkeypatch.setattr(DatasetReader, "get_item", get_item)
    with pytest.raises(RuntimeError, match="decoded_frame_cache_mb=0"):
        frame_cache.budget_for(_config(), _dataset(video_root).meta)
    frame_cache.budget_for(_config(decoded_frame_cache_mb=0), _dataset(video_root).meta)  # off: no check


# --------------------------------------------------------------------------------------------------
# Model fast paths
# --------------------------------------------------------------------------------------------------
def _dual_moa(seed: int = 0):
    from lerobot_gvla.moa import DualMoA

    torch.manual_seed(seed)
    moa = DualMoA(
        dim=12,
        key_dim=8,
        num_platforms=3,
        num_types=4,
        platform_pool_size=4,
        gripper_pool_size=3,
        top_k=2,
        bottleneck=5,
        router_hidden_dim=16,
    )
    with torch.no_grad():
        for p in moa.parameters():
            p.normal_()
    return moa


def test_fused_adapters_have_the_reference_gradients():
    """prepare() gathers rows with index_select: values and every gradient match AdapterPools.forward."""
    moa = _dual_moa()
    keys = (torch.randn(6, 8, requires_grad=True), torch.randn(6, 8, requires_grad=True))
    platform, gtype = torch.tensor([0, 2, 1, 2, 0, 0]), torch.tensor([1, 0, 3, 1, 1, 2])
    x = torch.randn(6, 5, 12, requires_grad=True)
    grads = []
    for path in ("fused", "reference"):
        moa.zero_grad()
        x.grad = None
        for k in keys:
            k.grad = None
        routes = moa.route(*keys, platform, gtype)
        y = moa.prepare(routes)(x) if path == "fused" else moa.delta(x, routes)
        (y * torch.linspace(-1, 1, 12)).sum().backward()
        grads.append(
            [x.grad.clone(), *(k.grad.clone() for k in keys)] + [p.grad.clone() for p in moa.parameters()]
        )
    for fused, reference in zip(*grads, strict=True):
        assert torch.allclose(fused, reference, atol=1e-4, rtol=1e-4)
    # the gates reach the routers through the fused path too
    assert grads[0][1].abs().sum() > 0 and grads[0][2].abs().sum() > 0


def _reference_eq10(routing, num_pools: int) -> torch.Tensor:
    """Var of the activation frequencies of the pools present, straight-through, one pool at a time."""
    size = routing.gates.shape[1]
    top_k = routing.indices.shape[1]
    total = torch.zeros(())
    for pool in routing.pool.unique().tolist():
        rows = routing.pool == pool
        hard = torch.zeros(size).index_add(0, routing.indices[rows].flatten(), torch.ones(rows.sum() * top_k))
        hard = hard / rows.sum()
        soft = routing.probs[rows].mean(dim=0) * top_k
        total = total + (hard + soft - soft.detach()).var(unbiased=False)
    return total / num_pools


def test_load_balance_loss_over_all_pools_equals_eq10_of_the_pools_present():
    """The one-hot formulation (no host sync) gives eq. 10's value exactly and its gradient."""
    from lerobot_gvla.moa import activation_frequency, load_balance_loss

    moa = _dual_moa(1)
    keys = (torch.randn(7, 8), torch.randn(7, 8))
    platform, gtype = (
        torch.tensor([0, 0, 2, 2, 2, 0, 0]),
        torch.tensor([3, 3, 1, 3, 1, 1, 3]),
    )  # pools 1, 3 absent
    routes = moa.route(*keys, platform, gtype)
    value = load_balance_loss([routes], {"platform": 3, "gripper": 4})
    expected = _reference_eq10(routes["platform"], 3) + _reference_eq10(routes["gripper"], 4)
    assert value.item() == pytest.approx(expected.item(), abs=1e-7)
    grads = torch.autograd.grad(value, list(moa.parameters()), allow_unused=True, retain_graph=True)
    ref = torch.autograd.grad(expected, list(moa.parameters()), allow_unused=True)
    used = [(g, r) for g, r in zip(grads, ref, strict=True) if r is not None]
    assert used and all(torch.allclose(g, r, atol=1e-6) for g, r in used)
    present, alpha = activation_frequency(routes["gripper"], 4)
    assert present.tolist() == [1, 3] and torch.allclose(alpha.sum(dim=1), torch.full((2,), 2.0))
