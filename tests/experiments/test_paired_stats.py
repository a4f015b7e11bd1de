"""The paired comparison of two arms (``experiments/stats.py``) on inputs whose answer is known, and
its paired-difference cell in the tables (``common.paired_cell``, ``format_cell``, the figure)."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import matplotlib.pyplot as plt
import pytest

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from experiments import common, stats, table2  # noqa: E402

JAW, CUP = "FlatCan__franka_panda__franka_hand", "FlatCan__franka_panda__ur10_suction_cup"
EP = [2**31 + 11 * k for k in range(10)]  # protocol episode seeds, the same for every arm


def arm(outcome, seeds=(0, 1, 2), cells=(JAW, CUP), eps=EP) -> dict:
    """Keyed outcomes with ``outcome(training seed, cell, episode index) -> bool``."""
    return {(s, c, e): bool(outcome(s, c, i)) for s in seeds for c in cells for i, e in enumerate(eps)}


def test_a_wins_every_pair_gives_plus_100_a_point_interval_and_the_smallest_p():
    res = stats.paired_difference(arm(lambda *_: True), arm(lambda *_: False))
    assert res["diff"] == 100.0 and res["ci"] == [100.0, 100.0]
    assert res["n_pairs"] == 60 and res["n_training_seeds"] == 3
    assert res["per_seed_diff"] == [100.0, 100.0, 100.0]
    # seed level: of the 2^3 sign patterns only all-plus and all-minus are as extreme
    assert res["p"] == pytest.approx(2 / 2**3)
    # episode level: the exact sign test's floor for 60 discordant pairs
    assert res["p_episodes"] == pytest.approx(2 / 2**60)
    reverse = stats.paired_difference(arm(lambda *_: False), arm(lambda *_: True))
    assert reverse["diff"] == -100.0 and reverse["ci"] == [-100.0, -100.0] and reverse["p"] == res["p"]


@pytest.mark.parametrize("n_seeds", [1, 5, 17])  # 17: above EXACT_SEED_LIMIT, sampled sign patterns
def test_the_seed_level_p_floor_is_two_over_two_to_the_seeds(n_seeds):
    res = stats.paired_difference(
        arm(lambda *_: True, seeds=range(n_seeds)), arm(lambda *_: False, seeds=range(n_seeds))
    )
    if n_seeds <= stats.EXACT_SEED_LIMIT:
        assert res["p"] == pytest.approx(2 / 2**n_seeds)
    else:  # Monte Carlo: (1 + hits) / (1 + N_PERM), hits ~ 2 / 2^17 of the draws
        assert res["p"] <= 5 / (1 + stats.N_PERM)


def test_all_ties_give_zero_a_zero_interval_and_p_one():
    a = arm(lambda s, c, i: (s + i) % 3 == 0)
    res = stats.paired_difference(a, dict(a))
    assert res["diff"] == 0.0 and res["ci"] == [0.0, 0.0] and res["p"] == 1.0 and res["p_episodes"] == 1.0
    assert common.format_cell(res).startswith("+0.0 [+0.0, +0.0] p=1 ")


def test_a_symmetric_case_has_no_difference_and_p_one():
    # in each seed A wins the jaw episodes and loses the suction ones as often: each seed's mean is 0
    a = arm(lambda s, c, i: c == JAW)
    b = arm(lambda s, c, i: c == CUP)
    res = stats.paired_difference(a, b)
    assert res["diff"] == 0.0 and res["per_seed_diff"] == [0.0, 0.0, 0.0]
    assert res["p"] == 1.0 and res["p_episodes"] == 1.0
    lo, hi = res["ci"]
    assert lo < 0 < hi and lo == pytest.approx(-hi, abs=10)  # the pairs still vary: not a point


def _newcombe(k_a: int, k_b: int, n: int) -> tuple[float, float]:
    """The pooled view: Newcombe's interval of a difference of two rates from their Wilson intervals
    (every episode of every seed taken as an independent draw), in points."""
    (la, ua), (lb, ub) = common.sr_cell(k_a, n)["ci95"], common.sr_cell(k_b, n)["ci95"]
    pa, pb = k_a / n, k_b / n
    d = pa - pb
    return 100 * (d - math.hypot(pa - la, ub - pb)), 100 * (d + math.hypot(ua - pa, pb - lb))


def test_one_seed_carrying_the_whole_difference_gives_a_wide_seed_level_interval():
    # seed 0: A wins all 20 pairs; seeds 1 and 2: the arms are the same networks' twins (ties)
    a = arm(lambda s, c, i: s == 0 or i % 2 == 0)
    b = arm(lambda s, c, i: s != 0 and i % 2 == 0)
    res = stats.paired_difference(a, b)
    assert res["diff"] == pytest.approx(100 / 3) and res["per_seed_diff"] == [100.0, 0.0, 0.0]
    k_a, k_b = sum(a.values()), sum(b.values())
    pooled_lo, pooled_hi = _newcombe(k_a, k_b, len(a))
    lo, hi = res["ci"]
    # the three resampled seeds are seed 0 k times out of 3: 0, 33, 67 or 100 points, P(100) = 1/27
    assert lo == 0.0 and hi == 100.0
    assert hi - lo > 3 * (pooled_hi - pooled_lo)  # the pooled interval is about 26 points wide
    assert pooled_lo > 15  # ... and would call the difference clear
    # one non-zero seed: flipping its sign leaves |mean| at 33.3 in all 8 patterns, so no evidence
    assert res["p"] == 1.0
    assert res["p_episodes"] < 1e-5  # the episode-level test is fooled by one seed


def test_the_same_rng_seed_gives_the_same_numbers_and_another_one_may_not():
    a = arm(lambda s, c, i: (3 * s + i) % 4 != 0)
    b = arm(lambda s, c, i: (s + 2 * i) % 3 == 0)
    first = stats.paired_difference(a, b, rng_seed=7)
    assert stats.paired_difference(dict(reversed(list(a.items()))), b, rng_seed=7) == first  # order-free
    other = stats.paired_difference(a, b, rng_seed=8)
    assert other["diff"] == first["diff"] and other["p"] == first["p"]  # exact parts do not move
    assert other["ci"] != first["ci"]


def test_unequal_keys_are_refused_naming_the_missing_episodes():
    a, b = arm(lambda *_: True), arm(lambda *_: False)
    del b[(1, CUP, EP[3])]
    b[(1, CUP, 99)] = False
    with pytest.raises(stats.PairingError) as err:
        stats.paired_difference(a, b, names=("GVLA", "pi0.5"))
    text = str(err.value)
    assert f"pi0.5 lacks 1 episode(s) ((1, '{CUP}', {EP[3]}))" in text
    assert f"GVLA lacks 1 episode(s) ((1, '{CUP}', 99))" in text
    with pytest.raises(stats.PairingError, match="both arms are empty"):
        stats.paired_difference({}, {})
    # a different seed list (B trained on 3, 4, 5) is not paired silently
    with pytest.raises(stats.PairingError, match=r"lacks 60 episode\(s\)"):
        stats.paired_difference(a, arm(lambda *_: True, seeds=(3, 4, 5)))


# --- the tables ----------------------------------------------------------------------------------------


def per_seed(outcome, seeds=(0, 1, 2)) -> list[dict]:
    """A driver's per-seed :func:`common.cell_episodes`: cell -> protocol seed -> success."""
    return [{c: {e: bool(outcome(s, c, i)) for i, e in enumerate(EP)} for c in (JAW, CUP)} for s in seeds]


def test_cell_episodes_reads_the_protocol_seeds_or_rebuilds_them():
    from lerobot_gvla.benchmark.protocol import cell_seeds

    info = {"per_task": [{"task_group": JAW, "metrics": {"successes": [True, False], "seeds": [5, 9]}}]}
    assert common.cell_episodes(info, 1000) == {JAW: {5: True, 9: False}}
    bare = {"per_task": [{"task_group": CUP, "metrics": {"successes": [False, True]}}]}
    assert common.cell_episodes(bare, 1000) == {
        CUP: dict(zip(cell_seeds(CUP, 2, 1000), [False, True], strict=True))
    }
    twice = {"per_task": [info["per_task"][0], info["per_task"][0]]}
    with pytest.raises(common.ExperimentError, match="twice"):
        common.cell_episodes(twice, 1000)


def test_paired_cell_filters_cells_and_waits_for_missing_runs():
    a, b = per_seed(lambda s, c, i: c == JAW), per_seed(lambda *_: False)
    cell = common.paired_cell(a, b, [0, 1, 2])
    assert cell["diff"] == pytest.approx(50.0) and cell["n_pairs"] == 60
    jaw = common.paired_cell(a, b, [0, 1, 2], lambda c: c == JAW)
    assert jaw["diff"] == 100.0 and jaw["n_pairs"] == 30
    assert common.paired_cell([*a[:2], None], b, [0, 1, 2]) is None  # a dry run / deferred step
    assert common.paired_cell(a, b, [0, 1, 2], lambda c: False) is None
    short = [{JAW: dict(list(a[0][JAW].items())[:5]), CUP: a[0][CUP]}, *a[1:]]
    with pytest.raises(common.ExperimentError, match=r"GVLA vs pi0.5: .*GVLA lacks 5 episode\(s\)"):
        common.paired_cell(short, b, [0, 1, 2], names=("GVLA", "pi0.5"))


def test_table2_rows_carry_the_paired_cells_beside_the_wilson_cells(tmp_path):
    gvla, base = per_seed(lambda s, c, i: c == JAW or i < 5), per_seed(lambda s, c, i: i < 5)
    results = {
        "GVLA-pi0.5": [{c: list(e.values()) for c, e in run.items()} for run in gvla],
        "pi0.5": [{c: list(e.values()) for c, e in run.items()} for run in base],
    }
    columns, rows = table2.table_rows(
        results, {"GVLA-pi0.5": gvla, "pi0.5": base}, [0, 1, 2], {"GVLA-pi0.5": "pi0.5"}
    )
    assert columns[-3:] == ["Δ Pooled", "Δ type:parallel_jaw", "Δ type:suction"]
    assert "Δ Flat" not in columns  # one category: it would repeat Δ Pooled
    cells = {r["label"]: r["cells"] for r in rows}
    assert cells["GVLA-pi0.5"]["Pooled"]["k"] == 45  # the Wilson cell is kept
    assert cells["GVLA-pi0.5"]["Δ Pooled"]["diff"] == pytest.approx(25.0)
    assert cells["GVLA-pi0.5"]["Δ type:parallel_jaw"]["diff"] == pytest.approx(50.0)
    assert cells["GVLA-pi0.5"]["Δ type:suction"]["ci"] == [0.0, 0.0]
    assert "Δ Pooled" not in cells["pi0.5"]  # the baseline row has nothing to compare with
    table = {"title": "t", "columns": columns, "rows": rows, "plot_columns": ["Flat", "Pooled"]}
    paths = common.write_table(tmp_path, "t", table)
    md = paths["md"].read_text()
    assert "| +25.0 [+" in md and "p=0.25 (60 pairs, 3 seeds) |" in md
    saved = json.loads(paths["json"].read_text())["rows"][0]["cells"]["Δ Pooled"]
    assert {"diff", "ci", "p", "n_pairs", "n_training_seeds"} <= set(saved)
    assert saved["n_training_seeds"] == 3 and saved["n_pairs"] == 60


def test_the_figure_leaves_paired_cells_out_even_when_asked_to_draw_them():
    cell = stats.paired_difference(arm(lambda *_: True), arm(lambda *_: False))
    table = {
        "title": "t",
        "columns": ["Pooled", "Δ Pooled"],
        "rows": [{"label": "GVLA", "cells": {"Pooled": common.sr_cell(7, 10), "Δ Pooled": cell}}],
        "plot_columns": ["Pooled", "Δ Pooled"],
        "separate_axes": True,
    }
    fig = common.table_figure(table)
    try:
        assert len(fig.axes) == 2
        assert any(t.get_text() == "no data" for t in fig.axes[1].texts)
    finally:
        plt.close(fig)
    assert common.format_cell(cell) == "+100.0 [+100.0, +100.0] p=0.25 (60 pairs, 3 seeds)"
