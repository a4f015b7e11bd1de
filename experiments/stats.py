"""Paired comparison of two arms' success rates, with the training seed as the unit of replication.

Why not the Wilson intervals of the tables: they pool training seeds x protocol episodes as if every
episode were an independent draw, but episodes of one trained network share that network, and the
spread between training seeds (up to 12.8 points in the mini runs) is then missing from the
interval; and two overlapping intervals are not a test of a difference. Every arm of a table is
evaluated on the same cells and the same protocol episode seeds, so the two arms' episodes pair up:
(training seed, cell, protocol episode seed) names one episode of each arm, started from the same
reset state.

:func:`paired_difference` takes each arm's outcomes keyed that way and returns

* ``diff``: the mean paired difference A - B in success-rate points (the mean over training seeds of
  each seed's mean episode difference; with the protocol's equal episodes per seed this is the
  difference of the pooled rates);
* ``ci``: a 95 % interval from a two-level bootstrap (resample training seeds, then episode pairs
  within each resampled seed), seeded so that a table is reproducible;
* ``p``: an exact sign-flip permutation test on the per-training-seed mean differences (the test
  that matches the bootstrap's top level; see :func:`paired_difference` for why this one), and
  ``p_episodes``, the narrower test on episode pairs within seeds (conditional on the trained
  networks).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any

import numpy as np

#: (training seed, cell name, protocol episode seed): one episode of one arm
Key = tuple[int, str, int]
#: bootstrap resamples of a paired cell; 10 000 puts the Monte Carlo error of a 2.5 % quantile well
#: below the one-decimal rounding of the tables at the mini scale's few hundred pairs
N_BOOT = 10_000
#: resamples of the Monte Carlo permutation tests (only used where the exact test is too large)
N_PERM = 10_000
#: the RNG seed every table uses, so that re-running a driver reproduces its numbers exactly
RNG_SEED = 0
#: above this many training seeds the seed-level test samples sign patterns instead of listing all
EXACT_SEED_LIMIT = 16


class PairingError(ValueError):
    """The two arms' episodes do not pair up (the message names the missing keys)."""


def keyed_outcomes(
    per_seed: Mapping[int, Mapping[str, Mapping[int, bool]]],
    cell_filter: Callable[[str], bool] | None = None,
) -> dict[Key, bool]:
    """``training seed -> cell -> protocol seed -> success`` flattened to ``(seed, cell, protocol
    seed) -> success``; ``cell_filter(cell)`` keeps a subset of cells (a category, a gripper type)."""
    return {
        (int(seed), cell, int(ep)): bool(ok)
        for seed, cells in per_seed.items()
        for cell, episodes in cells.items()
        if cell_filter is None or cell_filter(cell)
        for ep, ok in episodes.items()
    }


def _missing(have: Iterable[Key], need: Iterable[Key], limit: int = 5) -> str:
    gone = sorted(set(need) - set(have))
    shown = ", ".join(repr(k) for k in gone[:limit])
    return f"{len(gone)} episode(s) ({shown}{', ...' if len(gone) > limit else ''})"


def _check_pairs(a: Mapping[Key, bool], b: Mapping[Key, bool], names: tuple[str, str]) -> None:
    if not a and not b:
        raise PairingError("no episodes to compare: both arms are empty")
    if a.keys() != b.keys():
        parts = []
        if set(a) - set(b):
            parts.append(f"{names[1]} lacks {_missing(b, a)} that {names[0]} has")
        if set(b) - set(a):
            parts.append(f"{names[0]} lacks {_missing(a, b)} that {names[1]} has")
        raise PairingError(
            "the arms' episodes do not pair up by (training seed, cell, protocol seed): "
            + "; ".join(parts)
            + " (evaluate both arms on the same seeds, cells and --eval_seed)"
        )


def _seed_level_p(seed_means: np.ndarray, rng: np.random.Generator) -> float:
    """Two-sided sign-flip p of the mean of ``seed_means`` (exact up to EXACT_SEED_LIMIT seeds)."""
    s = len(seed_means)
    observed = abs(seed_means.mean())
    tol = 1e-12 * max(1.0, observed)  # equal statistics must count as "as extreme" despite rounding
    if s <= EXACT_SEED_LIMIT:
        signs = np.array(list(itertools.product((1.0, -1.0), repeat=s)))
        return float(np.mean(np.abs(signs @ seed_means) / s >= observed - tol))
    signs = rng.choice((1.0, -1.0), size=(N_PERM, s))
    hits = int(np.sum(np.abs(signs @ seed_means) / s >= observed - tol))
    return (1 + hits) / (1 + N_PERM)


def _episode_level_p(diffs: Sequence[np.ndarray], rng: np.random.Generator) -> float:
    """Two-sided sign-flip p of the seed-weighted mean episode difference, flips within each seed.

    Outcomes are 0/1, so an episode pair's difference is -1, 0 or +1 and only discordant pairs move
    under a flip: a seed with ``m`` discordant pairs contributes ``(2 K - m) / n`` with
    ``K ~ Binomial(m, 1/2)``. With equal ``n`` per seed this is the exact sign (McNemar) test on
    the discordant pairs of all seeds; otherwise it is sampled.
    """
    ns = np.array([len(d) for d in diffs], dtype=float)
    m = np.array([int(np.count_nonzero(d)) for d in diffs])
    total = int(m.sum())
    if total == 0:
        return 1.0
    observed = abs(float(np.mean([d.mean() for d in diffs])))
    if np.all(ns == ns[0]):
        # |sum over seeds of (2 K_s - m_s)| >= n S |observed|, with sum K_s ~ Binomial(total, 1/2)
        need = ns[0] * len(diffs) * observed - 1e-9
        k = np.arange(total + 1)
        extreme = np.abs(2 * k - total) >= need
        log_pmf = np.array(
            [math.lgamma(total + 1) - math.lgamma(i + 1) - math.lgamma(total - i + 1) for i in k]
        )
        return float(min(1.0, np.exp(log_pmf[extreme] - total * math.log(2)).sum()))
    draws = np.stack(
        [(2 * rng.binomial(mi, 0.5, size=N_PERM) - mi) / ni for mi, ni in zip(m, ns, strict=True)]
    )
    hits = int(np.sum(np.abs(draws.mean(axis=0)) >= observed - 1e-12))
    return (1 + hits) / (1 + N_PERM)


def _bootstrap(diffs: Sequence[np.ndarray], n_boot: int, rng: np.random.Generator) -> np.ndarray:
    """``n_boot`` two-level resamples of the seed-weighted mean difference (as fractions).

    Level 1 draws ``S`` training seeds with replacement; level 2 draws, within each drawn seed, as many
    episode pairs as it has, with replacement. A pair's difference is -1, 0 or +1, so level 2 is
    the multinomial count of each value: exact, and O(n_boot x S) whatever the number of episodes.
    """
    s = len(diffs)
    picks = rng.integers(0, s, size=(n_boot, s))
    means = np.empty((n_boot, s))
    for seed_index, d in enumerate(diffs):
        chosen = picks == seed_index
        if not chosen.any():
            continue
        n = len(d)
        probs = np.array([np.sum(d > 0), np.sum(d == 0), np.sum(d < 0)], dtype=float) / n
        counts = rng.multinomial(n, probs, size=int(chosen.sum()))
        means[chosen] = (counts[:, 0] - counts[:, 2]) / n
    return means.mean(axis=1)


def _points(fraction: float) -> float:
    # + 0.0 turns a -0.0 (a mean of zero differences) into 0.0, so that no cell reads "-0.0"
    return 100 * float(fraction) + 0.0


def paired_difference(
    a: Mapping[Key, bool],
    b: Mapping[Key, bool],
    *,
    n_boot: int = N_BOOT,
    rng_seed: int = RNG_SEED,
    confidence: float = 0.95,
    names: tuple[str, str] = ("arm A", "arm B"),
) -> dict[str, Any]:
    """Paired success-rate difference A - B (points) with a two-level bootstrap CI and a p-value.

    ``a`` and ``b`` map ``(training seed, cell, protocol episode seed)`` to an episode's success;
    both must have exactly the same keys, else :class:`PairingError` names the missing ones. Training
    seed ``s`` of A is paired with training seed ``s`` of B: the drivers train every arm on the same
    ``--seeds`` list, so this is pairing by index in that list (arms trained on different seed
    lists would have to be re-keyed by index by the caller). Pairing two independently trained
    networks by seed does not bias the difference; it only fixes which of A's networks meets which
    of B's on the same protocol episodes.

    **Estimate.** ``diff`` is the mean over training seeds of each seed's mean episode difference:
    every seed weighs the same, as in the bootstrap's top level (with the protocol's equal number of
    episodes per seed it equals the difference of the pooled success rates).

    **Interval** (``ci``, percentile). Two-level bootstrap: resample the training seeds, then the
    episode pairs within each resampled seed. Cells are not stratified: at the mini scale a cell has
    few episodes (smoke: one), where resampling within a cell would freeze it. With 3 seeds the
    top level has only 10 distinct draws and the bootstrap under-states the seed variance (by about
    ``(S - 1) / S``), so the interval is a floor on the uncertainty, not a calibrated 95 %; it is
    still far wider than a pooled interval when the seeds disagree, which is the point.

    **Test** (``p``, two-sided). Exact sign-flip permutation test on the per-training-seed mean
    differences: under "the arms do not differ" the sign of each seed's difference is a fair coin,
    so the statistic's null distribution is the 2^S sign patterns (listed, or sampled above
    EXACT_SEED_LIMIT seeds). It is chosen over a test on the episodes because the training seed is
    the unit that replicates the method: an episode-level test answers whether *these* trained
    networks differ, and one lucky seed makes it small (``p_episodes`` below reports it). Its floor
    is ``2 / 2**S``: 0.25 with 3 seeds, so no 3-seed table can reject at 5 % this way, and saying
    so is the honest reading of 3 seeds; 6 seeds bring the floor to 0.031.

    ``p_episodes``: the sign-flip test on episode pairs, flips within each training seed (exact
    sign / McNemar test on the discordant pairs when the seeds have equal episodes). Valid for the
    fixed trained networks only; reported for contrast, not as the table's test.

    All ties (every pair equal) give ``diff`` 0, ``ci`` [0, 0], ``p`` 1. ``rng_seed`` fixes every
    random draw: the same inputs and seed give the same numbers.
    """
    if n_boot < 1:
        raise ValueError(f"n_boot={n_boot}: need at least one bootstrap resample")
    if not 0 < confidence < 1:
        raise ValueError(f"confidence={confidence}: need a level in (0, 1)")
    _check_pairs(a, b, names)
    by_seed: dict[int, list[float]] = {}
    for key in sorted(a):  # sorted: the bootstrap's draws do not depend on the mappings' order
        by_seed.setdefault(key[0], []).append(float(bool(a[key])) - float(bool(b[key])))
    seeds = sorted(by_seed)
    diffs = [np.asarray(by_seed[s]) for s in seeds]
    seed_means = np.array([d.mean() for d in diffs])
    rng = np.random.default_rng(rng_seed)
    boot = _bootstrap(diffs, n_boot, rng)
    tail = 100 * (1 - confidence) / 2
    lo, hi = np.percentile(boot, [tail, 100 - tail])
    return {
        "diff": _points(seed_means.mean()),
        "ci": [_points(lo), _points(hi)],
        "p": _seed_level_p(seed_means, rng),
        "p_episodes": _episode_level_p(diffs, rng),
        "n_pairs": int(sum(len(d) for d in diffs)),
        "n_training_seeds": len(seeds),
        "training_seeds": seeds,
        "per_seed_diff": [_points(m) for m in seed_means],
        "confidence": confidence,
        "n_boot": n_boot,
        "rng_seed": rng_seed,
        "method": "two-level bootstrap (training seeds, then episode pairs), percentile CI; "
        "exact sign-flip test on per-training-seed differences",
    }
