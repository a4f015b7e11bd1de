"""The paper's analysis metrics as pure functions of arrays (no policy code).

Every function takes numpy arrays or torch tensors and returns plain floats / numpy arrays, so each
metric can be checked on constructed inputs with a known answer:

* :func:`prediction_error` (PE): mean absolute action error over the chunk, and
  :func:`prediction_error_per_dim` its per-action-dimension terms (PE is their mean).
* :func:`capd`: counterfactual action prediction divergence, mean pairwise L2 distance between the
  chunks predicted under different gripper identities over the norm of their mean chunk.

PE and CAPD are unit-agnostic: they measure whatever space their inputs are in. The runner feeds
them twice, in the policy's normalised action space (:mod:`lerobot_gvla.analysis.normalization`;
the headline figures, so the +-1 gripper command does not outweigh metres and radians) and in
dataset units (the ``*_raw`` figures).
* :func:`linear_probe_accuracy` (LPA): accuracy of a logistic-regression probe (see
  :mod:`lerobot_gvla.analysis.probe`) trained on one split and tested on another.
* :func:`gripper_contribution_score` (GCS): LPA with the true identity minus LPA with a fixed one.
* :func:`type_sensitivity` (S_type, raw): mean pairwise distance between per-type mean hidden
  states; :func:`type_sensitivity_normalized` divides it by :func:`within_type_std`, the pooled
  within-type standard deviation, so it no longer grows with a layer's hidden-state scale.
* :func:`cosine_similarity_matrix` and :func:`type_clustering`: the embedding heatmaps' matrix and
  its within-type minus across-type similarity.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch

from .probe import fit_logistic_probe


def _np(x) -> np.ndarray:
    if isinstance(x, torch.Tensor):
        return x.detach().cpu().double().numpy()
    return np.asarray(x, dtype=np.float64)


def prediction_error_per_dim(pred, target, is_pad=None) -> np.ndarray:
    """Per-sample, per-dimension PE: ``1/|valid| sum_{h valid} |pred[h, d] - target[h, d]|``.

    Args:
        pred, target: ``(N, H, D)`` action chunks in the same units.
        is_pad: optional ``(N, H)`` booleans, True for steps past the episode's end (LeRobot's
            ``action_is_pad``); those steps are left out of the mean.

    Returns:
        ``(N, D)`` errors; a sample with no valid step gets NaN in every dimension. Its mean over
        ``D`` is :func:`prediction_error` (the valid steps are the same for every dimension).
    """
    p, t = _np(pred), _np(target)
    if p.shape != t.shape or p.ndim != 3:
        raise ValueError(f"pred and target must both be (N, H, D) chunks, got {p.shape} and {t.shape}")
    err = np.abs(p - t)  # (N, H, D)
    valid = np.ones(err.shape[:2], dtype=bool) if is_pad is None else ~np.asarray(_np(is_pad) > 0.5)
    if valid.shape != err.shape[:2]:
        raise ValueError(f"is_pad must be (N, H) = {err.shape[:2]}, got {valid.shape}")
    counts = valid.sum(axis=1)[:, None]  # (N, 1)
    summed = (err * valid[..., None]).sum(axis=1)  # (N, D)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(counts > 0, summed / np.maximum(counts, 1), np.nan)


def prediction_error(pred, target, is_pad=None) -> np.ndarray:
    """Per-sample PE: ``1/H sum_h mean_d |pred[h, d] - target[h, d]|`` over the valid steps.

    Args:
        pred, target: ``(N, H, D)`` action chunks in the same units (normalised or raw: the
            function does not care, the caller chooses the space).
        is_pad: optional ``(N, H)`` booleans, True for steps past the episode's end (LeRobot's
            ``action_is_pad``); those steps are left out of the mean.

    Returns:
        ``(N,)`` errors; a sample with no valid step gets NaN.
    """
    return prediction_error_per_dim(pred, target, is_pad).mean(axis=1)


def capd(chunks, eps: float = 1e-8) -> np.ndarray:
    """Per-sample CAPD over the chunks predicted under K gripper identities.

    ``CAPD = 2 / (K (K - 1)) * sum_{i<j} ||a(g_i) - a(g_j)||_2 / ||a_mean||_2``, each chunk
    flattened over (H, D) and ``a_mean`` the mean of the K chunks (the paper's definition).

    Args:
        chunks: ``(N, K, H, D)`` (or ``(N, K, F)``) predictions, the same sample and noise for every
            identity ``k``.
        eps: a sample whose mean chunk has a norm below ``eps`` gets NaN (the ratio is undefined).

    Returns:
        ``(N,)`` values; K < 2 is an error (there is no pair).
    """
    a = _np(chunks)
    if a.ndim < 3:
        raise ValueError(f"chunks must be (N, K, H, D) or (N, K, F), got shape {a.shape}")
    n, k = a.shape[:2]
    if k < 2:
        raise ValueError(f"CAPD needs at least 2 gripper identities per sample, got {k}")
    flat = a.reshape(n, k, -1)
    diff = flat[:, :, None, :] - flat[:, None, :, :]
    dist = np.linalg.norm(diff, axis=-1)  # (N, K, K)
    iu = np.triu_indices(k, 1)
    pairwise = dist[:, iu[0], iu[1]].mean(axis=1)
    norm = np.linalg.norm(flat.mean(axis=1), axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(norm > eps, pairwise / np.maximum(norm, eps), np.nan)


def linear_probe_accuracy(
    train_x, train_y: Sequence, test_x, test_y: Sequence, l2: float = 1e-2, max_iter: int = 200
) -> float:
    """LPA: accuracy on ``(test_x, test_y)`` of a logistic-regression probe fit on the train split.

    Labels may be any hashable values (gripper type names); a test label the probe never saw in
    training counts as wrong. Features are standardised with the train split's statistics.
    """
    probe = fit_logistic_probe(train_x, train_y, l2=l2, max_iter=max_iter)
    pred = probe.predict(test_x)
    test_y = list(test_y)
    if not test_y:
        raise ValueError("the probe's test split is empty")
    return float(np.mean([p == t for p, t in zip(pred, test_y, strict=True)]))


def gripper_contribution_score(lpa_true: float | None, lpa_fixed: float | None) -> float | None:
    """GCS = LPA(true gripper identity) - LPA(fixed identity for every sample); None if either is."""
    if lpa_true is None or lpa_fixed is None:
        return None
    return float(lpa_true - lpa_fixed)


def _type_centroids(features, types: Sequence, instances: Sequence | None) -> tuple[np.ndarray, list, dict]:
    """``(x, type names, {type: centroid})``: a centroid is the mean of its instances' mean states."""
    x = _np(features)
    types = list(types)
    if x.ndim != 2 or x.shape[0] != len(types):
        raise ValueError(f"features must be (N, d) with N = len(types) = {len(types)}, got {x.shape}")
    instances = list(instances) if instances is not None else list(range(len(types)))
    if len(instances) != len(types):
        raise ValueError(f"instances must have one label per sample ({len(types)}), got {len(instances)}")
    centroids = {}
    for g in dict.fromkeys(types):
        rows = [i for i in range(len(types)) if types[i] == g]
        members = dict.fromkeys(instances[i] for i in rows)
        per_instance = [x[[i for i in rows if instances[i] == u]].mean(axis=0) for u in members]
        centroids[g] = np.mean(per_instance, axis=0)
    return x, types, centroids


def type_sensitivity(features, types: Sequence, instances: Sequence | None = None) -> float:
    """Raw S_type of one layer's hidden states (the paper's formula, in hidden-state units).

    ``S_type = 1/|G|^2 sum_{g1 != g2} || mean_{u in U_g1} h^u - mean_{u in U_g2} h^u ||_2``, where
    ``h^u`` is the mean hidden state of gripper instance ``u`` (over its samples) and ``U_g`` the
    instances of type ``g``. Without ``instances`` each sample is its own instance, so a type's
    centroid is the plain mean of its samples. It scales with the hidden states (``S(c h) = |c| S(h)``),
    so deeper layers with larger activations score higher whatever they encode; see
    :func:`type_sensitivity_normalized`.

    Args:
        features: ``(N, d)`` pooled hidden states.
        types: ``N`` type labels.
        instances: optional ``N`` instance labels.

    Returns:
        The sensitivity; 0.0 when fewer than two types are present (no pair).
    """
    _, _, centroids = _type_centroids(features, types, instances)
    n_types = len(centroids)
    if n_types < 2:
        return 0.0
    c = np.stack(list(centroids.values()))
    dist = np.linalg.norm(c[:, None, :] - c[None, :, :], axis=-1)  # diagonal is 0
    return float(dist.sum() / n_types**2)


def within_type_std(features, types: Sequence, instances: Sequence | None = None) -> float:
    """Pooled within-type standard deviation of the hidden states, per coordinate.

    ``sigma_w = sqrt( 1/(|G| d) sum_g mean_{i in g} || h_i - c_g ||_2^2 )``, ``c_g`` the type
    centroid :func:`type_sensitivity` measures from (mean of instance means) and ``h_i`` the
    samples. Each type weighs the same (as in S_type), whatever its number of samples; dividing
    by ``d`` makes it the RMS standard deviation of one coordinate, so ``S_type / sigma_w`` is a
    distance in within-type standard deviations (an effect size) and does not grow with the width.
    Instance-to-instance differences inside a type count as within-type spread.
    """
    x, types, centroids = _type_centroids(features, types, instances)
    per_type = []
    for g, c in centroids.items():
        rows = x[[i for i in range(len(types)) if types[i] == g]]
        per_type.append(float(np.mean(np.sum((rows - c) ** 2, axis=1))))
    return float(np.sqrt(np.mean(per_type) / x.shape[1]))


def type_sensitivity_normalized(
    features, types: Sequence, instances: Sequence | None = None, eps: float = 1e-12
) -> float | None:
    """Normalised S_type: raw S_type over the pooled within-type standard deviation.

    ``S_type_norm = S_type / sigma_w`` (:func:`type_sensitivity`, :func:`within_type_std`):
    how many within-type standard deviations apart the type centroids are on average. It is
    invariant to scaling (and shifting) the hidden states, so layers of different activation
    scale compare.

    Returns:
        The ratio; 0.0 with fewer than two types (as the raw one); None when the types are
        present but no type has any spread (``sigma_w <= eps * rms(h)``, relative so the test is
        scale-invariant too, and rounding of identical samples does not make it huge).
    """
    raw = type_sensitivity(features, types, instances)
    if len(set(types)) < 2:
        return 0.0
    sigma = within_type_std(features, types, instances)
    scale = float(np.sqrt(np.mean(_np(features) ** 2)))
    if sigma == 0.0 or sigma <= eps * scale:
        return None
    return float(raw / sigma)


def cosine_similarity_matrix(embeddings) -> np.ndarray:
    """``(M, M)`` cosine similarities between the rows of ``embeddings`` (flattened per row)."""
    e = _np(embeddings)
    e = e.reshape(e.shape[0], -1)
    norm = np.linalg.norm(e, axis=1, keepdims=True)
    unit = e / np.maximum(norm, 1e-12)
    return np.clip(unit @ unit.T, -1.0, 1.0)


def type_clustering(similarity, types: Sequence) -> float | None:
    """Mean within-type minus mean across-type off-diagonal similarity; None if either set is empty.

    Positive when encodings of the same gripper type are more alike than those of different types
    (the structure the paper's embedding heatmaps look for).
    """
    s = _np(similarity)
    types = list(types)
    same, other = [], []
    for i in range(len(types)):
        for j in range(len(types)):
            if i != j:
                (same if types[i] == types[j] else other).append(s[i, j])
    if not same or not other:
        return None
    return float(np.mean(same) - np.mean(other))
