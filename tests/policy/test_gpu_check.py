"""bench/gpu_check.py at tiny size on the CPU: the code that runs full size on a GPU, end to end."""

from __future__ import annotations

import dataclasses
import gc
import json
import math
import os
import subprocess
import sys
import time
import weakref
from pathlib import Path

import pytest
import torch

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "bench" / "gpu_check.py"
if str(SCRIPT.parent) not in sys.path:
    sys.path.insert(0, str(SCRIPT.parent))

import bench_policy  # noqa: E402
import gpu_check  # noqa: E402

#: the smallest check that still runs every phase (seconds on a CPU)
TINY = (
    "--size=tiny",
    "--device=cpu",
    "--train_batch=2",
    "--chunk_size=4",
    "--image_size=32",
    "--num_inference_steps=2",
    "--train_warmup=1",
    "--chunk_warmup=1",
    "--threads=1",
)


@pytest.fixture(autouse=True)
def one_torch_thread():
    """One torch thread for the in-process checks: on a busy 2-core machine, OpenMP's second
    thread waits on the first and a tiny step takes ten times longer (the subprocess passes
    --threads=1)."""
    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


def tiny_config(**overrides) -> gpu_check.GPUCheckConfig:
    args = dict(
        size="tiny",
        device="cpu",
        train_batch=2,
        chunk_size=4,
        image_size=32,
        num_inference_steps=2,
        train_warmup=1,
        chunk_warmup=1,
        train_rounds=2,
        chunk_rounds=2,
    )
    return gpu_check.GPUCheckConfig(**{**args, **overrides})


@pytest.fixture
def built(monkeypatch) -> list[weakref.ref]:
    """Weak references to every policy gpu_check builds (to check that a backbone's check frees them)."""
    real = gpu_check.build_pair
    refs: list[weakref.ref] = []

    def build_pair(*args, **kwargs):
        gvla, base, img = real(*args, **kwargs)
        refs.extend([weakref.ref(gvla), weakref.ref(base)])
        return gvla, base, img

    monkeypatch.setattr(gpu_check, "build_pair", build_pair)
    return refs


def run_script(*args: str, timeout: int = 300) -> subprocess.CompletedProcess:
    env = dict(os.environ, HF_HUB_OFFLINE="1", PYTHONWARNINGS="ignore")
    return subprocess.run(
        [sys.executable, str(SCRIPT), *args],
        capture_output=True,
        text=True,
        env=env,
        timeout=timeout,
        cwd=ROOT,
    )


def _positive(value) -> bool:
    return isinstance(value, float) and math.isfinite(value) and value > 0


def test_tiny_cpu_run_measures_every_policy(tmp_path):
    out = tmp_path / "gpu_check.json"
    proc = run_script(*TINY, "--train_rounds=2", "--chunk_rounds=3", f"--json={out}")
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    result = json.loads(out.read_text())
    assert result["finished"] is True
    rows = {r["policy"]: r for r in result["rows"]}
    assert list(rows) == ["pi05", "gvla-pi05", "pi0", "gvla-pi0"]
    for name, row in rows.items():
        for key in ("train_step_ms_p50", "train_step_ms_p90", "chunk_ms_p50", "chunk_ms_p90"):
            assert _positive(row[key]), (name, key, row[key])
        assert row["chunk_ms_p90"] >= row["chunk_ms_p50"]
        assert (row["size"], row["device"], row["precision"]) == ("tiny", "cpu", "fp32")
        assert row["train_rounds"] == 2 and row["chunk_rounds"] == 3
        for key in ("train_overhead_pct", "chunk_overhead_pct", "train_noise_pct", "chunk_noise_pct"):
            value = row[key]
            if name.startswith("gvla-"):
                assert isinstance(value, float) and math.isfinite(value), (name, key, value)
            else:
                assert value is None, (name, key, value)  # the backbone is the reference
    for backbone in ("pi05", "pi0"):  # GVLA = its backbone + its own (few) parameters
        assert rows[f"gvla-{backbone}"]["params"] > rows[backbone]["params"] > 0
    assert all(p["status"] == "ok" for p in result["phases"]), result["phases"]
    machine = result["machine"]
    assert machine["torch_version"] == torch.__version__ and machine["gpu"] is None
    assert machine["cpu_model"] and len(machine["load_average"]) == 3
    assert set(result["full_size_flop_estimate"]) == {"pi05", "pi0"}
    # the table (one line per policy) and the progress lines with their elapsed time
    lines = proc.stdout.splitlines()
    header = next(i for i, line in enumerate(lines) if line.startswith("| policy |"))
    table = [line.split("|")[1].strip() for line in lines[header + 2 : header + 6]]
    assert table == ["pi05", "gvla-pi05", "pi0", "gvla-pi0"]
    assert any(line.startswith("[") and " s] pi0: action chunk phase ok" in line for line in lines)
    assert "total wall time" in proc.stdout


@pytest.mark.skipif(torch.cuda.is_available(), reason="checks the refusal on a machine without CUDA")
def test_cuda_without_cuda_fails_in_one_line_before_building(tmp_path):
    out = tmp_path / "never.json"
    start = time.perf_counter()
    proc = run_script("--device=cuda", f"--json={out}")
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("gpu_check: error: --device=cuda"), proc.stderr
    assert "--device=cpu --size=tiny" in lines[0]
    assert proc.stdout == "" and not out.exists()  # nothing built, nothing written
    assert time.perf_counter() - start < 60


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (("--size=huge",), "--size='huge': valid: full, tiny"),
        (("--backbones=[pi05,pi1]",), "--backbones=pi05,pi1: give one or more of pi05, pi0, each once"),
        (("--backbones=pi0,pi0",), "--backbones=pi0,pi0: give one or more of pi05, pi0, each once"),
        (("--precision=fp16",), "--precision='fp16': valid: bf16, fp32_autocast, fp32"),
        (("--size=full", "--device=cpu"), "--size=full needs --device=cuda"),
        (("--size=tiny", "--device=cpu", "--train_rounds=0"), "--train_rounds=0: give a positive number"),
        (("--train_batch=abc",), "--train_batch: Couldn't parse 'abc' into an int"),
    ],
)
def test_bad_options_give_one_line_and_build_nothing(args, expected, capsys, monkeypatch):
    def no_build(*_, **__):
        raise AssertionError("built a policy despite a bad option")

    monkeypatch.setattr(gpu_check, "build_pair", no_build)
    assert gpu_check.main(list(args)) == 2
    captured = capsys.readouterr()
    assert captured.out == ""
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"gpu_check: error: {expected}"), captured.err


@pytest.mark.parametrize(
    "args", [["--backbones=pi05,pi0"], ["--backbones=[pi05,pi0]"], ["--backbones", "pi05", "pi0"]]
)
def test_backbones_take_the_projects_list_forms(args):
    cfg = gpu_check.parse_config(
        gpu_check.GPUCheckConfig, [*args, "--size", "tiny", "--device=cpu"], prog="t"
    )
    assert list(cfg.backbones) == ["pi05", "pi0"] and (cfg.size, cfg.device) == ("tiny", "cpu")
    assert cfg.resolved_precision == "fp32"


def test_help_lists_every_field_with_its_help_line(capsys):
    from draccus.wrappers.docstring import get_attribute_docstring, get_preferred_help_text

    with pytest.raises(SystemExit) as done:
        gpu_check.main(["--help"])
    assert done.value.code == 0
    out = "".join(capsys.readouterr().out.split())  # argparse wraps its help text at any space
    for f in dataclasses.fields(gpu_check.GPUCheckConfig):
        text = get_preferred_help_text(get_attribute_docstring(gpu_check.GPUCheckConfig, f.name))
        assert text and f"--{f.name}" in out and "".join(text.split()) in out, f.name


def test_backbone_shares_gvla_weights_and_its_step_leaves_gvla_parts_alone():
    cfg = tiny_config()
    gvla, base, img = gpu_check.build_pair(cfg, "pi05", "fp32")
    assert img == 32 and base.model is gvla.model
    assert base.config.gripper_tokenizer == "none" and gvla.config.gripper_tokenizer == "gvla"
    assert {id(p) for p in base.parameters()} < {id(p) for p in gvla.parameters()}
    lang = gvla.config.resolved_tokenizer_max_length
    batch = bench_policy.make_batch(2, 4, lang, img=img)
    opt = bench_policy.make_optimizer(gvla.get_optim_params())
    runners = {
        "base": bench_policy.Runner(base, batch, batch, opt),
        "gvla": bench_policy.Runner(gvla, batch, batch, opt),
    }
    own = [p.detach().clone() for p in gvla.gripper_parameters()]
    weight = gvla.model.action_out_proj.weight
    before = weight.detach().clone()
    runners["base"].train_step()  # pi0.5's step: the backbone moves, GVLA's own parts do not
    assert not torch.equal(weight, before)
    assert all(torch.equal(a, b) for a, b in zip(own, gvla.gripper_parameters(), strict=True))
    runners["gvla"].train_step()
    assert any(not torch.equal(a, b) for a, b in zip(own, gvla.gripper_parameters(), strict=True))


@pytest.mark.parametrize(
    ("precision", "vlm_dtype"), [("bf16", torch.bfloat16), ("fp32_autocast", torch.float32)]
)
def test_precision_sets_lerobots_weight_dtype(precision, vlm_dtype):
    gvla, _, _ = gpu_check.build_pair(tiny_config(), "pi0", precision)
    pgwe = gvla.model.paligemma_with_expert
    assert pgwe.paligemma.model.language_model.layers[0].mlp.up_proj.weight.dtype == vlm_dtype
    assert pgwe.gemma_expert.model.layers[0].mlp.up_proj.weight.dtype == vlm_dtype
    # LeRobot keeps the vision path in float32 for dtype=bfloat16; GVLA's own parts stay float32
    assert next(pgwe.paligemma.model.vision_tower.parameters()).dtype == torch.float32
    assert all(p.dtype == torch.float32 for p in gvla.gripper_parameters())


def test_a_phase_stops_at_its_deadline_and_says_so(built):
    cfg = tiny_config(
        train_rounds=100_000, chunk_rounds=100_000, train_warmup=0, train_share=0.4, noise_floor=False
    )
    budget = gpu_check.Budget(total_s=4.0, reserve_s=0.0, start=time.perf_counter())
    deadline = budget.share(1)
    rows, phases = gpu_check.check_backbone(cfg, "pi05", "fp32", budget, deadline)
    by_name = {p.name: p for p in phases}
    assert by_name["build"].status == "ok"
    for name in ("train", "chunk"):
        phase = by_name[name]
        assert phase.status == "stopped" and 1 <= phase.rounds < 100_000, phase
        assert f"{name}: stopped by the budget after {phase.rounds} of 100000 rounds" in rows[1]["notes"]
    # a round started before the deadline may finish after it: seconds, not the run's minutes
    assert budget.elapsed() < 4.0 + 10.0
    assert rows[1]["train_noise_pct"] is None and rows[1]["train_overhead_pct"] is not None
    gc.collect()  # the policies do not outlive their check: the next backbone needs the memory
    assert len(built) == 2 and all(ref() is None for ref in built)


def test_out_of_memory_ends_its_phase_only(monkeypatch, built):
    real = bench_policy.Runner.train_step

    def train_step(self):
        if self.policy.config.gripper_tokenizer == "gvla":
            raise torch.cuda.OutOfMemoryError("CUDA out of memory. Tried to allocate 20.00 GiB")
        real(self)

    monkeypatch.setattr(bench_policy.Runner, "train_step", train_step)
    cfg = tiny_config(noise_floor=False)
    budget = gpu_check.Budget(total_s=120.0, reserve_s=0.0, start=time.perf_counter())
    rows, phases = gpu_check.check_backbone(cfg, "pi0", "fp32", budget, budget.share(1))
    by_name = {p.name: p for p in phases}
    assert by_name["train"].status == "oom" and "in gvla" in by_name["train"].detail
    assert by_name["chunk"].status == "ok"  # the next phase still ran
    assert _positive(rows[1]["chunk_ms_p50"]) and rows[1]["train_step_ms_p50"] is None
    assert "train: OOM in gvla" in rows[1]["notes"]
    assert "train: OOM" in gpu_check.table(rows)
    gc.collect()  # nor after an out-of-memory error (whose frames held the failed step's tensors)
    assert len(built) == 2 and all(ref() is None for ref in built)


def test_percentile_interpolates_between_ranks():
    assert gpu_check.percentile([5.0, 1.0, 3.0, 2.0, 4.0], 50) == 3.0
    assert gpu_check.percentile([1.0, 2.0, 3.0, 4.0, 5.0], 90) == pytest.approx(4.6)
    assert gpu_check.percentile([7.0], 90) == 7.0


def test_bench_policy_prints_the_full_size_chunk_overhead_as_an_estimate(capsys, monkeypatch, tmp_path):
    out = tmp_path / "bench.json"
    argv = ["bench_policy.py", "--backbone=pi0", "--train_batch=2", "--repeats=1", "--infer_repeats=1"]
    argv += ["--malloc=default", f"--threads={torch.get_num_threads()}", f"--json={out}"]
    monkeypatch.setattr(sys, "argv", argv)
    assert bench_policy.main() in (0, 3)  # 3: one round is too noisy to report the tiny overhead
    est = json.loads(out.read_text())["full_size_estimate"]
    line = next(x for x in capsys.readouterr().out.splitlines() if x.startswith("full size action chunk"))
    assert "estimate (no GPU run)" in line and f"~{est['chunk_pct']:+.2f} %" in line
    # the FLOP model: a fraction of the tiny size's fixed per-step cost (docs/policy.md)
    assert 1.0 < est["chunk_pct"] < 2.0
