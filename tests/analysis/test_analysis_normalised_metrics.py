"""The normalised metrics on constructed inputs: PE / CAPD in the normaliser's space, S_type over spread.

Raw PE and CAPD let the +-1 gripper command outweigh metres and radians, and raw S_type grows with
a layer's activation scale; each test here pins the normalised figure to a hand-computed value or
an invariance the raw one lacks.
"""

from __future__ import annotations

import numpy as np
import pytest
import torch

from lerobot_gvla.analysis import metrics
from lerobot_gvla.analysis.normalization import ActionNormalizer
from lerobot_gvla.analysis.runner import pe_summary

# --- normalised PE / CAPD ------------------------------------------------------------------------------


def test_normalised_pe_mean_std_equals_the_hand_computed_value():
    norm = ActionNormalizer.from_stats("MEAN_STD", {"mean": [0.0, 0.5, 0.0], "std": [0.01, 0.02, 1.0]})
    gt = np.array([[[0.0, 0.5, -1.0], [0.01, 0.5, -1.0]]])
    pred = np.array([[[0.01, 0.52, 1.0], [0.01, 0.46, -1.0]]])
    # |error| / std per step: [1, 1, 2] and [0, 2, 0] -> (4/3 + 2/3) / 2 = 1.0; raw: (2.03 + 0.04) / 6
    assert np.allclose(norm(gt[0, 0]), [0.0, 0.0, -1.0])
    assert metrics.prediction_error(norm(pred), norm(gt))[0] == pytest.approx(1.0, rel=1e-6)
    assert metrics.prediction_error(pred, gt)[0] == pytest.approx(2.07 / 6)
    per_dim = metrics.prediction_error_per_dim(norm(pred), norm(gt))
    assert np.allclose(per_dim, [[0.5, 1.5, 1.0]], rtol=1e-6)
    # a tensor gives the same (the runner passes the postprocessor's output)
    assert np.allclose(norm(torch.tensor(pred)), norm(pred))
    with pytest.raises(ValueError, match="statistics have 3"):
        norm(np.zeros((1, 2, 4)))


def test_normalised_pe_min_max_and_quantiles_equal_the_hand_computed_value():
    minmax = ActionNormalizer.from_stats("MIN_MAX", {"min": [-1.0, 0.0], "max": [1.0, 0.1]})
    # x -> 2 (x - min) / (max - min) - 1: the scales are 2 / 2 = 1 and 2 / 0.1 = 20
    assert np.allclose(minmax(np.array([0.0, 0.05])), [0.0, 0.0])
    gt = np.array([[[0.0, 0.05]]])
    pred = np.array([[[0.5, 0.06]]])
    assert metrics.prediction_error(minmax(pred), minmax(gt))[0] == pytest.approx((0.5 + 0.2) / 2)
    quant = ActionNormalizer.from_stats("QUANTILES", {"q01": [0.0, -2.0], "q99": [4.0, 2.0]})
    # scales 2 / 4 and 2 / 4: an error of (1, 2) is (0.5, 1.0) normalised
    assert metrics.prediction_error(quant(np.array([[[1.0, 2.0]]])), quant(np.zeros((1, 1, 2))))[
        0
    ] == pytest.approx(0.75)
    with pytest.raises(ValueError, match="needs the statistics"):
        ActionNormalizer.from_stats("MIN_MAX", {"mean": [0.0], "std": [1.0]})
    ident = ActionNormalizer.identity("test")
    assert ident.is_identity and np.array_equal(ident(gt), gt)


def _arm_and_gripper_chunks():
    """6 arm dims (std 0.02, each off by one std) and a +-1 gripper command (std 1, one flip in 4 steps)."""
    rng = np.random.default_rng(3)
    n, h = 5, 4
    gt = np.concatenate([rng.normal(scale=0.02, size=(n, h, 6)), np.ones((n, h, 1))], axis=2)
    pred = gt.copy()
    pred[..., :6] += 0.02 * rng.choice([-1.0, 1.0], size=(n, h, 6))
    pred[:, 0, 6] = -1.0  # the gripper command flipped on the first step of every chunk
    stats = {"mean": [0.0] * 6 + [0.0], "std": [0.02] * 6 + [1.0]}
    return pred, gt, ActionNormalizer.from_stats("MEAN_STD", stats)


def test_the_gripper_command_no_longer_dominates_normalised_pe():
    pred, gt, norm = _arm_and_gripper_chunks()
    names = [f"arm{i}" for i in range(6)] + ["gripper"]
    tasks, grippers = ["t"] * len(pred), ["g"] * len(pred)
    raw = pe_summary(metrics.prediction_error_per_dim(pred, gt), tasks, grippers, "raw", names)
    normed = pe_summary(
        metrics.prediction_error_per_dim(norm(pred), norm(gt)), tasks, grippers, "norm", names
    )
    # raw: the gripper's 2 / 4 = 0.5 against the arm's 0.02 per dim -> about 80 % of the error
    assert raw["per_dim"][6] == pytest.approx(0.5)
    assert raw["per_dim_share"][6] == pytest.approx(0.5 / (0.5 + 6 * 0.02))
    assert raw["per_dim_share"][6] > 0.5
    # normalised: each arm dim errs by 1 std, the gripper by 0.5 std -> below an equal share of 1/7
    assert normed["per_dim"][:6] == pytest.approx([1.0] * 6, rel=1e-6)
    assert normed["per_dim"][6] == pytest.approx(0.5, rel=1e-6)
    assert normed["per_dim_share"][6] == pytest.approx(0.5 / 6.5, rel=1e-6)
    assert normed["per_dim_share"][6] < 1 / 7
    assert normed["overall"] == pytest.approx(6.5 / 7, rel=1e-6) and normed["dims"] == names
    # CAPD on the same chunks: raw, only the gripper flip shows; normalised, the arm's change counts too
    chunks = np.stack([gt, pred], axis=1)
    arm_only = chunks.copy()
    arm_only[:, :, :, 6] = 1.0  # no gripper flip: the identities differ in the arm only
    assert metrics.capd(arm_only).mean() < 0.1 * metrics.capd(chunks).mean()  # raw: the flip is 10x bigger
    assert metrics.capd(norm(arm_only)).mean() > 0.5 * metrics.capd(norm(chunks)).mean()


def test_per_dim_pe_is_consistent_with_overall_pe():
    rng = np.random.default_rng(4)
    pred, gt = rng.normal(size=(6, 5, 3)), rng.normal(size=(6, 5, 3)) * [1.0, 10.0, 0.1]
    pad = np.zeros((6, 5), dtype=bool)
    pad[1, 3:] = True  # samples with fewer valid steps: a step-weighted per-dim mean would differ
    pad[2, 1:] = True
    pad[5, :] = True  # no valid step: left out of every mean
    per_dim = metrics.prediction_error_per_dim(pred, gt, pad)
    pe = metrics.prediction_error(pred, gt, pad)
    assert np.allclose(per_dim.mean(axis=1)[:5], pe[:5]) and np.isnan(pe[5]) and np.isnan(per_dim[5]).all()
    # by hand for sample 2 (one valid step)
    assert np.allclose(per_dim[2], np.abs(pred[2, 0] - gt[2, 0]))
    tasks = ["a", "a", "b", "b", "b", "b"]
    out = pe_summary(per_dim, tasks, ["g"] * 6, "raw")
    assert np.mean(out["per_dim"]) == pytest.approx(out["overall"])
    assert out["overall"] == pytest.approx(np.nanmean(pe))
    assert sum(out["per_dim_share"]) == pytest.approx(1.0)
    assert out["per_dim"] == pytest.approx(per_dim[:5].mean(axis=0).tolist())
    assert out["per_task"]["a"] == pytest.approx(pe[:2].mean())
    assert out["undefined_samples"] == 1 and out["dims"] is None


# --- normalised S_type -----------------------------------------------------------------------------------


def test_normalised_s_type_of_known_centroids_and_spread():
    # A at (0, 0) +- (1, 0), B at (3, 4) +- (1, 0): raw 2 * 5 / 4 = 2.5; every sample is 1 from its
    # centroid -> sigma_w = sqrt(1 / d) with d = 2 -> normalised 2.5 / sqrt(0.5)
    feats = np.array([[-1.0, 0.0], [1.0, 0.0], [2.0, 4.0], [4.0, 4.0]])
    types = ["A", "A", "B", "B"]
    assert metrics.type_sensitivity(feats, types) == pytest.approx(2.5)
    assert metrics.within_type_std(feats, types) == pytest.approx(np.sqrt(0.5))
    assert metrics.type_sensitivity_normalized(feats, types) == pytest.approx(2.5 / np.sqrt(0.5))
    # each type weighs the same in sigma_w: a third A sample at A's centroid shrinks only A's mean
    # squared distance (to 2 / 3), B's stays 1
    more = np.vstack([feats, [[0.0, 0.0]]])
    assert metrics.within_type_std(more, [*types, "A"]) == pytest.approx(np.sqrt((2 / 3 + 1) / 2 / 2))
    # no spread at all: undefined, not infinite; one type: 0 like the raw one
    assert (
        metrics.type_sensitivity_normalized(np.array([[0.0, 0.0], [0.0, 0.0], [3.0, 4.0]]), ["A", "A", "B"])
        is None
    )
    assert metrics.type_sensitivity_normalized(feats, ["A"] * 4) == 0.0


def test_normalised_s_type_is_invariant_to_the_hidden_state_scale():
    rng = np.random.default_rng(5)
    types = ["jaw"] * 12 + ["suction"] * 8 + ["hand"] * 10
    instances = [f"{t}{i % 2}" for i, t in enumerate(types)]
    offsets = {"jaw": 0.0, "suction": 1.5, "hand": -1.0}
    feats = rng.normal(size=(30, 16)) + np.array([offsets[t] for t in types])[:, None]
    raw = metrics.type_sensitivity(feats, types, instances)
    normed = metrics.type_sensitivity_normalized(feats, types, instances)
    assert raw > 0 and normed > 0
    for c in (1e-3, 0.5, 8.0, 1e4):  # a deeper layer with larger activations, the same geometry
        assert metrics.type_sensitivity(c * feats, types, instances) == pytest.approx(c * raw)
        assert metrics.type_sensitivity_normalized(c * feats, types, instances) == pytest.approx(normed)
    # a shift changes neither
    assert metrics.type_sensitivity_normalized(feats + 100.0, types, instances) == pytest.approx(normed)
