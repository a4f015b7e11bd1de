"""The experiment drivers (``experiments/``): numbers of the table writer, resumable steps, every
driver's plan at every scale, and every driver end to end at ``--scale=smoke``.

The end-to-end tests share one step store (module fixture), so the training dataset and the runs
that two experiments have in common (e.g. tiny GVLA on pi0.5, seed 0) are made once; each driver
is then run a second time and must skip every step.
"""

from __future__ import annotations

import json
import math
import shutil
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from experiments import adaptation, blind, common, probing, table2, table3, table4  # noqa: E402

DRIVERS = {
    "table2": table2,
    "table3": table3,
    "table4": table4,
    "probing": probing,
    "adaptation": adaptation,
    "blind": blind,
}


# --- numbers -------------------------------------------------------------------------------------------


def test_sr_cell_is_the_wilson_interval_of_k_over_n():
    cell = common.sr_cell(3, 10)
    assert cell["k"] == 3 and cell["n"] == 10 and cell["rate"] == pytest.approx(0.3)
    # Wilson score interval of 3/10 at 95 %: [0.1078, 0.6032]
    assert cell["ci95"] == pytest.approx([0.10779, 0.60322], abs=1e-4)
    assert common.sr_cell(0, 5)["ci95"][0] == 0.0 and common.sr_cell(5, 5)["ci95"][1] == 1.0


def test_pool_sr_pools_episodes_over_seeds_and_filters_cells():
    runs = [
        {
            "FlatCan__franka_panda__franka_hand": [True, False],
            "FlatCan__franka_panda__ur10_suction_cup": [True, True],
        },
        {
            "FlatCan__franka_panda__franka_hand": [True, True],
            "FlatCan__franka_panda__ur10_suction_cup": [False, False],
        },
        None,  # a seed of a dry run
    ]
    cell = common.pool_sr(runs)
    assert (cell["k"], cell["n"]) == (5, 8) and cell["per_seed"] == [0.75, 0.5]
    jaw = common.pool_sr(runs, lambda name: name.endswith("franka_hand"))
    assert (jaw["k"], jaw["n"]) == (3, 4)
    assert common.pool_sr([None, None]) is None


def test_mean_cell_and_write_table(tmp_path):
    m = common.mean_cell([1.0, 2.0, 3.0, None])
    assert m["mean"] == 2.0 and m["std"] == pytest.approx(1.0) and m["n"] == 3
    table = {
        "title": "known input",
        "columns": ["SR", "PE", "note"],
        "rows": [
            {"label": "a", "cells": {"SR": common.sr_cell(3, 10), "PE": m, "note": "not available: x"}},
            {"label": "b", "cells": {"SR": common.sr_cell(10, 10), "PE": 0.5}},
            {"label": "c", "cells": {"PE": common.mean_cell([80.0, 84.1, 77.2])}},
        ],
        "paper": {"a (paper)": {"PE": 0.032}},
    }
    paths = common.write_table(tmp_path, "t", table)
    md = paths["md"].read_text()
    assert "| a | 30.0 [10.8, 60.3] (3/10) | 2.000 ± 1.000 (3 seeds) | not available: x |" in md
    assert "| b | 100.0 [72.2, 100.0] (10/10) | 0.5 | - |" in md
    assert "| c | - | 80.4 ± 3.5 (3 seeds) | - |" in md  # a percentage: one decimal
    assert "| a (paper) | - | 0.032 | - |" in md
    assert json.loads(paths["json"].read_text())["rows"][0]["cells"]["SR"]["k"] == 3
    assert paths["png"].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# --- steps ---------------------------------------------------------------------------------------------

WRITE = "import sys, pathlib; p = pathlib.Path(sys.argv[-1].split('=', 1)[1]); p.mkdir(parents=True); (p / 'x').write_text('1')"


def test_runner_skips_finished_steps_and_reports_failures(tmp_path):
    r1 = common.Runner(out=tmp_path / "out", store=tmp_path / "store")
    folder = r1.step("misc", "write", sys.executable, ["-c", WRITE], "--out")
    assert (folder / "x").read_text() == "1" and r1.records[0]["status"] == "ran"
    assert folder.with_suffix(".log").is_file() and folder.with_suffix(".done.json").is_file()
    r2 = common.Runner(out=tmp_path / "out", store=tmp_path / "store")
    assert (
        r2.step("misc", "again", sys.executable, ["-c", WRITE], "--out") == folder
    )  # same command, same folder
    assert r2.records[0]["status"] == "skipped"  # the script would fail: its folder exists
    with pytest.raises(common.ExperimentError, match=r"(?s)step misc 'boom' failed \(exit 3\).*went wrong"):
        r2.step("misc", "boom", sys.executable, ["-c", "print('went wrong'); raise SystemExit(3)"], "--out")
    assert not any(
        p.name.endswith(".done.json") and "boom" in p.read_text() for p in (tmp_path / "store/misc").iterdir()
    )


def _held(lock: Path):
    """Hold ``lock`` as another experiment running that step would (returns the open file)."""
    import fcntl

    lock.parent.mkdir(parents=True, exist_ok=True)
    fh = lock.open("a")
    fcntl.flock(fh, fcntl.LOCK_EX)
    return fh


def test_a_step_another_process_runs_is_waited_for_not_run_twice(tmp_path):
    import fcntl
    import threading

    planned = common.Runner(out=tmp_path / "out", store=tmp_path / "store", dry_run=True)
    folder = planned.step("misc", "write", sys.executable, ["-c", WRITE], "--out")
    runner = common.Runner(out=tmp_path / "out", store=tmp_path / "store")
    with _held(folder.with_suffix(".lock")) as held:
        waiter = threading.Thread(
            target=runner.step, args=("misc", "write", sys.executable, ["-c", WRITE], "--out")
        )
        waiter.start()
        waiter.join(timeout=1.0)
        assert waiter.is_alive() and not folder.exists()  # waiting, not running it
        folder.with_suffix(".done.json").write_text(json.dumps({"wall_s": 7.0}))  # the other one finishes
        fcntl.flock(held, fcntl.LOCK_UN)
    waiter.join(timeout=30)
    assert not waiter.is_alive()
    assert runner.records[0]["status"] == "skipped" and runner.records[0]["wall_s"] == 7.0
    assert not folder.exists()  # its script never ran here


#: copies ``--src``'s ``x`` into its own output folder: fails unless the step that writes ``--src`` ran first
COPY = (
    "import sys, pathlib; a = dict(x.split('=', 1) for x in sys.argv[1:]); p = pathlib.Path(a['--out']); "
    "p.mkdir(parents=True); (p / 'x').write_text((pathlib.Path(a['--src']) / 'x').read_text() + '+')"
)


def test_a_busy_step_and_its_readers_are_left_for_later_and_the_rest_runs(tmp_path):
    planned = common.Runner(out=tmp_path / "out", store=tmp_path / "store", dry_run=True)
    busy = planned.step("misc", "busy", sys.executable, ["-c", WRITE], "--out")
    held = _held(busy.with_suffix(".lock"))
    try:
        runner = common.Runner(out=tmp_path / "out", store=tmp_path / "store", busy="later")
        assert runner.step("misc", "busy", sys.executable, ["-c", WRITE], "--out") == busy
        reader = runner.step("misc", "reader", sys.executable, ["-c", COPY, f"--src={busy}"], "--out")
        other = runner.step("misc", "other", sys.executable, ["-c", WRITE, "--other"], "--out")
    finally:
        held.close()
    assert [r["status"] for r in runner.records] == ["deferred", "deferred", "ran"]
    assert runner.deferred == [busy, reader] and runner.incomplete
    assert not busy.exists() and not reader.exists() and (other / "x").read_text() == "1"
    assert not runner.ready(busy) and runner.ready(other)
    with pytest.raises(common.ExperimentError, match=r"busy='soon': valid: later, wait"):
        common.Runner(out=tmp_path / "out", store=tmp_path / "store", busy="soon")


def test_a_second_pass_waits_for_the_deferred_steps_then_writes_the_table(tmp_path, capsys):
    """The driver's own entry point (main_wrapper): pass 1 runs what is free, pass 2 waits for the
    step the other process holds, runs it (the other one gave up) and its reader, then the table."""
    import threading

    store, out = tmp_path / "store", tmp_path / "out"
    busy = common.Runner(out=out, store=store, dry_run=True).step(
        "misc", "busy", sys.executable, ["-c", WRITE], "--out"
    )

    def driver(argv):
        args = common.parse_args("table3", "", argv)
        cfg, runner, seeds = common.setup("table3", args)
        first = runner.step("misc", "busy", sys.executable, ["-c", WRITE], "--out")
        second = runner.step("misc", "reader", sys.executable, ["-c", COPY, f"--src={first}"], "--out")
        runner.step("misc", "other", sys.executable, ["-c", WRITE, "--other"], "--out")
        value = (second / "x").read_text() if runner.ready(second) else None
        table = {"title": "t", "columns": ["x"], "rows": [{"label": "r", "cells": {"x": value}}]}
        common.finish(runner, "t", table, cfg, seeds)

    held = _held(busy.with_suffix(".lock"))
    codes = []
    thread = threading.Thread(
        target=lambda: codes.append(
            common.main_wrapper(driver, ["--scale=smoke", f"--out={out}", f"--store={store}"])
        )
    )
    thread.start()
    try:
        deadline = time.time() + 120
        while not (out / "run.json").is_file() and time.time() < deadline:  # pass 1 wrote its summary
            time.sleep(0.1)
        first = json.loads((out / "run.json").read_text())
        assert first["counts"] == {"deferred": 2, "ran": 1}, first["counts"]
        thread.join(timeout=2.0)
        assert thread.is_alive() and not busy.exists() and not (out / "t.json").exists()  # waiting
    finally:
        held.close()  # the other process stopped without finishing the step
    thread.join(timeout=120)
    assert not thread.is_alive() and codes == [0]
    second = json.loads((out / "run.json").read_text())
    assert [(s["label"], s["status"]) for s in second["steps"]] == [
        ("busy", "ran"),
        ("reader", "ran"),
        ("other", "skipped"),
    ]
    assert json.loads((out / "t.json").read_text())["rows"][0]["cells"]["x"] == "1+"
    assert "second pass" in capsys.readouterr().out


def test_a_finished_training_without_its_marker_is_recovered_not_rerun(tmp_path):
    runner = common.Runner(out=tmp_path / "out", store=tmp_path / "store")
    args = ["--policy.type=gvla", "--steps=2"]
    planned = common.Runner(out=tmp_path / "out", store=tmp_path / "store", dry_run=True)
    folder = planned.step("train", "t", "lerobot-train", args, "--output_dir")
    ckpt = folder / "checkpoints" / "000002" / "pretrained_model"
    ckpt.mkdir(parents=True)
    (ckpt / "model.safetensors").write_bytes(b"")
    (folder / "checkpoints" / "last").symlink_to("000002")
    runner.step("train", "t", "lerobot-train", args, "--output_dir")  # lerobot-train would refuse the folder
    assert runner.records[0]["status"] == "recovered"
    partial = common.Runner(out=tmp_path / "out", store=tmp_path / "store", dry_run=True)
    partial.step("train", "u", "lerobot-train", ["--policy.type=gvla", "--steps=4"], "--output_dir")
    assert partial.records[0]["status"] == "planned"


def test_bad_input_is_refused_before_any_step(tmp_path, capsys):
    base = [f"--out={tmp_path / 'o'}", f"--store={tmp_path / 's'}"]
    assert table2.main(["--scale=huge", *base]) == 2
    assert "--scale='huge' is not a scale; valid: smoke, mini, full" in capsys.readouterr().err
    assert table2.main(["--scale=smoke", "--seeds=a,b", *base]) == 2
    assert "--seeds='a,b'" in capsys.readouterr().err
    assert table2.main(["--scale=smoke", "--backbones=pi05,pi9", *base]) == 2
    assert "--backbones ['pi9']: valid: pi05, pi0" in capsys.readouterr().err
    assert table3.main(["--scale=smoke", f"--dataset={tmp_path}", *base]) == 2
    assert "not a LeRobot dataset folder" in capsys.readouterr().err
    assert table2.main(["--scale=smoke", "--steps=0", *base]) == 2
    assert "--steps=0: must be a positive number" in capsys.readouterr().err
    assert not (tmp_path / "s").exists()


def test_steps_override_sets_the_budget_and_the_curve(tmp_path):
    """``--steps`` changes every from-scratch run's budget (its checkpoints stay 4 apart at mini)
    and ``--learning_curve`` plans one evaluation per intermediate checkpoint."""
    flags = ["--scale=mini", "--seeds=0", "--backbones=pi05", "--steps=3000", "--learning_curve", "--dry_run"]
    table = table2.run([*flags, f"--out={tmp_path / 'o'}", f"--store={tmp_path / 's'}"])
    steps = json.loads((tmp_path / "o" / "run.json").read_text())["steps"]
    trains = [s for s in steps if s["kind"] == "train"]
    assert len(trains) == 2 and all(
        "--steps=3000" in s["args"] and "--save_freq=750" in s["args"] for s in trains
    )
    curve = [common._arg_value(s["args"], "--policy.path") for s in steps if "@ step" in s["label"]]
    assert [p.split("/checkpoints/")[1] for p in curve] == [
        f"{n:06d}/pretrained_model" for n in (750, 1500, 2250)
    ] * 2
    assert "curve" in table


# --- plans at every scale --------------------------------------------------------------------------------

#: steps of each driver's plan at mini scale with 3 seeds (datasets + per-seed train / eval / analyze)
MINI_STEPS = {
    "table2": 1 + 2 * 2 * 3 * 2,  # data; 2 backbones x 2 arms x 3 seeds x (train, eval)
    "table3": 2 + 4 * 2 * 3 * 2,  # data + held-out; 4 tokenizers x +-MoA x 3 seeds x (train, analyze)
    # data, held-out, adaptation data; 8 arms (7 ablations + none) x 3 seeds x (train, analyze, adapt,
    # eval); the 0-step reference: 7 GVLA arms x 3 seeds x (lr-0 step, eval) + none x 3 seeds x eval
    "table4": 3 + 8 * 3 * 4 + 7 * 3 * 2 + 3,
    "probing": 2
    + (3 + 1) * 3 * 2
    + 4 * 3 * 3,  # 3 tokenizers + no-MoA x (train, analyze); 4 layers x (train, analyze, eval)
    # data; 2 base arms x 3 seeds; 3 scenarios x (data + 2 arms x 3 seeds x (adapt, eval));
    # zero-shot: 2 base arms x 3 seeds x eval on the novel object variant
    "adaptation": 1 + 2 * 3 + 3 * (1 + 2 * 3 * 2) + 2 * 3,
    # blind data + blind held-out; 4 arms x 3 seeds x (train, eval trained, eval zero-shot, analyze)
    "blind": 2 + 4 * 3 * 4,
}


@pytest.fixture(scope="module")
def gvla_config():
    from lerobot_gvla.configuration_gvla import GVLAConfig

    return GVLAConfig


@pytest.mark.parametrize("scale", ["mini", "full"])
@pytest.mark.parametrize("name", list(DRIVERS))
def test_plans_use_valid_policy_flags_and_separate_seeds(name, scale, tmp_path, gvla_config):
    """Every step of every driver at mini and full scale: the lerobot-train policy flags parse into
    the policy's config, training seeds are --seeds and evaluation uses the protocol's start seed."""
    import draccus

    runner_out = tmp_path / "out"
    DRIVERS[name].run(
        [f"--scale={scale}", "--seeds=0,1,2", f"--out={runner_out}", f"--store={tmp_path / 's'}", "--dry_run"]
    )
    steps = json.loads((runner_out / "run.json").read_text())["steps"]
    assert all(s["status"] == "planned" for s in steps)
    if scale == "mini":
        assert len(steps) == MINI_STEPS[name]
    kinds = {s["kind"] for s in steps}
    assert {"train"} <= kinds
    for s in steps:
        args = s["args"]
        if s["kind"] == "train":
            assert common._arg_value(args, "--seed") in {"0", "1", "2"}
            policy = [
                "--" + a.removeprefix("--policy.")
                for a in args
                if a.startswith("--policy.") and not a.startswith(("--policy.type=", "--policy.init_from="))
            ]
            cfg = draccus.parse(config_class=gvla_config, args=policy)
            if common._arg_value(args, "--policy.init_from") is None:  # else copied from the source
                assert cfg.backbone_size == ("full" if scale == "full" else "tiny")
                if scale == "full":
                    assert cfg.pretrained_backbone in ("lerobot/pi05_base", "lerobot/pi0_base")
        elif s["kind"] == "eval":
            assert common._arg_value(args, "--seed") == "1000"


def test_table4_plans_the_adaptation_and_the_0_step_reference(tmp_path):
    """Table 4's adaptation steps at smoke scale (planned, not run; the run is the slow smoke): the
    GVLA arm adapts only the gripper parts of the held-out jaw from its base checkpoint, once for
    real and once with lr 0 for one step (the adapted initialisation), the agnostic arm fully."""
    out = tmp_path / "out"
    DRIVERS["table4"].run(["--scale=smoke", f"--out={out}", f"--store={tmp_path / 's'}", "--dry_run"])
    steps = json.loads((out / "run.json").read_text())["steps"]
    adapt = {s["label"]: s["args"] for s in steps if s["kind"] == "train" and "robotiq_2f85" in s["label"]}
    assert sorted(adapt) == [
        "GVLA (full) -> robotiq_2f85 seed 0",
        "GVLA (full) -> robotiq_2f85 seed 0 (0 steps)",
        "none (gripper-agnostic) -> robotiq_2f85 seed 0",
    ]
    base = {s["label"]: s["dir"] for s in steps if s["kind"] == "train" and "->" not in s["label"]}
    for label in ("GVLA (full) -> robotiq_2f85 seed 0", "GVLA (full) -> robotiq_2f85 seed 0 (0 steps)"):
        args = adapt[label]
        assert "--policy.train_mode=gripper" in args and "--policy.adapt_instances=[robotiq_2f85]" in args
        assert common._arg_value(args, "--policy.init_from").startswith(base["GVLA (full) seed 0"])
    zero = adapt["GVLA (full) -> robotiq_2f85 seed 0 (0 steps)"]
    assert "--policy.optimizer_lr=0.0" in zero and "--steps=1" in zero
    assert "--policy.optimizer_lr=0.0" not in adapt["GVLA (full) -> robotiq_2f85 seed 0"]
    assert "--policy.train_mode=full" in adapt["none (gripper-agnostic) -> robotiq_2f85 seed 0"]
    evals = [s["label"] for s in steps if s["kind"] == "eval"]
    assert any("0 steps" in label for label in evals)


# --- every driver end to end at smoke scale ------------------------------------------------------------------


@pytest.fixture(scope="module")
def smoke(tmp_path_factory):
    """A step store shared by the drivers' smoke runs, and a runner of one driver (twice)."""
    root = tmp_path_factory.mktemp("experiments")

    def run_twice(name: str, *extra: str) -> tuple[Path, dict]:
        out = root / "_".join([name, *(e.strip("-") for e in extra)])
        argv = ["--scale=smoke", f"--out={out}", f"--store={root / 'store'}", *extra]
        DRIVERS[name].run(argv)
        first = json.loads((out / "run.json").read_text())
        DRIVERS[name].run(argv)
        second = json.loads((out / "run.json").read_text())
        assert second["counts"] == {"skipped": len(first["steps"])}, second["counts"]
        return out, first

    return run_twice


#: Why five of the six smoke runs are slow-marked: each step is a console script whose start-up
#: alone (torch, LeRobot, MuJoCo) takes 10-30 s on a shared 2-core machine, so the five drivers' 22
#: steps take about 7 minutes (table4's alone about 3). The default run keeps table2 (generate,
#: train, eval, analyze, resume, the per-strategy table from the benchmark's traces); what table4
#: adds is covered faster elsewhere: adapting through lerobot-train with init_from /
#: adapt_instances / train_mode=gripper (tests/policy/test_gvla_lerobot_train.py), the adapted
#: initialisation's rows (tests/policy/test_gvla_faithful_adaptation.py), and its 0-step and
#: adaptation steps' flags (the plan tests above, at mini and full scale). The blind driver's
#: table and checks are unit-tested in test_blind_experiment.py. ``pytest -m slow
#: tests/experiments`` runs the other five.
SLOW_NOTE = "table3 / table4 / probing / adaptation / blind end to end"


def _table(out: Path, name: str) -> dict:
    for ext in ("json", "md", "png"):
        assert (out / f"{name}.{ext}").is_file(), f"{name}.{ext} missing"
    return json.loads((out / f"{name}.json").read_text())


def _rows(table: dict) -> dict:
    return {r["label"]: r["cells"] for r in table["rows"]}


def test_table2_smoke(smoke):
    out, first = smoke("table2")
    rows = _rows(_table(out, "table2"))
    assert list(rows) == ["GVLA-pi0.5", "pi0.5"]
    for cells in rows.values():
        assert cells["Flat"]["n"] == 2 and cells["Stacked"] is None  # 1 episode x 2 grippers, FlatCan only
        assert cells["type:parallel_jaw"]["n"] == 1 and cells["type:suction"]["n"] == 1
        assert 0.0 <= cells["Flat"]["ci95"][0] <= cells["Flat"]["ci95"][1] <= 1.0
    assert [s["kind"] for s in first["steps"]] == ["generate", "train", "eval", "train", "eval"]
    # which contact mode lifted the object, per cell, from the benchmark's episode traces
    strategies = json.loads((out / "table2.json").read_text())["strategies"]
    assert set(strategies) == {"GVLA-pi0.5", "pi0.5"}
    for cells in strategies.values():
        assert len(cells) == 2 and all(sum(c.values()) == 1 for c in cells.values())
        assert set().union(*cells.values()) <= {"none", "pinch", "suction", "envelop", "single_contact"}


def test_table2_learning_curve_evaluates_each_saved_checkpoint(smoke):
    """Smoke saves a checkpoint at steps 1 and 2: the curve re-uses the runs and their final
    evaluations from the store and adds one evaluation of each run's step-1 checkpoint."""
    out, first = smoke("table2", "--learning_curve")
    curve = _table(out, "table2_curve")
    assert curve["columns"] == ["step 1", "step 2"]
    rows = _rows(curve)
    assert list(rows) == ["GVLA-pi0.5", "pi0.5"] and all(
        c["n"] == 2 for r in rows.values() for c in r.values()
    )
    assert [s["kind"] for s in first["steps"]] == [
        "generate",
        "train",
        "eval",
        "eval",
        "train",
        "eval",
        "eval",
    ]
    extra = [s for s in first["steps"] if "@ step" in s["label"]]
    assert [s["label"] for s in extra] == ["GVLA-pi0.5 seed 0 @ step 1", "pi0.5 seed 0 @ step 1"]
    assert all(
        "/checkpoints/000001/pretrained_model" in common._arg_value(s["args"], "--policy.path") for s in extra
    )
    # the final column is the table's own evaluation, not a second one
    last = rows["pi0.5"]["step 2"]
    assert last.pop("per_seed") == [last["k"] / last["n"]]
    assert last == _rows(_table(out, "table2"))["pi0.5"]["Flat"]


def test_checkpoint_steps_follow_save_freq():
    cfg = {"steps": 800, "checkpoints_per_run": 4}
    assert common.checkpoint_steps(cfg) == [200, 400, 600, 800]
    assert common.checkpoint_steps(cfg, steps=300) == [75, 150, 225, 300]
    assert common.checkpoint_steps({"steps": 10, "checkpoints_per_run": 3}) == [3, 6, 9, 10]
    last = Path("/s/train/abc") / common.CHECKPOINT
    assert common.intermediate_checkpoint(last, 200, 800) == Path(
        "/s/train/abc/checkpoints/000200/pretrained_model"
    )
    assert common.intermediate_checkpoint(last, 5, 2_000_000).parent.name == "0000005"


def test_curve_rows_pool_seeds_and_cells():
    runs = {
        200: [{"a": [True, False]}, {"a": [False], "b": [False]}],
        800: [{"a": [True, True]}, None],
    }
    columns, rows = table2.curve_rows({"GVLA": runs})
    assert columns == ["step 200", "step 800"]
    cells = rows[0]["cells"]
    assert (cells["step 200"]["k"], cells["step 200"]["n"]) == (1, 4)
    assert (cells["step 800"]["k"], cells["step 800"]["n"]) == (2, 2)
    assert cells["step 200"]["per_seed"] == [0.5, 0.0]  # one rate per seed that was evaluated


@pytest.mark.slow  # see SLOW_NOTE
def test_table3_smoke(smoke):
    out, _ = smoke("table3")
    rows = _rows(_table(out, "table3"))
    assert list(rows) == ["gvla + MoA", "gvla no MoA", "mlp + MoA", "mlp no MoA"]
    for label in rows:
        assert rows[label]["PE"]["n"] == 1 and math.isfinite(rows[label]["PE"]["mean"])
    assert (out / "heatmaps" / "gvla_with_MoA_seed0.png").is_file()


@pytest.mark.slow  # see SLOW_NOTE
def test_table4_smoke(smoke):
    out, first = smoke("table4")
    rows = _rows(_table(out, "table4"))
    assert list(rows) == ["GVLA (full)", "none (gripper-agnostic)"]
    for cells in rows.values():
        assert cells["adapt SR robotiq_2f85"]["n"] == 1 and math.isfinite(cells["PE"]["mean"])
        assert cells["0-step SR robotiq_2f85"]["n"] == 1
    adapt = {s["label"]: s for s in first["steps"] if s["kind"] == "train" and "robotiq_2f85" in s["label"]}
    assert sorted(adapt) == [
        "GVLA (full) -> robotiq_2f85 seed 0",
        "GVLA (full) -> robotiq_2f85 seed 0 (0 steps)",
        "none (gripper-agnostic) -> robotiq_2f85 seed 0",
    ]
    gvla = [
        adapt["GVLA (full) -> robotiq_2f85 seed 0"],
        adapt["GVLA (full) -> robotiq_2f85 seed 0 (0 steps)"],
    ]
    assert all("--policy.train_mode=gripper" in s["args"] for s in gvla)
    assert all("--policy.adapt_instances=[robotiq_2f85]" in s["args"] for s in gvla)
    zero = adapt["GVLA (full) -> robotiq_2f85 seed 0 (0 steps)"]["args"]
    assert "--policy.optimizer_lr=0.0" in zero and "--steps=1" in zero
    assert "--policy.train_mode=full" in adapt["none (gripper-agnostic) -> robotiq_2f85 seed 0"]["args"]
    # the 0-step checkpoint is the adapted initialisation: every weight the base's, the new jaw's
    # prompt rows the trained jaw's (franka_hand: the only parallel jaw trained)
    import torch
    from safetensors.torch import load_file

    base_dir = next(Path(s["dir"]) for s in first["steps"] if s["label"] == "GVLA (full) seed 0")
    base_model = base_dir / "checkpoints" / "last" / "pretrained_model"
    zero_model = Path(adapt["GVLA (full) -> robotiq_2f85 seed 0 (0 steps)"]["dir"]) / "checkpoints" / "last"
    base = load_file(base_model / "model.safetensors")
    init = load_file(zero_model / "pretrained_model" / "model.safetensors")
    vocab = json.loads((base_model / "config.json").read_text())["gripper_vocabulary"]["instance"]
    assert base.keys() == init.keys()
    [prompts] = [k for k in base if k.endswith("instance_prompts")]
    jaw, new = vocab.index("franka_hand"), vocab.index("robotiq_2f85")
    assert torch.equal(init[prompts][new], base[prompts][jaw])
    assert not torch.equal(base[prompts][new], base[prompts][jaw])  # it was not that row before
    rest = torch.cat([init[prompts][:new], init[prompts][new + 1 :]])
    assert torch.equal(rest, torch.cat([base[prompts][:new], base[prompts][new + 1 :]]))
    assert all(torch.equal(init[k], base[k]) for k in base if k != prompts)
    # the contact mode of each adapted rollout, read from the benchmark's traces
    strategies = json.loads((out / "table4.json").read_text())["strategies"]
    assert set(strategies) == {"GVLA (full)", "none (gripper-agnostic)"}
    for cells in strategies.values():
        assert list(cells) == ["FlatCan__franka_panda__robotiq_2f85"]
        assert [sum(c.values()) for c in cells.values()] == [1]


@pytest.mark.slow  # see SLOW_NOTE
def test_probing_smoke(smoke):
    out, _ = smoke("probing")
    lpa = _rows(_table(out, "probing_lpa"))
    assert list(lpa) == ["gvla", "noise"] and {"vlm.0", "vlm.1", "expert.0", "expert.1"} <= set(lpa["gvla"])
    stype_table = _table(out, "probing_stype")
    stype = _rows(stype_table)
    assert set(stype) == {"gvla", "noise", "gvla no MoA"} and set(stype["gvla no MoA"]) == {
        "expert.0",
        "expert.1",
    }
    means = {k: v["mean"] for k, v in stype["gvla no MoA"].items()}
    chosen = int(max(means, key=means.get).split(".")[1])
    assert f"the MoA layer chosen by the no-MoA S_type: expert.{chosen}" in stype_table["notes"]
    _table(out, "probing_gcs")
    moa = _rows(_table(out, "probing_moa_layer"))  # smoke: the last layer only (the default placement)
    assert list(moa) == ["MoA at expert.1" + (" (chosen)" if chosen == 1 else "")]
    assert next(iter(moa.values()))["SR"]["n"] == 2


@pytest.mark.slow  # see SLOW_NOTE
def test_adaptation_smoke(smoke):
    out, first = smoke("adaptation")
    rows = _rows(_table(out, "adaptation"))
    assert list(rows) == ["unseen_gripper (StackTop: robotiq_2f85)", "zero-shot novel objects"]
    unseen = rows["unseen_gripper (StackTop: robotiq_2f85)"]
    assert unseen["GVLA"]["n"] == 1 and unseen["gripper-agnostic (none)"]["n"] == 1
    novel = rows["zero-shot novel objects"]
    assert novel["GVLA"]["n"] == 2 and novel["gripper-agnostic (none)"]["n"] == 2  # 2 grippers x 1 episode
    evals = {s["label"]: s["args"] for s in first["steps"] if s["kind"] == "eval"}
    assert "--env.variant=novel" in evals["gvla novel seed 0"]
    adapted = {s["label"]: s["args"] for s in first["steps"] if s["kind"] == "train" and "->" in s["label"]}
    assert "--policy.adapt_instances=[robotiq_2f85]" in adapted["gvla -> unseen_gripper seed 0"]
    assert not any(a.startswith("--policy.adapt_instances") for a in adapted["none -> unseen_gripper seed 0"])
    strategies = json.loads((out / "adaptation.json").read_text())["strategies"]
    assert set(strategies) == {
        "GVLA -> unseen_gripper",
        "gripper-agnostic (none) -> unseen_gripper",
        "GVLA novel objects",
        "gripper-agnostic (none) novel objects",
    }
    assert sum(strategies["GVLA novel objects"]["FlatCan__franka_panda__franka_hand"].values()) == 1


def test_an_interrupted_training_resumes_from_its_last_checkpoint(smoke, tmp_path):
    """A training folder with a checkpoint short of its steps (here: table2's finished 2-step run,
    copied to the folder of the same command with 3 steps) resumes with lerobot-train --resume."""
    out, _ = smoke("table2")
    step = next(s for s in json.loads((out / "run.json").read_text())["steps"] if s["kind"] == "train")
    args = [a if not a.startswith("--steps=") else "--steps=3" for a in step["args"]]
    store = Path(json.loads((out / "run.json").read_text())["store"])
    target = common.Runner(out=tmp_path, store=store, dry_run=True).step(
        "train", "t", "lerobot-train", args, "--output_dir"
    )
    shutil.copytree(step["dir"], target, symlinks=True)
    runner = common.Runner(out=tmp_path, store=store)
    runner.step("train", "resumed", "lerobot-train", args, "--output_dir")
    assert runner.records[0]["status"] == "ran"
    assert "--resume=true" in target.with_suffix(".log").read_text()
    assert (target / "checkpoints" / "last").resolve().name == "000003"
    assert (target / "checkpoints" / "000002").is_dir()  # the copied checkpoint it resumed from


def test_an_existing_dataset_replaces_generation(tmp_path):
    data = tmp_path / "my_dataset"
    (data / "meta").mkdir(parents=True)
    (data / "meta" / "info.json").write_text("{}")  # the driver only checks the folder's layout
    out = tmp_path / "out"
    table2.run(
        [
            "--scale=smoke",
            f"--dataset={data}",
            "--dataset_repo_id=me/data",
            f"--out={out}",
            f"--store={tmp_path / 's'}",
            "--dry_run",
        ]
    )
    steps = json.loads((out / "run.json").read_text())["steps"]
    assert [s["kind"] for s in steps] == ["train", "eval", "train", "eval"]
    train = steps[0]["args"]
    assert f"--dataset.root={data}" in train and "--dataset.repo_id=me/data" in train


def test_only_experiments_that_evaluate_name_the_evaluation_seeds(tmp_path):
    def last_note(driver, name):
        return driver.run(
            [
                "--scale=mini",
                "--seeds=0",
                "--dry_run",
                f"--out={tmp_path / name}",
                f"--store={tmp_path / 's'}",
            ]
        )["notes"][-1]

    assert "evaluation: miga-benchmark protocol seeds from --seed=1000" in last_note(table2, "t2")
    assert last_note(table3, "t3") == "scale mini, training seeds [0]"  # analyses only


@pytest.mark.slow  # see SLOW_NOTE
def test_blind_smoke(smoke):
    out, first = smoke("blind")
    table = _table(out, "blind")
    rows = _rows(table)
    assert list(rows) == ["gvla", "none"]  # the smoke scale's arms
    for cells in rows.values():
        assert cells["SR trained"]["n"] == 2 and cells["SR zero-shot"]["n"] == 2
    assert rows["gvla"]["Δ trained vs none"]["n_pairs"] == 2
    generate = [s for s in first["steps"] if s["kind"] == "generate"]
    assert generate and all("--hide_gripper=true" in s["args"] for s in generate)
    evals = [s for s in first["steps"] if s["kind"] == "eval"]
    assert evals and all("--env.hide_gripper=true" in s["args"] for s in evals)
    assert table["preregistered"]["written"].startswith("2026-12-25")
