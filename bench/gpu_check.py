"""GPU check: full-size pi0.5 / pi0 and GVLA on one CUDA device, within a fixed wall-time budget.

For each backbone (``--backbones``, pi0.5 then pi0 by default) it builds GVLA and its backbone from
random weights (no hub download) and measures, in one run:

* the training step (forward + backward + AdamW step; batch ``--train_batch`` = 32, two 224 px
  cameras, gradient checkpointing): median and p90 time, and the peak memory of each policy's step
  (``torch.cuda.max_memory_allocated``, reset before each policy's step);
* the action-chunk latency (``predict_action_chunk`` at batch 1: the prefix once, then
  ``--num_inference_steps`` = 10 denoising steps; ``torch.cuda.synchronize`` after each call):
  p50 / p90 over the timed calls, after warm-up;
* GVLA's overhead over its backbone, as ``bench/bench_policy.py`` measures it: GVLA and the backbone
  run interleaved (one call of each per round, the order cycling through every permutation) and the
  overhead is the median of the per-round GVLA / backbone ratios; a second runner of the backbone in
  the same rounds gives the noise floor (A/A).

The backbone is GVLA with ``gripper_tokenizer=none``, which computes exactly what LeRobot's pi0 /
pi0.5 computes. It shares GVLA's backbone weights and one AdamW (its steps leave GVLA's own
parameters without gradients, which AdamW skips): two full-size copies of the weights, gradients and
optimizer states would not fit next to each other on an 80 GB GPU. So each policy's peak memory
includes GVLA's own parameters (< 0.5 % of the backbone's) in both rows.

Precision (``--precision``; default ``bf16`` on CUDA, ``fp32`` on the CPU):

* ``bf16`` is LeRobot's ``dtype=bfloat16``: the backbone's weights, and so their gradients and AdamW
  states, in bfloat16 except the vision tower, projector and norms (float32), with bfloat16
  autocast around the forward passes, which is what ``lerobot-train`` does for that dtype;
* ``fp32_autocast``: float32 master weights and AdamW states, bfloat16 autocast (about twice the
  memory of ``bf16``: may not fit at batch 32 on 80 GB);
* ``fp32``: no autocast.

The run has a wall-time budget (``--budget_s``, 8 minutes): each backbone gets an equal share of
what is left, split between its build, its training phase and its action-chunk phase; a phase
stops at the end of the round in which its time runs out, and the table says so. A CUDA
out-of-memory error ends only its phase, and the table says so. Progress lines carry the elapsed
time. The JSON (``--json``) is rewritten after every phase, so a run killed from outside keeps what
it measured.

    python bench/gpu_check.py --json outputs/gpu_check.json              # on a GPU machine
    python bench/gpu_check.py --size tiny --device cpu                   # the same code, CPU-sized

Exit status: 0, 1 when a phase failed with an error other than out-of-memory, 2 for unusable
options (one line on stderr, before anything is built).
"""

from __future__ import annotations

import contextlib
import gc
import json
import math
import os
import statistics
import sys
import time
import traceback
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path

os.environ.setdefault("HF_HUB_OFFLINE", "1")

import torch

from miga_cli import ConfigError, Names, parse_config

# LeRobot, GVLA and bench_policy (which imports them) are imported inside the functions that use
# them, once the options are checked: a bad option fails in seconds, with one line on stderr.


def _process_age_s() -> float:
    """Seconds since this process started (Linux), so that the budget covers the imports too."""
    try:
        after_name = Path("/proc/self/stat").read_text().rsplit(")", 1)[1].split()
        start_s = int(after_name[19]) / os.sysconf("SC_CLK_TCK")  # field 22: start time after boot
        return max(float(Path("/proc/uptime").read_text().split()[0]) - start_s, 0.0)
    except (OSError, ValueError, IndexError):
        return 0.0


T0 = time.perf_counter() - _process_age_s()

SIZES = ("full", "tiny")
DEVICES = ("cuda", "cpu")
BACKBONES = ("pi05", "pi0")
PRECISIONS = {
    "bf16": "bf16 weights + AdamW states (vision, norms fp32), bf16 autocast",
    "fp32_autocast": "fp32 weights + AdamW states, bf16 autocast",
    "fp32": "fp32, no autocast",
}
# the table's dtype column: what is stored in which precision, and whether autocast runs
DTYPE_LABELS = {
    "bf16": "bf16 weights+AdamW, autocast",
    "fp32_autocast": "fp32 master, bf16 autocast",
    "fp32": "fp32",
}
GIB = 1024**3


@dataclass
class GPUCheckConfig:
    # model size: full (LeRobot's PaliGemma 2B + Gemma 300M expert, 4.1 B parameters) or tiny (CPU-sized)
    size: str = "full"
    # cuda (the current CUDA device) or cpu; full size needs cuda
    device: str = "cuda"
    # the backbones to check, in this order: --backbones=pi05,pi0 (or [pi05,pi0], or pi05 pi0)
    backbones: Names = field(default_factory=lambda: Names(BACKBONES))
    # bf16 (LeRobot's dtype=bfloat16), fp32_autocast or fp32; None: bf16 on cuda, fp32 on cpu
    precision: str | None = None
    # training batch size
    train_batch: int = 32
    # camera image side in pixels (two cameras); None: the size's native resolution (224 full, 64 tiny)
    image_size: int | None = None
    # actions per chunk; None: the policy's default (50)
    chunk_size: int | None = None
    # denoising steps per action chunk
    num_inference_steps: int = 10
    # gradient checkpointing in the training step
    gradient_checkpointing: bool = True
    # untimed training steps per policy before timing (the optimizer's state, kernel selection)
    train_warmup: int = 2
    # timed rounds of training steps (one step of each policy per round), fewer if the budget runs out
    train_rounds: int = 20
    # untimed action chunks per policy before timing
    chunk_warmup: int = 3
    # timed rounds of action chunks, fewer if the budget runs out
    chunk_rounds: int = 50
    # also run a second copy of the backbone in every round: the noise floor of the overhead (A/A)
    noise_floor: bool = True
    # wall-time budget of the whole run in seconds, imports included
    budget_s: float = 480.0
    # seconds of the budget kept back when planning the phases (a phase's last round may run past its end)
    reserve_s: float = 30.0
    # share of each backbone's time left after its build that goes to training (the chunks get the rest)
    train_share: float = 0.7
    # CPU threads for torch (None: torch's default)
    threads: int | None = None
    # also write the results to this JSON file
    json: str | None = None

    def __post_init__(self) -> None:
        for name, valid in (("size", SIZES), ("device", DEVICES)):
            if getattr(self, name) not in valid:
                raise ValueError(f"--{name}={getattr(self, name)!r}: valid: {', '.join(valid)}")
        self.backbones = Names(self.backbones)
        wrong = [b for b in self.backbones if b not in BACKBONES]
        if not self.backbones or wrong or len(set(self.backbones)) != len(self.backbones):
            raise ValueError(
                f"--backbones={','.join(self.backbones)}: give one or more of {', '.join(BACKBONES)}, "
                "each once, e.g. --backbones=pi05,pi0"
            )
        if self.precision is not None and self.precision not in PRECISIONS:
            raise ValueError(f"--precision={self.precision!r}: valid: {', '.join(PRECISIONS)} (or unset)")
        for name in ("train_batch", "num_inference_steps", "train_rounds", "chunk_rounds"):
            if getattr(self, name) < 1:
                raise ValueError(f"--{name}={getattr(self, name)}: give a positive number")
        for name in ("train_warmup", "chunk_warmup"):
            if getattr(self, name) < 0:
                raise ValueError(f"--{name}={getattr(self, name)}: give 0 or more")
        if self.image_size is not None and self.image_size < 16:
            raise ValueError(f"--image_size={self.image_size}: give 16 pixels or more (or leave it unset)")
        if self.chunk_size is not None and self.chunk_size < 1:
            raise ValueError(f"--chunk_size={self.chunk_size}: give a positive number (or leave it unset)")
        if not 0.0 < self.train_share < 1.0:
            raise ValueError(f"--train_share={self.train_share}: give a share between 0 and 1")
        if self.budget_s <= 0 or not 0 <= self.reserve_s < self.budget_s:
            raise ValueError(
                f"--budget_s={self.budget_s:g} --reserve_s={self.reserve_s:g}: give a positive budget and "
                "a reserve from 0 up to (not including) the budget"
            )
        if self.threads is not None and self.threads < 1:
            raise ValueError(f"--threads={self.threads}: give a positive number (or leave it unset)")
        if self.size == "full" and self.device == "cpu":
            raise ValueError(
                "--size=full needs --device=cuda (4.1 B parameters per backbone); on the CPU use --size=tiny"
            )

    @property
    def resolved_precision(self) -> str:
        return self.precision or ("bf16" if self.device == "cuda" else "fp32")


class OptionError(ValueError):
    """Options this machine cannot run: reported as one line, exit status 2."""


def check_options(cfg: GPUCheckConfig) -> str:
    """What the values alone cannot tell (``__post_init__`` checked those): does this machine run
    them? Called before anything is built; returns the precision to use."""
    if cfg.device == "cuda" and not torch.cuda.is_available():
        raise OptionError(
            f"--device=cuda but torch finds no CUDA device (torch {torch.__version__}, built for CUDA "
            f"{torch.version.cuda or 'none'}); run this on a GPU machine, or use --device=cpu --size=tiny"
        )
    return cfg.resolved_precision


# --------------------------------------------------------------------------------------------------
# Clock and budget
# --------------------------------------------------------------------------------------------------
class Budget:
    """The run's wall-time budget, counted from the script's start."""

    def __init__(self, total_s: float, reserve_s: float, start: float = T0):
        self.start, self.total_s = start, total_s
        self.plan_end = start + total_s - reserve_s  # phases are planned to end here

    def elapsed(self) -> float:
        return time.perf_counter() - self.start

    def share(self, parts: int) -> float:
        """The deadline of the next of ``parts`` equal shares of the time still planned."""
        now = time.perf_counter()
        return now + max(self.plan_end - now, 0.0) / max(parts, 1)


def log(budget: Budget, message: str) -> None:
    print(f"[{budget.elapsed():6.1f} s] {message}", flush=True)


@dataclass
class Phase:
    """One phase of one backbone's check: its outcome and wall time."""

    backbone: str
    name: str  # build, train, chunk
    status: str = "ok"  # ok, stopped (budget), skipped (budget), oom, error
    detail: str = ""
    seconds: float = 0.0
    rounds: int = 0

    @property
    def summary(self) -> str:
        """One progress line: the outcome, the time, the rounds."""
        rounds = f", {self.rounds} rounds" if self.rounds else ""
        return f"{self.status} in {self.seconds:.1f} s{rounds}" + (f" ({self.detail})" if self.detail else "")

    @property
    def note(self) -> str:
        """The table's note: the build's time, the rounds timed, or what stopped the phase."""
        if self.status == "ok":
            return (
                f"build {self.seconds:.0f} s" if self.name == "build" else f"{self.name} {self.rounds} rounds"
            )
        label = {"stopped": "stopped by the budget", "oom": "OOM"}.get(self.status, self.status)
        return f"{self.name}: {label}" + (f" {self.detail}" if self.detail else "")


def percentile(values: Sequence[float], q: float) -> float:
    """The ``q``-th percentile (0-100) of ``values``, interpolating linearly between ranks."""
    ordered = sorted(values)
    if not ordered:
        return math.nan
    pos = (len(ordered) - 1) * q / 100.0
    lo, hi = math.floor(pos), math.ceil(pos)
    return ordered[lo] + (ordered[hi] - ordered[lo]) * (pos - lo)


# --------------------------------------------------------------------------------------------------
# Policies
# --------------------------------------------------------------------------------------------------
def build_pair(cfg: GPUCheckConfig, backbone: str, precision: str):
    """GVLA and its backbone (``gripper_tokenizer=none``) sharing one set of backbone weights."""
    from bench_policy import features
    from lerobot_gvla.configuration_gvla import GVLAConfig
    from lerobot_gvla.modeling_gvla import GVLAPolicy

    img = cfg.image_size or (224 if cfg.size == "full" else 64)
    inputs, outputs = features(img)
    common = dict(
        backbone=backbone,
        backbone_size=cfg.size,
        dtype="bfloat16" if precision == "bf16" else "float32",
        gradient_checkpointing=cfg.gradient_checkpointing,
        num_inference_steps=cfg.num_inference_steps,
        image_resolution=(img, img),
        device=cfg.device,
        input_features=inputs,
        output_features=outputs,
    )
    if cfg.chunk_size is not None:
        common.update(chunk_size=cfg.chunk_size, n_action_steps=cfg.chunk_size)
    torch.manual_seed(0)
    # Built on the device itself: random initialisation of 4 B parameters on the CPU takes minutes.
    with torch.device(cfg.device):
        gvla = GVLAPolicy(GVLAConfig(**common), load_pretrained_weights=False)
    with torch.device("meta"):  # no memory: its backbone is replaced by GVLA's next
        base = GVLAPolicy(
            GVLAConfig(**dict(common, input_features=dict(inputs), gripper_tokenizer="none")),
            load_pretrained_weights=False,
        )
    base.model = gvla.model
    left = [n for n, t in (*base.named_parameters(), *base.named_buffers()) if t.is_meta]
    if left:  # the backbone policy must be nothing but the shared backbone
        raise RuntimeError(f"the backbone policy kept tensors of its own: {left[:3]}")
    return gvla, base, img


def _free(device: str) -> None:
    gc.collect()
    if device == "cuda":
        torch.cuda.empty_cache()


def _oom_types() -> tuple[type[BaseException], ...]:
    return (torch.cuda.OutOfMemoryError,)


def check_backbone(cfg: GPUCheckConfig, backbone: str, precision: str, budget: Budget, deadline: float):
    """Build, train-step and action-chunk phases of one backbone; returns (rows, phases)."""
    from bench_policy import Runner, make_batch, make_optimizer, paired

    cuda = cfg.device == "cuda"
    phases = {name: Phase(backbone, name) for name in ("build", "train", "chunk")}
    rows = {
        name: {
            "policy": name if name == backbone else f"gvla-{backbone}",
            "backbone": backbone,
            "size": cfg.size,
            "device": cfg.device,
            "precision": precision,
            "params": None,
            "train_step_ms_p50": None,
            "train_step_ms_p90": None,
            "peak_gib": None,
            "chunk_ms_p50": None,
            "chunk_ms_p90": None,
            "train_overhead_pct": None,
            "chunk_overhead_pct": None,
            "train_noise_pct": None,
            "chunk_noise_pct": None,
            "train_rounds": 0,
            "chunk_rounds": 0,
        }
        for name in (backbone, "gvla")
    }
    names = {"backbone": backbone, "gvla": "gvla"}  # runner name -> row key

    def result():
        for key, row in rows.items():
            row["notes"] = "; ".join(p.note for p in phases.values() if p.note) if key == "gvla" else ""
        return [rows[backbone], rows["gvla"]], list(phases.values())

    # --- build ------------------------------------------------------------------------------------
    phase = phases["build"]
    if time.perf_counter() >= deadline:
        for p in phases.values():
            p.status, p.detail = "skipped", "for lack of budget"
        return result()
    t = time.perf_counter()
    try:
        gvla, base, img = build_pair(cfg, backbone, precision)
    except _oom_types() as err:
        phase.status, phase.detail = "oom", _first_line(err)
    except Exception as err:
        phase.status, phase.detail = "error", f"{type(err).__name__}: {_first_line(err)}"[:200]
        traceback.print_exc()
    phase.seconds = time.perf_counter() - t
    if phase.status != "ok":
        _free(cfg.device)
        for later in (phases["train"], phases["chunk"]):
            later.status, later.detail = "skipped", f"as the build failed ({phase.status})"
        log(budget, f"{backbone}: build {phase.summary}")
        return result()
    rows[backbone]["params"] = sum(p.numel() for p in base.parameters())
    rows["gvla"]["params"] = sum(p.numel() for p in gvla.parameters())
    log(
        budget,
        f"{backbone}: built GVLA + backbone ({cfg.size}, {rows[backbone]['params'] / 1e9:.3f} B + "
        f"{(rows['gvla']['params'] - rows[backbone]['params']) / 1e6:.2f} M parameters, {precision}) "
        f"in {phase.seconds:.1f} s",
    )

    lang = gvla.config.resolved_tokenizer_max_length
    chunk = gvla.config.chunk_size
    train_batch = _to(make_batch(cfg.train_batch, chunk, lang, seed=0, img=img), cfg.device)
    infer_batch = _to(make_batch(1, chunk, lang, seed=1, img=img), cfg.device)
    if precision == "fp32":
        autocast: Callable[[], contextlib.AbstractContextManager] = contextlib.nullcontext
    else:

        def autocast():
            return torch.autocast(device_type=cfg.device, dtype=torch.bfloat16)

    sync = torch.cuda.synchronize if cuda else None
    opt = make_optimizer(gvla.get_optim_params())  # a superset of the backbone's parameters
    runners = {
        "backbone": Runner(base, train_batch, infer_batch, opt, autocast, sync),
        "gvla": Runner(gvla, train_batch, infer_batch, opt, autocast, sync),
    }
    if cfg.noise_floor:  # the same policy again: what the clock alone makes of a zero difference
        runners["backbone_copy"] = Runner(base, train_batch, infer_batch, opt, autocast, sync)
    pair = ("backbone", "gvla")

    def warm_up(
        where: list[str], phase: Phase, phase_deadline: float, count: int, call: str, unit: str
    ) -> bool:
        """``count`` calls of each policy's ``call``; False (the phase stopped) if the deadline came first."""
        for i in range(count):
            if i and time.perf_counter() >= phase_deadline:
                phase.status, phase.detail = "stopped", f"in warm-up, after {i} of {count} {unit}"
                return False
            for name in pair:
                where[0] = name
                getattr(runners[name], call)()
        return True

    # --- training step -----------------------------------------------------------------------------
    def train_phase(where: list[str], phase: Phase, phase_deadline: float) -> None:
        if not warm_up(where, phase, phase_deadline, cfg.train_warmup, "train_step", "steps"):
            return
        for name in pair:  # peak memory of one steady-state step of each, reset in between
            where[0] = name
            # lerobot-train frees the gradients at the end of each step, before the next forward
            # (Runner frees them after the forward): the measured step starts without them too
            opt.zero_grad(set_to_none=True)
            if cuda:
                torch.cuda.reset_peak_memory_stats()
            runners[name].train_step()
            if cuda:
                rows[names[name]]["peak_gib"] = torch.cuda.max_memory_allocated() / GIB
        where[0] = "paired rounds"
        times = paired(runners, "train", cfg.train_rounds, 1, deadline=phase_deadline)
        _fill(rows, names, times, "train", phase, cfg.train_rounds)

    start = time.perf_counter()
    train_deadline = start + max(deadline - start, 0.0) * cfg.train_share
    _run_phase(phases["train"], train_phase, train_deadline, deadline, cuda)
    opt.zero_grad(set_to_none=True)  # the chunks need no gradients: free their memory
    _free(cfg.device)
    log(budget, f"{backbone}: training step phase {phases['train'].summary}")

    # --- action chunk ------------------------------------------------------------------------------
    def chunk_phase(where: list[str], phase: Phase, phase_deadline: float) -> None:
        if not warm_up(where, phase, phase_deadline, cfg.chunk_warmup, "chunk", "calls"):
            return
        where[0] = "paired rounds"
        times = paired(runners, "infer", cfg.chunk_rounds, 1, deadline=phase_deadline)
        _fill(rows, names, times, "chunk", phase, cfg.chunk_rounds)

    _run_phase(phases["chunk"], chunk_phase, deadline, deadline, cuda)
    log(budget, f"{backbone}: action chunk phase {phases['chunk'].summary}")
    return result()  # the policies go with this frame (run() collects them, hooks make cycles)


def _run_phase(
    phase: Phase,
    body: Callable[[list[str], Phase, float], None],
    phase_deadline: float,
    backbone_deadline: float,
    cuda: bool,
) -> None:
    """Run one timed phase; out-of-memory and other errors end the phase, not the run."""
    start = time.perf_counter()
    if start >= backbone_deadline:
        phase.status, phase.detail = "skipped", "for lack of budget"
        return
    where = ["backbone"]  # what was running when it failed: the body keeps it current
    failure = None
    try:
        body(where, phase, phase_deadline)
    except _oom_types() as err:
        failure = ("oom", _first_line(err))
    except Exception as err:  # a failure seen only on a GPU must not cost the rest of the run
        failure = ("error", f"{type(err).__name__}: {_first_line(err)}")
        traceback.print_exc()
    # (the exception and its frames, which hold the failed step's tensors, are released here)
    if failure is not None:
        peak = f", peak {torch.cuda.max_memory_allocated() / GIB:.1f} GiB" if cuda else ""
        phase.status, phase.detail = failure[0], f"in {where[0]}{peak}: {failure[1][:160]}"
    phase.seconds = time.perf_counter() - start


def _fill(rows: dict, names: dict, times: dict, kind: str, phase: Phase, wanted: int) -> None:
    """Medians / p90 of each policy's calls and the paired overheads, into the rows."""
    from bench_policy import summarize

    summary = summarize(times)
    done = len(times["backbone"])
    phase.rounds = done
    if done < wanted:
        phase.status, phase.detail = "stopped", f"after {done} of {wanted} rounds"
    field_ = "train_step_ms" if kind == "train" else "chunk_ms"
    for runner, key in names.items():
        wall = [t[0] * 1e3 for t in times[runner]]
        rows[key][f"{field_}_p50"] = statistics.median(wall)
        rows[key][f"{field_}_p90"] = percentile(wall, 90)
        rows[key][f"{kind}_rounds"] = done
    rows["gvla"][f"{kind}_overhead_pct"] = summary["wall_gvla_pct"]
    if "wall_backbone_copy_pct" in summary:
        rows["gvla"][f"{kind}_noise_pct"] = summary["wall_backbone_copy_pct"]


def _to(batch: dict, device: str) -> dict:
    return {k: v.to(device) for k, v in batch.items()}


def _first_line(err: BaseException) -> str:
    text = str(err).strip()
    return text.splitlines()[0] if text else type(err).__name__


# --------------------------------------------------------------------------------------------------
# Machine, table, JSON
# --------------------------------------------------------------------------------------------------
def machine_info(device: str) -> dict:
    """GPU name, CUDA / torch / LeRobot versions, CPU model and count, load average."""
    from importlib.metadata import PackageNotFoundError, version

    from bench_machine import cpu_model as read_cpu_model

    cpu_model = read_cpu_model()
    try:
        lerobot_version = version("lerobot")
    except PackageNotFoundError:
        lerobot_version = None
    info = {
        "gpu": None,
        "gpu_memory_gib": None,
        "cuda_version": torch.version.cuda,
        "torch_version": torch.__version__,
        "lerobot_version": lerobot_version,
        "cpu_model": cpu_model,
        "cpu_count": os.cpu_count(),
        "torch_threads": torch.get_num_threads(),
        "load_average": list(os.getloadavg()),
    }
    if device == "cuda":
        info["gpu"] = torch.cuda.get_device_name()
        info["gpu_memory_gib"] = (
            torch.cuda.get_device_properties(torch.cuda.current_device()).total_memory / GIB
        )
    return info


def _ms(value: float | None) -> str:
    return "-" if value is None else f"{value:.1f}"


def _pct(value: float | None) -> str:
    return "-" if value is None else f"{value:+.2f}"


def table(rows: list[dict]) -> str:
    """The results as a markdown table (one row per policy)."""
    head = (
        "| policy | size | device | dtype | train step p50 (ms) | peak (GiB) | chunk p50 / p90 (ms) "
        "| overhead train / chunk (%) | A/A noise train / chunk (%) | notes |"
    )
    lines = [head, "|" + "---|" * head.count(" | ") + "---|"]
    for r in rows:
        peak = "-" if r["peak_gib"] is None else f"{r['peak_gib']:.1f}"
        if r["device"] == "cpu":
            peak = "n/a (CPU)"
        overhead = noise = ""
        if r["policy"].startswith("gvla-"):
            overhead = f"{_pct(r['train_overhead_pct'])} / {_pct(r['chunk_overhead_pct'])}"
            noise = f"{_pct(r['train_noise_pct'])} / {_pct(r['chunk_noise_pct'])}"
        lines.append(
            f"| {r['policy']} | {r['size']} | {r['device']} | {DTYPE_LABELS[r['precision']]} "
            f"| {_ms(r['train_step_ms_p50'])} "
            f"| {peak} | {_ms(r['chunk_ms_p50'])} / {_ms(r['chunk_ms_p90'])} | {overhead} | {noise} "
            f"| {r.get('notes', '')} |"
        )
    return "\n".join(lines)


def write_json(path: str | None, payload: dict) -> None:
    if not path:
        return
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(out.suffix + ".tmp")
    tmp.write_text(json.dumps(payload, indent=2, allow_nan=False))
    tmp.replace(out)  # a reader never sees half a file


def _finite(obj):
    """``obj`` with non-finite floats as None (JSON has no NaN)."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: _finite(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_finite(v) for v in obj]
    return obj


# --------------------------------------------------------------------------------------------------
def run(cfg: GPUCheckConfig, precision: str) -> int:
    """The whole check: every backbone's phases, the table, the JSON; returns the exit status."""
    from bench_policy import full_size_estimate

    budget = Budget(cfg.budget_s, cfg.reserve_s)
    if cfg.threads is not None:
        torch.set_num_threads(cfg.threads)
    if cfg.device == "cuda":  # what lerobot-train sets
        torch.backends.cudnn.benchmark = True
        torch.backends.cuda.matmul.allow_tf32 = True
    machine = machine_info(cfg.device)
    log(
        budget,
        f"gpu check on {machine['gpu'] or machine['cpu_model']} (torch {machine['torch_version']}, "
        f"CUDA {machine['cuda_version']}); {cfg.size} size, {precision} ({PRECISIONS[precision]}), "
        f"budget {cfg.budget_s:g} s",
    )
    estimates = {b: full_size_estimate(b) for b in cfg.backbones}
    payload = {
        "machine": machine,
        "settings": {**asdict(cfg), "precision": precision, "precision_description": PRECISIONS[precision]},
        "rows": [],
        "phases": [],
        "full_size_flop_estimate": estimates,
        "budget_s": cfg.budget_s,
        "finished": False,
    }
    for i, backbone in enumerate(cfg.backbones):
        deadline = budget.share(len(cfg.backbones) - i)
        rows, phases = check_backbone(cfg, backbone, precision, budget, deadline)
        _free(cfg.device)  # the next backbone needs the memory
        payload["rows"] += rows
        payload["phases"] += [asdict(p) for p in phases]
        payload["elapsed_s"] = budget.elapsed()
        write_json(cfg.json, _finite(payload))

    payload["machine"]["load_average_after"] = list(os.getloadavg())
    payload["elapsed_s"] = budget.elapsed()
    payload["finished"] = True
    when = time.strftime("%Y-%m-%d %H:%M")
    print()
    print(
        f"# GPU check, {when}: {machine['gpu'] or machine['cpu_model']}, torch {machine['torch_version']}, "
        f"CUDA {machine['cuda_version']}; load average {machine['load_average'][0]:.2f} -> "
        f"{payload['machine']['load_average_after'][0]:.2f} on {machine['cpu_count']} CPUs"
    )
    print(
        f"precision {precision}: {PRECISIONS[precision]}; training batch {cfg.train_batch}, two cameras at "
        f"{cfg.image_size or (224 if cfg.size == 'full' else 64)} px, gradient checkpointing "
        f"{'on' if cfg.gradient_checkpointing else 'off'}, {cfg.num_inference_steps} denoising steps per chunk; "
        "overhead = median of per-round GVLA / backbone ratios (wall clock), A/A = the backbone vs itself"
    )
    print(table(payload["rows"]))
    for b, est in estimates.items():
        print(
            f"FLOP model at full size, {b}: training step ~{est['train_pct']:+.2f} %, action chunk "
            f"~{est['chunk_pct']:+.2f} % (estimate; the table above is the measurement)"
        )
    print(f"total wall time {budget.elapsed():.1f} s (budget {cfg.budget_s:g} s)")
    write_json(cfg.json, _finite(payload))
    if cfg.json:
        print(f"wrote {cfg.json}")
    return 1 if any(p["status"] == "error" for p in payload["phases"]) else 0


def main(argv: Sequence[str] | None = None) -> int:
    """Parse the options (a draccus config: ``--field=value``), check them, run; the exit status."""
    try:
        cfg = parse_config(GPUCheckConfig, argv, prog="gpu_check", description=__doc__.splitlines()[0])
        precision = check_options(cfg)
    except (ConfigError, OptionError) as err:
        print(f"gpu_check: error: {err}", file=sys.stderr)
        return 2
    return run(cfg, precision)


if __name__ == "__main__":
    sys.exit(main())
