"""Each metric on constructed inputs with a known answer."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from lerobot_gvla.analysis import metrics
from lerobot_gvla.analysis.probe import fit_logistic_probe


def test_prediction_error_mean_abs_over_valid_steps():
    pred = np.zeros((2, 3, 2))
    gt = np.ones((2, 3, 2))
    gt[0, 2] = 5.0  # a padded step of sample 0: left out
    gt[1] = [[1, 3], [0, 0], [2, 2]]
    pad = np.array([[False, False, True], [False, False, False]])
    pe = metrics.prediction_error(pred, gt, pad)
    assert pe[0] == pytest.approx(1.0)
    assert pe[1] == pytest.approx((2 + 0 + 2) / 3)
    assert (
        metrics.prediction_error(
            torch.zeros(1, 2, 2), torch.ones(1, 2, 2), torch.ones(1, 2, dtype=torch.bool)
        )[0]
        != metrics.prediction_error(torch.zeros(1, 2, 2), torch.ones(1, 2, 2))[0]
    )
    with pytest.raises(ValueError, match=r"\(N, H, D\)"):
        metrics.prediction_error(np.zeros((2, 3)), np.zeros((2, 3)))


def test_capd_of_chunks_that_are_a_known_function_of_the_gripper():
    v = np.random.default_rng(0).normal(size=(4, 3))
    # a(g) = g * v for g in {1, 3}: ||a1 - a3|| = 2 ||v||, mean chunk 2 v -> CAPD = 1
    two = np.stack([1 * v, 3 * v])[None]
    assert metrics.capd(two)[0] == pytest.approx(1.0)
    # g in {1, 2, 3}: pairs 1, 1, 2 (x ||v||) -> mean 4/3, mean chunk 2 v -> CAPD = 2/3
    three = np.stack([1 * v, 2 * v, 3 * v])[None]
    assert metrics.capd(three)[0] == pytest.approx(2 / 3)
    # a gripper-blind policy: the same chunk for every identity
    assert metrics.capd(np.stack([v, v, v])[None])[0] == 0.0
    # a zero mean chunk makes the ratio undefined (NaN), not infinite
    assert np.isnan(metrics.capd(np.stack([v, -v])[None])[0])
    with pytest.raises(ValueError, match="at least 2"):
        metrics.capd(v[None, None])


def test_lpa_separable_vs_identical_features():
    rng = np.random.default_rng(1)
    types = ["jaw"] * 20 + ["suction"] * 20
    separable = rng.normal(size=(40, 5))
    separable[:, 0] += np.where(np.array(types) == "jaw", 4.0, -4.0)
    test_types = ["jaw"] * 5 + ["suction"] * 5
    test_sep = rng.normal(size=(10, 5))
    test_sep[:, 0] += np.where(np.array(test_types) == "jaw", 4.0, -4.0)
    assert metrics.linear_probe_accuracy(separable, types, test_sep, test_types) == 1.0
    same = np.ones((40, 5))
    lpa_same = metrics.linear_probe_accuracy(same, types, np.ones((10, 5)), test_types)
    assert lpa_same == 0.5  # the probe cannot tell them apart: one class for every test sample
    # GCS: the true identity makes the types separable, a fixed one does not
    assert metrics.gripper_contribution_score(1.0, lpa_same) == 0.5
    assert metrics.gripper_contribution_score(None, 0.5) is None
    # a test label the probe never saw counts as wrong
    assert metrics.linear_probe_accuracy(separable, types, test_sep[:2], ["soft", "soft"]) == 0.0


def test_probe_is_deterministic_and_standardises():
    rng = np.random.default_rng(2)
    x = rng.normal(size=(30, 4)) * np.array([1e3, 1, 1, 1])
    y = ["a" if v > 0 else "b" for v in x[:, 1]]
    p1, p2 = fit_logistic_probe(x, y), fit_logistic_probe(x, y)
    assert np.array_equal(p1.weight, p2.weight)
    assert p1.predict(x) == y
    with pytest.raises(ValueError, match="one label per sample"):
        fit_logistic_probe(x, y[:-1])


def test_s_type_of_known_centroids():
    # type A at (0, 0), type B at (3, 4): ordered pairs (A, B) and (B, A), each 5, over |G|^2 = 4
    feats = np.array([[0.0, 0.0], [0.0, 0.0], [3.0, 4.0]])
    assert metrics.type_sensitivity(feats, ["A", "A", "B"]) == pytest.approx(2.5)
    # centroids are means over instances of the per-instance means, not over samples
    feats = np.array([[0.0, 0.0], [0.0, 0.0], [0.0, 0.0], [2.0, 0.0], [1.0, 4.0]])
    types = ["A", "A", "A", "A", "B"]
    instances = ["u1", "u1", "u1", "u2", "v"]
    # A's centroid (1, 0) -> distance to (1, 4) is 4 -> 2 * 4 / 4
    assert metrics.type_sensitivity(feats, types, instances) == pytest.approx(2.0)
    assert metrics.type_sensitivity(feats, types) == pytest.approx(2 * np.hypot(0.5, 4) / 4)
    assert metrics.type_sensitivity(feats, ["A"] * 5) == 0.0


def test_cosine_matrix_and_type_clustering():
    emb = np.array([[1.0, 0.0], [2.0, 0.0], [0.0, 1.0], [0.0, 3.0]])
    sim = metrics.cosine_similarity_matrix(emb)
    assert np.allclose(sim, [[1, 1, 0, 0], [1, 1, 0, 0], [0, 0, 1, 1], [0, 0, 1, 1]])
    assert metrics.type_clustering(sim, ["jaw", "jaw", "cup", "cup"]) == pytest.approx(1.0)
    assert metrics.type_clustering(np.ones((4, 4)), ["jaw", "jaw", "cup", "cup"]) == pytest.approx(0.0)
    assert metrics.type_clustering(sim, ["jaw"] * 4) is None
