"""Faithful adaptation: an adapted gripper starts from trained rows only, and ``init_from`` keeps the
source checkpoint's normalizer statistics (unless ``renormalize``)."""

from __future__ import annotations

import json
import logging
from pathlib import Path

import numpy as np
import pytest
import torch
from gvla_helpers import make_config, make_dataset
from lerobot.processor import NormalizerProcessorStep, UnnormalizerProcessorStep
from lerobot.utils.constants import ACTION, OBS_STATE

from lerobot_gvla.modeling_gvla import GVLAPolicy
from lerobot_gvla.processor_gvla import make_gvla_pre_post_processors, sanitize_stats
from lerobot_gvla.vocabulary import GripperVocabularyError, adaptation_sources

# two parallel-jaw instances with data (franka_hand, so101_jaw), two without (koch_jaw, openarm_gripper);
# robotiq_2f85, the fifth, is the one adapted
PARALLEL_TRAINED = [("franka_panda", "franka_hand"), ("so101", "so101_jaw"), ("ur10", "ur10_suction_cup")]
PARALLEL_UNTRAINED = ["koch_jaw", "openarm_gripper"]


def _trained_base(root: Path, grippers, with_processors: bool = True) -> GVLAPolicy:
    """A checkpoint at ``root / 'base'`` built on a dataset of ``grippers`` (its ``trained_grippers``),
    with distinct instance prompt rows (and its saved processors, normalizing with that dataset)."""
    from lerobot.datasets import LeRobotDataset

    make_dataset(root / "ds", grippers=grippers, episodes=len(grippers))
    ds = LeRobotDataset("test/miga_tiny", root=root / "ds")
    torch.manual_seed(0)
    base = GVLAPolicy(make_config(), dataset_meta=ds.meta)
    with torch.no_grad():  # rows that differ, so that a mean of other rows is told apart
        base.gripper_conditioner.instance_prompts.normal_()
    base.save_pretrained(root / "base")
    if with_processors:
        pre, post = make_gvla_pre_post_processors(
            base.config, dataset_stats=ds.meta.stats, dataset_meta=ds.meta
        )
        pre.save_pretrained(root / "base")
        post.save_pretrained(root / "base")
    return base


@pytest.fixture(scope="module")
def parallel_base(tmp_path_factory) -> tuple[Path, GVLAPolicy]:
    root = tmp_path_factory.mktemp("parallel_base")
    return root / "base", _trained_base(root, PARALLEL_TRAINED)


def _rows(policy: GVLAPolicy, names: list[str]) -> list[int]:
    vocab = policy.config.gripper_vocabulary["instance"]
    return [vocab.index(n) for n in names]


# --------------------------------------------------------------------------------------------------
# Adaptation sources: trained rows only
# --------------------------------------------------------------------------------------------------
def test_adaptation_sources_are_the_trained_rows_of_the_type():
    cfg = make_config(adapt_instances=["robotiq_2f85"])
    cfg.resolve_vocabulary()
    names = cfg.gripper_vocabulary["instance"]
    trained = [
        {"platform": p, "type": cfg.gripper_instance_types[i], "instance": i} for p, i in PARALLEL_TRAINED
    ]
    sources = adaptation_sources(cfg, len(names), trained_grippers=trained, source="ckpt")
    assert sources == {names.index("robotiq_2f85"): [names.index("franka_hand"), names.index("so101_jaw")]}


def test_adapted_instance_starts_from_trained_same_type_rows_only(parallel_base, caplog):
    folder, base = parallel_base
    assert {g["instance"] for g in base.config.trained_grippers} == {i for _, i in PARALLEL_TRAINED}
    caplog.set_level(logging.INFO, logger="lerobot_gvla")
    torch.manual_seed(1)
    adapted = GVLAPolicy(make_config(init_from=str(folder), adapt_instances=["robotiq_2f85"]))
    old = base.gripper_conditioner.instance_prompts.detach()
    table = adapted.gripper_conditioner.instance_prompts.detach()
    (row,) = _rows(adapted, ["robotiq_2f85"])
    trained = _rows(base, ["franka_hand", "so101_jaw"])
    assert torch.allclose(table[row], old[trained].mean(dim=0))
    # today's rule averaged the two untrained (random) rows in as well
    every = _rows(base, ["franka_hand", "so101_jaw", *PARALLEL_UNTRAINED])
    assert not torch.allclose(table[row], old[every].mean(dim=0))
    assert (
        f"GVLA: adapted gripper instance 'robotiq_2f85' (parallel_jaw) starts from the mean of the trained "
        f"parallel_jaw instance rows ['franka_hand', 'so101_jaw'] of checkpoint {folder}; untrained rows left "
        "out: ['koch_jaw', 'openarm_gripper']"
    ) in caplog.messages


def test_no_trained_row_of_the_type_falls_back_to_every_trained_row_with_a_warning(tmp_path, caplog):
    base = _trained_base(
        tmp_path, [("ur10", "ur10_suction_cup"), ("ur5", "robotiq_3f")], with_processors=False
    )
    caplog.set_level(logging.INFO, logger="lerobot_gvla")
    folder = tmp_path / "base"
    adapted = GVLAPolicy(make_config(init_from=str(folder), adapt_instances=["robotiq_2f85"]))
    (row,) = _rows(adapted, ["robotiq_2f85"])
    sources = _rows(base, ["robotiq_3f", "ur10_suction_cup"])
    old = base.gripper_conditioner.instance_prompts.detach()
    assert torch.allclose(
        adapted.gripper_conditioner.instance_prompts.detach()[row], old[sources].mean(dim=0)
    )
    warnings = [r.getMessage() for r in caplog.records if r.levelno == logging.WARNING]
    assert (
        f"GVLA: adapted gripper instance 'robotiq_2f85': checkpoint {folder} trained no other 'parallel_jaw' "
        "instance (its parallel_jaw rows ['franka_hand', 'so101_jaw', 'koch_jaw', 'openarm_gripper'] are "
        "untrained); its prompt starts from the mean of every trained instance row, of any type: "
        "['robotiq_3f', 'ur10_suction_cup']"
    ) in warnings


def test_adaptation_with_no_trained_row_left_is_refused_in_one_line(tmp_path):
    _trained_base(tmp_path, [("franka_panda", "franka_hand")], with_processors=False)
    folder = tmp_path / "base"
    with pytest.raises(GripperVocabularyError) as err:
        GVLAPolicy(make_config(init_from=str(folder), adapt_instances=["franka_hand"]))
    message = str(err.value)
    assert "\n" not in message
    assert message.startswith(
        f"adapt_instances: no trained gripper instance to initialise 'franka_hand' (parallel_jaw) from: "
        f"checkpoint {folder} trained on the instances ['franka_hand'] (its trained_grippers; franka_hand "
        "adapted in this run too), and the rows of its other instances (robotiq_2f85, robotiq_3f,"
    ), message


# --------------------------------------------------------------------------------------------------
# init_from keeps the source's normalizer statistics
# --------------------------------------------------------------------------------------------------
def _rescaled_dataset(root: Path):
    """An adaptation dataset whose state / action statistics (S2) are far from the source's (S1)."""
    from lerobot.datasets import LeRobotDataset

    make_dataset(root, grippers=[("franka_panda", "robotiq_2f85")], episodes=2, repo_id="test/miga_adapt")
    stats_file = root / "meta" / "stats.json"
    stats = json.loads(stats_file.read_text())
    for key in (OBS_STATE, ACTION):
        for name, values in stats[key].items():
            if name == "count":
                continue
            values = np.asarray(values, dtype=np.float64)
            stats[key][name] = (values * 50.0 if name == "std" else values * 50.0 + 100.0).tolist()
    stats_file.write_text(json.dumps(stats))
    return LeRobotDataset("test/miga_adapt", root=root)


def _new_run_processors(source: Path, ds, **overrides):
    """What lerobot-train builds for ``--policy.type=gvla --policy.init_from=<source>``: the policy
    (from the dataset's metadata), then the processors from the config and the dataset's stats."""
    from lerobot.policies.factory import make_policy, make_pre_post_processors

    from lerobot_gvla.configuration_gvla import GVLAConfig

    cfg = GVLAConfig(init_from=str(source), adapt_instances=["robotiq_2f85"], device="cpu", **overrides)
    make_policy(cfg=cfg, ds_meta=ds.meta)
    return make_pre_post_processors(policy_cfg=cfg, pretrained_path=None, dataset_stats=ds.meta.stats)


def _step_stats(pipeline, kind) -> dict:
    (step,) = [s for s in pipeline.steps if isinstance(s, kind)]
    return step._tensor_stats


def _as_tensor_stats(stats: dict, key: str) -> dict[str, torch.Tensor]:
    return {k: torch.as_tensor(np.asarray(v), dtype=torch.float32) for k, v in stats[key].items()}


@pytest.mark.parametrize("renormalize", [False, True], ids=["kept", "renormalized"])
def test_init_from_normalises_with_the_source_stats_unless_renormalize(
    parallel_base, tmp_path, renormalize, caplog
):
    folder, _ = parallel_base
    ds = _rescaled_dataset(tmp_path / "adapt")
    from lerobot.policies.factory import make_pre_post_processors

    source_pre, source_post = make_pre_post_processors(
        GVLAPolicy.from_pretrained(folder).config, pretrained_path=str(folder)
    )
    s1 = {k: _step_stats(source_pre, NormalizerProcessorStep)[k] for k in (OBS_STATE, ACTION)}
    s2 = sanitize_stats(ds.meta.stats, keys={OBS_STATE, ACTION})
    caplog.set_level(logging.INFO, logger="lerobot_gvla")
    # the default (renormalize=false) is what an init_from run gets without the flag
    pre, post = _new_run_processors(folder, ds, **({"renormalize": True} if renormalize else {}))
    expected = {k: _as_tensor_stats(s2, k) for k in (OBS_STATE, ACTION)} if renormalize else s1
    for pipeline, kind, keys in (
        (pre, NormalizerProcessorStep, (OBS_STATE, ACTION)),
        (post, UnnormalizerProcessorStep, (ACTION,)),
    ):
        got = _step_stats(pipeline, kind)
        for key in keys:
            for stat in ("q01", "q99", "mean", "std"):
                assert torch.allclose(got[key][stat], expected[key][stat]), (kind.__name__, key, stat)
    # the two scales are far apart: normalising with S2 instead of S1 is not a rounding difference
    assert not torch.allclose(s1[OBS_STATE]["q99"], _as_tensor_stats(s2, OBS_STATE)["q99"], atol=10.0)
    # the new run's postprocessor maps the model's output back to the source's action scale
    out = torch.zeros(1, 7)
    assert torch.allclose(post(out.clone()), source_post(out.clone())) is not renormalize
    if renormalize:
        line = f"GVLA: init_from={folder}, renormalize=true: the normalizer takes this dataset's statistics"
        assert line in caplog.messages
    else:
        assert (
            f"GVLA: init_from={folder}: the normalizer keeps the source checkpoint's statistics "
            "(policy_preprocessor_step_4_normalizer_processor.safetensors, "
            "policy_postprocessor_step_0_unnormalizer_processor.safetensors) for ['action', "
            "'observation.images.front', 'observation.images.wrist', 'observation.state']; this dataset's for "
            "none (--policy.renormalize=true takes every one from this dataset)"
        ) in caplog.messages


def test_init_from_keeps_the_dataset_stats_of_a_feature_in_another_shape(parallel_base, caplog):
    from lerobot_gvla.processor_gvla import init_from_stats

    folder, _ = parallel_base
    cfg = make_config(init_from=str(folder))
    stats = {OBS_STATE: {"mean": np.zeros(6), "std": np.ones(6), "q01": -np.ones(6), "q99": np.ones(6)}}
    caplog.set_level(logging.INFO, logger="lerobot_gvla")
    out = init_from_stats(cfg, stats, None)
    assert out[OBS_STATE] is stats[OBS_STATE]  # this dataset's: the source's are 8-D
    assert np.shape(out[ACTION]["q01"]) == (7,)  # the source's, the dataset handed none
    assert (
        f"GVLA: init_from={folder}: observation.state has mean of shape (8,) in the source checkpoint but (6,) "
        "in this dataset, so it is normalised with this dataset's statistics"
    ) in caplog.messages


def test_init_from_a_checkpoint_saved_without_processors_warns_and_uses_the_dataset_stats(tmp_path, caplog):
    from lerobot_gvla.processor_gvla import init_from_stats

    _trained_base(tmp_path, PARALLEL_TRAINED, with_processors=False)
    folder = tmp_path / "base"
    cfg = make_config(init_from=str(folder))
    stats = {OBS_STATE: {"mean": np.zeros(8), "std": np.ones(8)}}
    caplog.set_level(logging.INFO, logger="lerobot_gvla")
    assert init_from_stats(cfg, stats, None) is stats
    assert (
        f"GVLA: init_from={folder} has no saved normalizer statistics (no policy_preprocessor.json / "
        "policy_postprocessor.json), so this run normalises with its dataset's statistics, a scale the "
        "source's weights were not trained on; pass --policy.renormalize=true to say that is meant"
    ) in caplog.messages
