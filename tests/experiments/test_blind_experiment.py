"""The blind experiment's own pieces on constructed inputs: the manipulation checks, the logged
gripper accuracy, and the table rows (per-gripper, pooled, zero-shot, paired against ``none``)."""

from __future__ import annotations

import json

from experiments import blind, common


def test_manipulation_checks_pass_fail_and_not_measured():
    checks = {"padding_train_gripper_accuracy_max": 0.65, "control_lpa_max": 0.65}
    lines = blind.check_manipulation(checks, {"padding": [0.5, 0.6]}, {"none": [0.52], "padding": [0.9]})
    assert lines[0].startswith("PASS: padding's training gripper accuracy [0.5, 0.6]")
    assert lines[1].startswith("PASS: none's mean probe accuracy")
    assert lines[2].startswith("FAIL: padding's mean probe accuracy of the gripper type [0.9]")
    leak = blind.check_manipulation(checks, {"padding": [0.5, 0.97]}, {})
    assert leak[0].startswith("FAIL: padding's training gripper accuracy")
    assert leak[1] == "not measured: none's probe accuracy"


def test_the_amended_checks_test_the_reset_and_report_the_frame_fitted_ones():
    identical = {"grippers": ["a", "b"], "seeds": [0, 1], "identical": True, "differing": []}
    checks = {
        "padding_train_gripper_accuracy_max": 0.65,
        "control_lpa_max": 0.65,
        "frames_include_behaviour": True,
    }
    lines = blind.check_manipulation(
        {**checks, "reset_identity": identical}, {"padding": [0.99]}, {"none": [0.93]}
    )
    assert lines[0].startswith("PASS: a blind reset is the same observation for a, b on seeds [0, 1]")
    assert lines[1].startswith("reported: padding's training gripper accuracy [0.99]")
    assert lines[2].startswith("reported: none's mean probe accuracy of the gripper type [0.93]")
    leaked = {**identical, "identical": False, "differing": ["seed 0 b pixels.front"]}
    line = blind.check_manipulation({**checks, "reset_identity": leaked}, {}, {})[0]
    assert line.startswith("FAIL: a blind reset") and "seed 0 b pixels.front" in line


def test_reset_identity_in_the_simulator():
    got = blind.reset_identity("FlatRemote", ["robotiq_3f", "ur10_suction_cup"], "franka_panda", 32, [7])
    assert got["identical"], got["differing"]
    assert got["seeds"] == [7] and got["grippers"] == ["robotiq_3f", "ur10_suction_cup"]


def test_logged_gripper_accuracy_is_the_last_value(tmp_path):
    log = tmp_path / "train.log"
    log.write_text("step:5 loss:1.0 gripper_acc:0.250 x\nstep:10 loss:0.5 gripper_acc:0.875 lr:1e-4\n")
    assert blind.logged_gripper_accuracy(log) == 0.875
    log.write_text("step:5 loss:1.0\n")
    assert blind.logged_gripper_accuracy(log) is None
    assert blind.logged_gripper_accuracy(tmp_path / "missing.log") is None


def test_table_rows_pair_each_arm_with_none():
    cells = ("LowShelf__franka_panda__franka_hand", "LowShelf__franka_panda__ur10_suction_cup")
    seeds = [0, 1]
    protocol = range(4)

    def arm(success_on: set[str]) -> tuple[list, list]:
        results, episodes = [], []
        for _ in seeds:
            episodes.append({c: {p: c in success_on for p in protocol} for c in cells})
            results.append({c: [c in success_on] * len(protocol) for c in cells})
        return results, episodes

    g_res, g_ep = arm(set(cells))  # gvla: both grippers succeed
    n_res, n_ep = arm({cells[0]})  # none: one strategy, the jaw's, for both
    results = {"trained": {"gvla": g_res, "none": n_res}, "zero_shot": {"gvla": g_res, "none": n_res}}
    episodes = {"trained": {"gvla": g_ep, "none": n_ep}, "zero_shot": {"gvla": g_ep, "none": n_ep}}
    analyses = {
        "gvla": [{"layers": [{"lpa": 0.9}, {"lpa": 1.0}], "capd": {"overall": 0.4}}] * 2,
        "none": [None, None],
    }
    columns, rows = blind.table_rows(
        ["gvla", "none"],
        "none",
        seeds,
        results,
        episodes,
        {"gvla": [0.9, 1.0], "none": [None, None]},
        analyses,
    )
    by = {r["label"]: r["cells"] for r in rows}
    assert by["none"]["SR franka_hand"]["k"] == 8 and by["none"]["SR ur10_suction_cup"]["k"] == 0
    assert by["gvla"]["SR trained"]["k"] == 16 and by["none"]["SR trained"]["n"] == 16
    delta = by["gvla"]["Δ trained vs none"]
    assert delta["diff"] == 50.0 and delta["n_pairs"] == 16 and delta["n_training_seeds"] == 2
    assert "Δ trained vs none" not in by["none"]
    assert (
        by["gvla"]["LPA (mean over layers)"]["mean"] == 0.95 and by["none"]["LPA (mean over layers)"] is None
    )
    assert by["gvla"]["CAPD"]["mean"] == 0.4
    assert columns[:3] == ["SR franka_hand", "SR ur10_suction_cup", "SR trained"]
    json.dumps(rows)  # the table's JSON takes it
    assert common.format_cell(delta).startswith("+50.0 [")


def test_reference_row_pairs_the_pooled_baseline_with_one_policy_per_gripper():
    cells = ("FlatRemote__franka_panda__robotiq_3f", "FlatRemote__franka_panda__ur10_suction_cup")
    seeds = [0, 1]
    protocol = range(5)
    # each gripper's own policy succeeds on 4 of 5 episodes; the pooled baseline on 1 of 5
    own = [{c: {p: p < 4 for p in protocol} for c in cells} for _ in seeds]
    pooled = [{c: {p: p < 1 for p in protocol} for c in cells} for _ in seeds]
    reference = {"cells": [{c: [p < 4 for p in protocol] for c in cells} for _ in seeds], "episodes": own}
    row = blind.reference_row("none", seeds, reference, pooled)
    assert row["label"] == "none, one gripper per policy (reference)"
    assert row["cells"]["SR robotiq_3f"]["k"] == 8 and row["cells"]["SR trained"]["n"] == 20
    delta = row["cells"]["Δ trained vs none"]
    assert delta["diff"] == 60.0 and delta["n_pairs"] == 20 and delta["n_training_seeds"] == 2
    # a missing run (a dry run) leaves the difference out instead of pairing what is there
    missing = blind.reference_row("none", seeds, {"cells": [None, None], "episodes": [None, None]}, pooled)
    assert missing["cells"]["SR trained"] is None and missing["cells"]["Δ trained vs none"] is None


def test_the_preregistration_is_in_the_config():
    cfg = json.loads((common.CONFIG_DIR / "blind.json").read_text())
    pre = cfg["preregistered"]
    assert pre["manipulation_checks"]["padding_train_gripper_accuracy_max"] < 1
    assert any("paired difference" in e for e in pre["expected_signature"])
    assert cfg["arms"] == ["gvla", "none", "language", "padding"] and cfg["baseline"] == "none"
    assert pre["manipulation_checks"]["reset_identity_seeds"] and pre["manipulation_checks"]["amended"]
