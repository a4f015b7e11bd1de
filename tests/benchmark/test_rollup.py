"""Roll-ups of a constructed eval_info with known counts: rates, Wilson intervals, Table 2, files."""

from __future__ import annotations

import json
import math

import pytest

from lerobot_gvla.benchmark.protocol import BenchmarkError
from lerobot_gvla.benchmark.rollup import markdown, rollup, wilson_interval, write_rollup


def _eval_info(counts: dict[str, tuple[int, int]]) -> dict:
    per_task = [
        {"task_group": g, "task_id": 0, "metrics": {"successes": [True] * s + [False] * (n - s)}}
        for g, (s, n) in counts.items()
    ]
    return {"per_task": per_task, "per_group": {}, "overall": {}}


COUNTS = {
    "FlatCase__franka_panda__franka_hand": (2, 10),  # flat, parallel_jaw
    "FlatCase__franka_panda__cobot_pump": (8, 10),  # flat, suction
    "FlatCan__ur10__robotiq_2f85": (5, 10),  # flat, parallel_jaw
    "StackTop__franka_panda__franka_hand": (10, 10),  # stacked, parallel_jaw
    "WallSlot__ur10__ur10_suction_cup": (0, 4),  # constrained, suction
}


def test_wilson_interval_known_values():
    lo, hi = wilson_interval(8, 10)
    assert lo == pytest.approx(0.4902, abs=1e-4) and hi == pytest.approx(0.9433, abs=1e-4)
    lo, hi = wilson_interval(0, 4)
    assert lo == 0.0 and hi == pytest.approx(0.4899, abs=1e-4)
    lo, hi = wilson_interval(10, 10)
    assert hi == 1.0 and lo == pytest.approx(0.7225, abs=1e-4)
    assert all(math.isnan(x) for x in wilson_interval(0, 0))
    with pytest.raises(BenchmarkError, match="successes <= n"):
        wilson_interval(3, 2)


def test_rollup_counts_and_rates_per_level():
    r = rollup(_eval_info(COUNTS))
    assert r["overall"]["n"] == 44 and r["overall"]["successes"] == 25
    assert r["category"]["flat"]["successes"] == 15 and r["category"]["flat"]["n"] == 30
    assert r["gripper_type"]["parallel_jaw"]["success_rate"] == pytest.approx(17 / 30)
    assert r["gripper_type"]["suction"]["success_rate"] == pytest.approx(8 / 14)
    assert r["task"]["FlatCase"]["success_rate"] == pytest.approx(0.5)
    assert r["platform"]["ur10"]["n"] == 14
    assert r["category_x_gripper_type"]["flat/parallel_jaw"]["success_rate"] == pytest.approx(7 / 20)
    assert r["category_x_gripper_type"]["flat/suction"]["ci95"] == pytest.approx(list(wilson_interval(8, 10)))
    rows = r["table2"]["rows"]
    assert list(rows) == ["parallel_jaw", "suction", "all"]
    # Avg is the mean of the category rates (the paper's Avg.), not the pooled rate
    assert rows["parallel_jaw"]["avg"] == pytest.approx((7 / 20 + 1.0) / 2)
    assert rows["all"]["avg"] == pytest.approx((15 / 30 + 10 / 10 + 0 / 4) / 3)
    assert rows["all"]["pooled"]["success_rate"] == pytest.approx(25 / 44)
    assert rows["suction"]["semantic"] is None


def test_bad_eval_info_is_refused_with_the_reason():
    with pytest.raises(BenchmarkError, match="no 'per_task'"):
        rollup({"overall": {}} | {"per_task": None})
    with pytest.raises(BenchmarkError, match="unknown task 'NoTask'"):
        rollup(_eval_info({"NoTask__franka_panda__franka_hand": (1, 1)}))
    with pytest.raises(BenchmarkError, match="unknown gripper instance"):
        rollup(_eval_info({"FlatCase__franka_panda__no_gripper": (1, 1)}))
    with pytest.raises(BenchmarkError, match="no evaluated episode"):
        rollup(_eval_info({"FlatCase__franka_panda__franka_hand": (0, 0)}))


def test_markdown_png_and_eval_info_are_written(tmp_path):
    path = tmp_path / "eval_info.json"
    path.write_text(json.dumps(_eval_info(COUNTS)))
    r = write_rollup(path)
    md = (tmp_path / "benchmark.md").read_text()
    assert "| Gripper type | Flat | Stacked | Constrained | Semantic | Avg | Pooled |" in md
    assert "| suction | 57.1 [" not in md  # per-category cells, not the pooled rate, under Flat
    assert "| suction | 80.0 [49.0, 94.3] (n=10) | - | 0.0 [0.0, 49.0] (n=4) | - | 40.0 |" in md
    assert md == markdown(r)
    png = (tmp_path / "benchmark.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 5000
    assert json.loads((tmp_path / "benchmark.json").read_text())["overall"]["n"] == 44
    assert json.loads(path.read_text())["miga_benchmark"]["overall"]["successes"] == 25
    with pytest.raises(BenchmarkError, match="no such eval_info.json"):
        write_rollup(tmp_path / "missing" / "eval_info.json")
