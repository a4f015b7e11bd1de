"""What every experiment driver shares: scale presets, resumable steps, the project's commands, tables.

* **Scales** (``configs/scales.json``): ``smoke`` (seconds per step, a wiring check), ``mini`` (this
  2-core CPU machine: tiny backbone, one task, two grippers, 64 px), ``full`` (the paper's setting on
  a GPU: pi0.5 / pi0 at full size from a pretrained backbone, every benchmark task and gripper). An
  experiment's ``configs/<name>.json`` adds or overrides keys per scale.
* **Steps** (:class:`Runner`): each call of ``miga-generate`` / ``lerobot-train`` /
  ``miga-benchmark`` / ``gvla-analyze`` is one step whose output folder is named by a hash of its
  command line (``<store>/<kind>/<hash>``), so two experiments that need the same training run share
  it. A finished step leaves ``<hash>.done.json`` (the command, wall time) and ``<hash>.log``; a
  re-run skips it. An interrupted training resumes from its last checkpoint
  (``--resume=true``); an interrupted generation resumes its unfinished shards; an interrupted
  evaluation or analysis starts over. Two drivers may share a store: a step the other one is
  running waits until the end of the pass (``--busy=later``, the default), together with the steps
  that read its outputs, and a second pass then waits for it and writes the tables; ``--busy=wait``
  waits for each such step where it stands.
* **Tables** (:func:`write_table`): JSON + Markdown + PNG; success rates carry their pooled counts
  and 95 % Wilson intervals, metrics their mean and standard deviation over training seeds. An arm
  compared with its baseline also gets a paired-difference cell (:func:`paired_cell`,
  ``experiments/stats.py``): the two arms' episodes paired by (training seed, cell, protocol seed),
  a two-level bootstrap interval over training seeds and episodes, and a seed-level sign-flip p.

Seeds: ``--seeds`` are the *training* seeds (``lerobot-train --seed``, the network's init and batch
order). Evaluation always uses the benchmark protocol's episode seeds (``miga-benchmark``, start
seed ``--eval_seed``, reset seeds ``>= 2**31``), which no demonstration of ``miga-generate`` uses
and which nothing here tunes on.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
import os
import shutil
import subprocess
import sys
import time
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import draccus
from draccus.utils import DecodingError

from miga_cli import ConfigError, parse_config

EXPERIMENTS_DIR = Path(__file__).resolve().parent
CONFIG_DIR = EXPERIMENTS_DIR / "configs"
SCALES = ("smoke", "mini", "full")
BIN = Path(sys.executable).parent
CHECKPOINT = Path("checkpoints") / "last" / "pretrained_model"
DEFAULT_REPO_ID = "local/miga_exp"
#: what a step does when another process holds its lock: come back to it after the other steps, or wait
BUSY_MODES = ("later", "wait")


class ExperimentError(RuntimeError):
    """A driver's input is invalid or one of its steps failed (the message names which and why)."""


# --- configuration -----------------------------------------------------------------------------------


def _merge(base: dict[str, Any], over: Mapping[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for key, value in over.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), dict):
            out[key] = _merge(out[key], value)
        else:
            out[key] = value
    return out


def load_config(experiment: str, scale: str) -> dict[str, Any]:
    """The shared preset of ``scale`` merged with ``configs/<experiment>.json``'s section for it."""
    if scale not in SCALES:
        raise ExperimentError(f"--scale={scale!r} is not a scale; valid: {', '.join(SCALES)}")
    shared = json.loads((CONFIG_DIR / "scales.json").read_text())
    own = json.loads((CONFIG_DIR / f"{experiment}.json").read_text())
    cfg = _merge(shared["scales"][scale], own.get("scales", {}).get(scale, {}))
    cfg["scale"] = scale
    cfg["experiment"] = experiment
    cfg["description"] = own.get("description", "")
    return cfg


def parse_seeds(text: str) -> list[int]:
    """``"0,1,2"`` or ``"0-2"`` -> ``[0, 1, 2]`` (non-negative, distinct)."""
    try:
        if "-" in text and "," not in text:
            lo, hi = (int(x) for x in text.split("-"))
            seeds = list(range(lo, hi + 1))
        else:
            seeds = [int(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise ExperimentError(
            f"--seeds={text!r}: give comma-separated integers (0,1,2) or a range (0-2)"
        ) from None
    if not seeds or any(s < 0 for s in seeds) or len(set(seeds)) != len(seeds):
        raise ExperimentError(f"--seeds={text!r}: need at least one distinct non-negative training seed")
    return seeds


class Seeds(list[int]):
    """Training seeds, given as ``0,1,2``, a range ``0-2`` or draccus's ``[0,1,2]``."""


def _decode_seeds(raw: Any, path: Sequence[str]) -> Seeds:
    items = raw if isinstance(raw, list) else [raw]
    text = ",".join(str(item) for item in items)
    try:
        return Seeds(parse_seeds(text))
    except ExperimentError as err:
        raise DecodingError(path, str(err)) from None


draccus.decode.register(Seeds, _decode_seeds)
draccus.encode.register(Seeds, lambda value: list(value))


@dataclass
class DriverConfig:
    """The flags every experiment driver takes."""

    # one of smoke, mini, full
    scale: str = "mini"
    # training seeds, e.g. 0,1,2 or 0-2; None: the scale's
    seeds: Seeds | None = None
    # tables go here; None: outputs/experiments/<scale>/<experiment>
    out: Path | None = None
    # step outputs (datasets, checkpoints, evaluations), shared by the experiments; None:
    # outputs/experiments/<scale>/store
    store: Path | None = None
    # an existing MiGA training dataset folder (skips its generation)
    dataset: Path | None = None
    # repo id of --dataset / --heldout_dataset
    dataset_repo_id: str = DEFAULT_REPO_ID
    # an existing held-out split for PE / CAPD / probes
    heldout_dataset: Path | None = None
    # cpu / cuda; None: the scale's
    device: str | None = None
    # hub id or folder of a pi0.5 checkpoint (full scale)
    pretrained_pi05: str | None = None
    # hub id or folder of a pi0 checkpoint (full scale)
    pretrained_pi0: str | None = None
    # miga-benchmark's start seed (protocol seeds follow from it)
    eval_seed: int = 1000
    # training steps of every run trained from scratch (None: the scale's); its checkpoints stay
    # checkpoints_per_run apart. A budget study, e.g. table2 --steps=3000 --learning_curve
    steps: int | None = None
    # a step another process (a second driver on the same --store) is running: 'later' runs the other
    # steps first and waits for it in a second pass; 'wait' waits for it there and then
    busy: str = "later"
    # print the steps that would run, run nothing (a bare --dry_run means true)
    dry_run: bool = False


def parse_args[C: DriverConfig](
    experiment: str, doc: str, argv: Sequence[str] | None, config_class: type[C] = DriverConfig
) -> C:
    """A driver's command line as its config; a value it cannot take raises :class:`ExperimentError`."""
    try:
        return parse_config(config_class, argv, prog=f"python -m experiments.{experiment}", description=doc)
    except ConfigError as err:
        raise ExperimentError(str(err)) from None


def setup(experiment: str, args: DriverConfig) -> tuple[dict[str, Any], Runner, list[int]]:
    """The config, the runner and the training seeds of a parsed command line (input checked first)."""
    cfg = load_config(experiment, args.scale)
    if args.busy not in BUSY_MODES:
        raise ExperimentError(f"--busy={args.busy!r}: valid: {', '.join(BUSY_MODES)}")
    seeds = list(args.seeds) if args.seeds is not None else list(cfg["seeds"])
    if args.device:
        cfg["device"] = args.device
    if args.steps is not None:
        if args.steps < 1:
            raise ExperimentError(f"--steps={args.steps}: must be a positive number of training steps")
        cfg["steps"] = args.steps
    for backbone, value in (("pi05", args.pretrained_pi05), ("pi0", args.pretrained_pi0)):
        if value:
            cfg.setdefault("pretrained_backbone", {})[backbone] = value
    for flag, path in (("--dataset", args.dataset), ("--heldout_dataset", args.heldout_dataset)):
        if path is not None and not (Path(path) / "meta" / "info.json").is_file():
            raise ExperimentError(f"{flag}={path}: not a LeRobot dataset folder (no meta/info.json)")
    root = Path("outputs") / "experiments" / args.scale
    out = Path(args.out or root / experiment).resolve()
    store = Path(args.store or root / "store").resolve()
    cfg["eval_seed"] = args.eval_seed
    cfg["dataset_override"] = str(Path(args.dataset).resolve()) if args.dataset else None
    cfg["heldout_override"] = str(Path(args.heldout_dataset).resolve()) if args.heldout_dataset else None
    cfg["dataset_repo_id"] = args.dataset_repo_id
    runner = Runner(
        out=out, store=store, dry_run=args.dry_run, experiment=experiment, scale=args.scale, busy=args.busy
    )
    _STARTED.append(runner)
    return cfg, runner, seeds


#: the runners :func:`setup` made in this process, newest last: :func:`main_wrapper` reads whether
#: any of them left steps for a second pass
_STARTED: list[Runner] = []


# --- resumable steps ---------------------------------------------------------------------------------


def _tool(name: str) -> str:
    return shutil.which(name, path=str(BIN)) or shutil.which(name) or name


def _arg_value(args: Sequence[str], flag: str) -> str | None:
    for a in args:
        if a.startswith(flag + "="):
            return a.split("=", 1)[1]
    return None


class Runner:
    """Runs the steps of one experiment invocation, skipping those a previous invocation finished."""

    def __init__(
        self,
        out: Path,
        store: Path,
        dry_run: bool = False,
        experiment: str = "",
        scale: str = "",
        busy: str = "wait",
    ) -> None:
        if busy not in BUSY_MODES:
            raise ExperimentError(f"busy={busy!r}: valid: {', '.join(BUSY_MODES)}")
        self.out, self.store, self.dry_run, self.busy = Path(out), Path(store), dry_run, busy
        self.experiment, self.scale = experiment, scale
        self.records: list[dict[str, Any]] = []
        self.deferred: list[Path] = []  # folders of steps left for the second pass (busy="later")
        self.env = dict(
            os.environ, HF_HUB_OFFLINE=os.environ.get("HF_HUB_OFFLINE", "1"), WANDB_MODE="disabled"
        )
        self.env.setdefault("MUJOCO_GL", "egl")

    def step(self, kind: str, label: str, tool: str, args: Sequence[str], output_flag: str) -> Path:
        """Run ``tool args --<output_flag>=<folder>`` unless done; return the folder.

        The folder is ``<store>/<kind>/<hash of tool and args>``, so the same command in another
        experiment finds the same outputs. With ``busy="later"``, a step whose lock another process
        holds is left for later (status ``deferred``, nothing run), and so is a step whose arguments
        name a deferred step's folder (it would read outputs still being made).
        """
        args = list(args)
        key = hashlib.sha1(json.dumps([tool, args]).encode()).hexdigest()[:12]
        folder = self.store / kind / key
        marker, log = folder.with_suffix(".done.json"), folder.with_suffix(".log")
        record = {
            "label": label,
            "kind": kind,
            "tool": tool,
            "dir": str(folder),
            "log": str(log),
            "args": args,
        }
        self.records.append(record)
        if marker.is_file():
            return self._skip(record, marker, folder)
        if self.dry_run:
            full = _step_command(kind, tool, args, output_flag, folder)
            record["status"] = "planned"
            print(f"[plan] {kind:8s} {label}: {' '.join(full)}")
            return folder
        if self.busy == "later":
            source = next((d for d in self.deferred if any(str(d) in a for a in args)), None)
            if source is not None:
                return self._defer(record, folder, f"it reads {source}, which another process is making")
        with _step_lock(folder.with_suffix(".lock"), f"{kind} {label}", wait=self.busy == "wait") as held:
            if not held:
                return self._defer(record, folder, "another process is running it")
            if marker.is_file():  # finished by another experiment while this one waited for it
                return self._skip(record, marker, folder)
            if kind == "train" and _finished_training(folder, _arg_value(args, "--steps")):
                cmd = [tool, *args, f"{output_flag}={folder}"]
                self._done(record, marker, cmd, 0.0, "recovered")  # finished, marker lost
                return folder
            full = _step_command(kind, tool, args, output_flag, folder)
            if kind in ("train", "eval", "analyze") and "--resume=true" not in full and folder.exists():
                shutil.rmtree(folder)  # started but nothing to resume from
            print(f"[run ] {kind:8s} {label} -> {folder}  (log: {log})", flush=True)
            start = time.monotonic()
            with log.open("a") as fh:
                fh.write(f"$ {' '.join(full)}\n")
                fh.flush()
                proc = subprocess.run(
                    [_tool(full[0]), *full[1:]], stdout=fh, stderr=subprocess.STDOUT, env=self.env
                )
            wall = time.monotonic() - start
            if proc.returncode != 0:
                tail = "".join(log.read_text(errors="replace").splitlines(keepends=True)[-40:])
                raise ExperimentError(
                    f"step {kind} {label!r} failed (exit {proc.returncode}) after {wall:.0f} s; log {log}:\n{tail}"
                )
            self._done(record, marker, full, wall, "ran")
            print(f"[done] {kind:8s} {label} in {wall:.1f} s", flush=True)
            return folder

    @property
    def incomplete(self) -> bool:
        """Whether some step's outputs are missing by design: a dry run, or steps left for later."""
        return self.dry_run or bool(self.deferred)

    def ready(self, folder: Path) -> bool:
        """Whether the step of ``folder`` has finished (its outputs are complete and may be read)."""
        return Path(folder).with_suffix(".done.json").is_file()

    def _defer(self, record: dict[str, Any], folder: Path, why: str) -> Path:
        record["status"] = "deferred"
        self.deferred.append(folder)
        print(
            f"[later] {record['kind']:8s} {record['label']}: {why}; back to it after the others", flush=True
        )
        return folder

    @staticmethod
    def _skip(record: dict[str, Any], marker: Path, folder: Path) -> Path:
        record.update(status="skipped", wall_s=json.loads(marker.read_text()).get("wall_s"))
        return folder

    def _done(self, record: dict[str, Any], marker: Path, cmd: list[str], wall: float, status: str) -> None:
        marker.parent.mkdir(parents=True, exist_ok=True)
        marker.write_text(
            json.dumps(
                {"cmd": cmd, "wall_s": wall, "finished": time.time(), "label": record["label"]}, indent=1
            )
        )
        record.update(status=status, wall_s=wall)

    def summary(self) -> dict[str, Any]:
        counts: dict[str, int] = {}
        for r in self.records:
            counts[r["status"]] = counts.get(r["status"], 0) + 1
        return {
            "experiment": self.experiment,
            "scale": self.scale,
            "store": str(self.store),
            "counts": counts,
            "steps": self.records,
            "wall_s": sum(r.get("wall_s") or 0.0 for r in self.records if r["status"] == "ran"),
        }

    def write_summary(self) -> Path:
        self.out.mkdir(parents=True, exist_ok=True)
        path = self.out / "run.json"
        path.write_text(json.dumps(self.summary(), indent=1))
        return path


def _finished_training(folder: Path, steps: str | None) -> bool:
    last = folder / "checkpoints" / "last"
    if steps is None or not (last / "pretrained_model" / "model.safetensors").is_file():
        return False
    return last.resolve().name == f"{int(steps):06d}"


def read_json(path: Path) -> dict[str, Any] | None:
    """The JSON at ``path``, or None when it is absent (a step of a dry run)."""
    path = Path(path)
    return json.loads(path.read_text()) if path.is_file() else None


# --- the project's commands --------------------------------------------------------------------------


def generate(
    runner: Runner,
    cfg: Mapping[str, Any],
    label: str,
    tasks: Sequence[str],
    grippers: Sequence[str],
    episodes: int,
    seed: int,
    failure_rate: float | None = None,
    extra: Sequence[str] = (),
) -> tuple[str, Path]:
    """``miga-generate`` of expert demonstrations (``extra``: more flags, e.g. ``--hide_gripper=true``);
    returns ``(repo_id, root)``."""
    repo_id = DEFAULT_REPO_ID
    args = [
        f"--repo_id={repo_id}",
        "--source=expert",
        f"--tasks=[{','.join(tasks)}]",
        f"--grippers=[{','.join(grippers)}]",
        f"--platforms=[{','.join(cfg['platforms'])}]",
        f"--episodes_per_cell={episodes}",
        f"--image_size={cfg['image_size']}",
        f"--num_workers={cfg['gen_workers']}",
        f"--seed={seed}",
    ]
    if failure_rate is not None:
        args.append(f"--failure_rate={failure_rate}")
    args += list(extra)
    return repo_id, runner.step("generate", label, "miga-generate", args, "--root")


def training_data(runner: Runner, cfg: Mapping[str, Any]) -> tuple[str, Path]:
    """The shared training dataset: ``--dataset`` when given, else generated (seed 0)."""
    if cfg.get("dataset_override"):
        return cfg["dataset_repo_id"], Path(cfg["dataset_override"])
    return generate(
        runner, cfg, "train_data", cfg["tasks"], cfg["grippers"], cfg["episodes_per_cell"], seed=0
    )


def heldout_data(runner: Runner, cfg: Mapping[str, Any]) -> tuple[str, Path]:
    """The held-out split for the analyses: ``--heldout_dataset``, else generated with seed 1 and no
    failure demonstrations; the training dataset itself where the scale sets ``heldout_episodes=0``."""
    if cfg.get("heldout_override"):
        return cfg["dataset_repo_id"], Path(cfg["heldout_override"])
    if not cfg["heldout_episodes"]:
        return training_data(runner, cfg)
    return generate(
        runner,
        cfg,
        "heldout_data",
        cfg["tasks"],
        cfg["grippers"],
        cfg["heldout_episodes"],
        seed=1,
        failure_rate=0.0,
    )


def train_args(
    cfg: Mapping[str, Any],
    data: tuple[str, Path],
    seed: int,
    *,
    tokenizer: str = "gvla",
    backbone: str = "pi05",
    policy: Sequence[str] = (),
    steps: int | None = None,
) -> list[str]:
    """``lerobot-train`` flags of a GVLA run from scratch (or from the scale's pretrained backbone)."""
    steps = int(steps or cfg["steps"])
    repo_id, root = data
    args = [
        "--policy.type=gvla",
        f"--policy.backbone={backbone}",
        f"--policy.backbone_size={cfg['backbone_size']}",
        f"--policy.gripper_tokenizer={tokenizer}",
        f"--policy.device={cfg['device']}",
        "--policy.push_to_hub=false",
        *cfg["policy_args"],
    ]
    pretrained = (cfg.get("pretrained_backbone") or {}).get(backbone)
    if pretrained:
        args.append(f"--policy.pretrained_backbone={pretrained}")
    args += [*policy, *_schedule(cfg, steps), f"--dataset.repo_id={repo_id}", f"--dataset.root={root}"]
    args += _train_tail(cfg, steps, seed)
    return args


def adapt_args(
    cfg: Mapping[str, Any],
    source: Path,
    data: tuple[str, Path],
    seed: int,
    *,
    steps: int,
    policy: Sequence[str] = (),
    lr: float | None = None,
) -> list[str]:
    """``lerobot-train`` flags of a run that starts from the GVLA checkpoint ``source``
    (``--policy.init_from``: its architecture and weights; processors rebuilt for ``data``) at
    learning rate ``lr`` (None: the scale's ``adapt_lr``, else its ``lr``)."""
    repo_id, root = data
    args = [
        "--policy.type=gvla",
        f"--policy.init_from={source}",
        f"--policy.device={cfg['device']}",
        "--policy.push_to_hub=false",
        *cfg.get("adapt_policy_args", []),
        *policy,
        *_schedule(cfg, steps, lr=cfg.get("adapt_lr") if lr is None else lr),
        f"--dataset.repo_id={repo_id}",
        f"--dataset.root={root}",
    ]
    return args + _train_tail(cfg, steps, seed)


def _schedule(cfg: Mapping[str, Any], steps: int, lr: float | None = None) -> list[str]:
    return [
        f"--policy.optimizer_lr={cfg['lr'] if lr is None else lr}",
        f"--policy.scheduler_warmup_steps={min(int(cfg['warmup_steps']), max(steps // 4, 1))}",
        f"--policy.scheduler_decay_steps={steps}",
    ]


def _step_command(kind: str, tool: str, args: Sequence[str], output_flag: str, folder: Path) -> list[str]:
    """The command line of a step: a training with a checkpoint in its folder resumes from it."""
    if kind == "train":
        ckpt_cfg = folder / CHECKPOINT / "train_config.json"
        if ckpt_cfg.is_file():
            # --output_dir: the run resumes here even when the store was moved since
            return [
                tool,
                f"--config_path={ckpt_cfg}",
                "--resume=true",
                f"--steps={_arg_value(args, '--steps')}",
                f"--output_dir={folder}",
            ]
    return [tool, *args, f"{output_flag}={folder}"]


@contextlib.contextmanager
def _step_lock(path: Path, what: str, wait: bool = True) -> Iterator[bool]:
    """Hold ``path``'s exclusive lock while a step runs, so that two experiments sharing the store
    never run the same step at once: the second one waits (then finds the step done), or, with
    ``wait=False``, gets ``False`` at once and holds nothing."""
    import fcntl

    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("a") as fh:
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            if not wait:
                yield False
                return
            print(f"[wait] {what}: another process is running this step (lock {path})", flush=True)
            fcntl.flock(fh, fcntl.LOCK_EX)
        try:
            yield True
        finally:
            fcntl.flock(fh, fcntl.LOCK_UN)


def _train_tail(cfg: Mapping[str, Any], steps: int, seed: int) -> list[str]:
    return [
        "--dataset.video_backend=pyav",
        f"--steps={steps}",
        f"--batch_size={cfg['batch_size']}",
        f"--save_freq={checkpoint_steps(cfg, steps)[0]}",
        f"--log_freq={cfg['log_freq']}",
        f"--num_workers={cfg['dataloader_workers']}",
        f"--seed={seed}",
        "--wandb.enable=false",
        "--job_name=experiment",
    ]


def checkpoint_steps(cfg: Mapping[str, Any], steps: int | None = None) -> list[int]:
    """The steps at which a training run of ``steps`` (default: the scale's) saves a checkpoint:
    every ``--save_freq`` and the last step, as ``lerobot-train`` does."""
    total = int(steps or cfg["steps"])
    freq = max(total // int(cfg["checkpoints_per_run"]), 1)
    return sorted({*range(freq, total + 1, freq), total})


def intermediate_checkpoint(last: Path, step: int, total_steps: int) -> Path:
    """The policy folder of ``step``'s checkpoint beside ``last`` (``.../checkpoints/last/pretrained_model``),
    named as ``lerobot-train`` names it (the step, zero-padded to at least 6 digits)."""
    from lerobot.common.train_utils import get_step_identifier

    return last.parent.parent / get_step_identifier(step, total_steps) / last.name


def train(runner: Runner, label: str, args: Sequence[str]) -> Path:
    """One ``lerobot-train`` step; returns its checkpoint folder (``.../checkpoints/last/pretrained_model``)."""
    return runner.step("train", label, "lerobot-train", args, "--output_dir") / CHECKPOINT


def evaluate(
    runner: Runner,
    cfg: Mapping[str, Any],
    label: str,
    checkpoint: Path,
    task: str,
    grippers: Sequence[str],
    extra: Sequence[str] = (),
    traces: dict[str, list[dict[str, Any] | None]] | None = None,
    episodes: dict[str, dict[int, bool]] | None = None,
) -> dict[str, list[bool]] | None:
    """``miga-benchmark`` of ``checkpoint`` on ``task`` x ``grippers`` (the scale's platforms, episodes
    and step limit); returns cell -> episode successes (None in a dry run). ``traces``, when given,
    gains cell -> each episode's rollout trace (``episode_traces`` of eval_info.json); ``episodes``
    gains cell -> protocol episode seed -> success (:func:`cell_episodes`), what pairs two arms'
    episodes for :func:`paired_cell`."""
    ev = cfg["eval"]
    args = [
        f"--policy.path={checkpoint}",
        f"--policy.device={cfg['device']}",
        f"--env.task={task}",
        f"--env.grippers=[{','.join(grippers)}]",
        f"--env.platforms=[{','.join(cfg['platforms'])}]",
        f"--env.image_size={cfg['image_size']}",
        f"--eval.n_episodes={ev['n_episodes']}",
        f"--eval.batch_size={ev['batch_size']}",
        f"--seed={cfg['eval_seed']}",
    ]
    if ev.get("episode_length"):
        args.append(f"--env.episode_length={ev['episode_length']}")
    args += list(extra)
    folder = runner.step("eval", label, "miga-benchmark", args, "--output_dir")
    info = read_json(folder / "eval_info.json") if runner.ready(folder) else None
    if info is None:
        return None
    from lerobot_gvla.benchmark.rollup import cell_successes

    if traces is not None:
        for entry in info.get("per_task", []):
            traces.setdefault(entry["task_group"], []).extend(entry["metrics"].get("episode_traces") or [])
    if episodes is not None:
        episodes.update(cell_episodes(info, cfg["eval_seed"]))
    return cell_successes(info)


def cell_episodes(info: Mapping[str, Any], start_seed: int) -> dict[str, dict[int, bool]]:
    """Cell -> protocol episode seed -> success, from an ``eval_info.json`` dict.

    ``miga-benchmark`` lists each episode's protocol seed (``metrics.seeds``); an eval_info without
    them (plain lerobot-eval, an older run) gets the protocol's seeds of its episode numbers
    (``cell_seeds(cell, n, start_seed)``, the order in which the benchmark runs them).
    """
    from lerobot_gvla.benchmark.protocol import cell_seeds

    out: dict[str, dict[int, bool]] = {}
    for entry in info.get("per_task", []):
        cell, metrics = entry["task_group"], entry["metrics"]
        successes = [bool(s) for s in metrics["successes"]]
        seeds = metrics.get("seeds")
        if not isinstance(seeds, list) or len(seeds) != len(successes):
            seeds = cell_seeds(cell, len(successes), start_seed)
        got = out.setdefault(cell, {})
        for seed, ok in zip(seeds, successes, strict=True):
            if int(seed) in got:  # two results for one episode: pairing it would be ambiguous
                raise ExperimentError(f"eval_info: cell {cell!r} lists protocol seed {seed} twice")
            got[int(seed)] = ok
    return out


def strategy_summary(traces: Mapping[str, Sequence[Mapping[str, Any] | None]]) -> dict[str, dict[str, int]]:
    """Cell -> how often each contact mode lifted the object in the rollouts (``none``: never lifted).

    The mode is the benchmark trace's ``strategy`` (``pinch`` / ``suction`` / ``envelop`` /
    ``single_contact``): which of a gripper's strategies a policy executed, read from the physics.
    """
    out: dict[str, dict[str, int]] = {}
    for cell, episodes in traces.items():
        counts: dict[str, int] = {}
        for trace in episodes:
            mode = (trace or {}).get("strategy") or "none"
            counts[mode] = counts.get(mode, 0) + 1
        out[cell] = dict(sorted(counts.items()))
    return out


def strategy_notes(strategies: Mapping[str, Mapping[str, Mapping[str, int]]]) -> list[str]:
    """One table note per arm: ``label -> cell -> contact mode counts`` (:func:`strategy_summary`)."""
    return [
        f"{label} rollouts, contact mode that lifted the object: "
        + "; ".join(f"{cell}: {counts}" for cell, counts in cells.items())
        for label, cells in strategies.items()
        if cells
    ]


def analyze(
    runner: Runner,
    cfg: Mapping[str, Any],
    label: str,
    checkpoint: Path,
    data: tuple[str, Path],
    extra: Sequence[str] = (),
) -> dict[str, Any] | None:
    """``gvla-analyze`` of ``checkpoint`` on ``data`` (``extra``: more of its flags); returns its
    ``analysis.json`` (None in a dry run)."""
    an = cfg["analysis"]
    repo_id, root = data
    args = [
        f"--policy.path={checkpoint}",
        f"--policy.device={cfg['device']}",
        f"--dataset.repo_id={repo_id}",
        f"--dataset.root={root}",
        "--dataset.video_backend=pyav",
        f"--max_samples={an['max_samples']}",
        f"--batch_size={an['batch_size']}",
        "--seed=0",
        *extra,
    ]
    folder = runner.step("analyze", label, "gvla-analyze", args, "--output_dir")
    result = read_json(folder / "analysis.json") if runner.ready(folder) else None
    if result is not None:
        result["_dir"] = str(folder)
    return result


# --- numbers --------------------------------------------------------------------------------------------


def sr_cell(successes: int, n: int) -> dict[str, Any]:
    """A success-rate cell: pooled counts, rate and the 95 % Wilson interval."""
    from lerobot_gvla.benchmark.rollup import wilson_interval

    lo, hi = wilson_interval(int(successes), int(n))
    return {"k": int(successes), "n": int(n), "rate": successes / n if n else math.nan, "ci95": [lo, hi]}


def pool_sr(
    runs: Iterable[Mapping[str, Iterable[bool]] | None], cell_filter: Any = None
) -> dict[str, Any] | None:
    """One SR cell over the episodes of every run (seeds pooled); ``cell_filter(cell_name)`` selects
    cells. None when no run has an episode (a dry run)."""
    k = n = 0
    per_seed = []
    for cells in runs:
        if cells is None:
            continue
        ks = ns = 0
        for name, outcomes in cells.items():
            if cell_filter is None or cell_filter(name):
                outcomes = [bool(o) for o in outcomes]
                ks, ns = ks + sum(outcomes), ns + len(outcomes)
        k, n = k + ks, n + ns
        per_seed.append(ks / ns if ns else math.nan)
    if n == 0:
        return None
    cell = sr_cell(k, n)
    cell["per_seed"] = per_seed
    return cell


def paired_cell(
    arm: Sequence[Mapping[str, Mapping[int, bool]] | None],
    baseline: Sequence[Mapping[str, Mapping[int, bool]] | None],
    seeds: Sequence[int],
    cell_filter: Any = None,
    names: tuple[str, str] = ("arm", "baseline"),
) -> dict[str, Any] | None:
    """The paired difference ``arm - baseline`` (points, :func:`experiments.stats.paired_difference`)
    from each arm's per-seed :func:`cell_episodes`, in the order of ``seeds`` (the training seeds both
    arms were trained with). ``cell_filter(cell_name)`` selects cells. None when a run is missing (a
    dry run, a deferred step) or no cell is selected; episodes that do not pair up raise
    :class:`ExperimentError`."""
    from experiments import stats

    if len(arm) != len(seeds) or len(baseline) != len(seeds) or any(r is None for r in [*arm, *baseline]):
        return None
    a = stats.keyed_outcomes(dict(zip(seeds, arm, strict=True)), cell_filter)
    b = stats.keyed_outcomes(dict(zip(seeds, baseline, strict=True)), cell_filter)
    if not a and not b:
        return None
    try:
        return stats.paired_difference(a, b, names=names)
    except stats.PairingError as err:
        raise ExperimentError(f"{names[0]} vs {names[1]}: {err}") from None


def mean_cell(values: Iterable[float | None]) -> dict[str, Any] | None:
    """Mean and sample standard deviation of per-seed values (None entries are left out)."""
    vals = [float(v) for v in values if v is not None and not (isinstance(v, float) and math.isnan(v))]
    if not vals:
        return None
    mean = sum(vals) / len(vals)
    std = math.sqrt(sum((v - mean) ** 2 for v in vals) / (len(vals) - 1)) if len(vals) > 1 else 0.0
    return {"mean": mean, "std": std, "n": len(vals), "values": vals}


def format_cell(cell: Any) -> str:
    """Markdown text of a table cell."""
    if cell is None:
        return "-"
    if isinstance(cell, str):
        return cell
    if isinstance(cell, Mapping) and "rate" in cell:
        lo, hi = cell["ci95"]
        return f"{100 * cell['rate']:.1f} [{100 * lo:.1f}, {100 * hi:.1f}] ({cell['k']}/{cell['n']})"
    if isinstance(cell, Mapping) and "diff" in cell:
        lo, hi = cell["ci"]
        pairs, seeds = cell["n_pairs"], cell["n_training_seeds"]
        return (
            f"{cell['diff']:+.1f} [{lo:+.1f}, {hi:+.1f}] p={_p_text(cell['p'])} "
            f"({pairs} pair{'s' * (pairs != 1)}, {seeds} seed{'s' * (seeds != 1)})"
        )
    if isinstance(cell, Mapping) and "mean" in cell:
        # percentages (LPA, SR) read at one decimal; PE, CAPD, GCS and S_type live below 10 and need three
        digits = 1 if abs(cell["mean"]) >= 10 else 3
        text = f"{cell['mean']:.{digits}f}"
        return text + (f" ± {cell['std']:.{digits}f} ({cell['n']} seeds)" if cell["n"] > 1 else "")
    if isinstance(cell, float):
        return f"{cell:.4g}"
    return str(cell)


def _p_text(p: float) -> str:
    # two significant digits (0.25, 0.031, 0.0039); 1 stays "1", not "1.0"
    return f"{p:.2g}"


def _plot_value(cell: Any) -> tuple[float, tuple[float, float]] | None:
    if isinstance(cell, Mapping) and "diff" in cell:
        return None  # a paired difference is in points of difference, not a rate: the table shows it
    if isinstance(cell, Mapping) and "rate" in cell and not math.isnan(cell["rate"]):
        lo, hi = cell["ci95"]
        return 100 * cell["rate"], (100 * (cell["rate"] - lo), 100 * (hi - cell["rate"]))
    if isinstance(cell, Mapping) and "mean" in cell:
        return cell["mean"], (cell["std"], cell["std"])
    if isinstance(cell, int | float) and not isinstance(cell, bool) and not math.isnan(cell):
        return float(cell), (0.0, 0.0)
    return None


def write_table(out: Path, name: str, table: Mapping[str, Any]) -> dict[str, Path]:
    """Write ``<out>/<name>.json``, ``.md`` and ``.png``.

    ``table``: ``title``, ``columns`` (names), ``rows`` (each ``{"label", "cells": {column: cell}}``),
    optional ``notes`` (lines), ``paper`` (the paper's numbers, ``{row label: {column: value}}``),
    ``plot_columns`` (the columns drawn; default: every column with a number), ``separate_axes``
    (one panel per drawn column, for columns of different units). A cell is None, a
    string (e.g. ``"not available: ..."``), a number, an SR cell (:func:`sr_cell`), a mean cell
    (:func:`mean_cell`) or a paired-difference cell (:func:`paired_cell`; in the Markdown and JSON,
    not drawn).
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    columns, rows = list(table["columns"]), list(table["rows"])
    paths = {"json": out / f"{name}.json", "md": out / f"{name}.md", "png": out / f"{name}.png"}
    paths["json"].write_text(json.dumps(table, indent=1, default=str))

    lines = [f"# {table['title']}", ""]
    lines += ["| | " + " | ".join(columns) + " |", "|---" * (len(columns) + 1) + "|"]
    for row in rows:
        lines.append(
            f"| {row['label']} | " + " | ".join(format_cell(row["cells"].get(c)) for c in columns) + " |"
        )
    paper = table.get("paper")
    if paper:
        lines += ["", "Paper:", "", "| | " + " | ".join(columns) + " |", "|---" * (len(columns) + 1) + "|"]
        for label, cells in paper.items():
            lines.append(f"| {label} | " + " | ".join(format_cell(cells.get(c)) for c in columns) + " |")
    if table.get("notes"):
        lines += [""] + [f"- {n}" for n in table["notes"]]
    lines += ["", f"![{name}]({name}.png)", ""]
    paths["md"].write_text("\n".join(lines))

    fig = table_figure(table)  # selects the Agg backend before pyplot is imported here
    import matplotlib.pyplot as plt

    fig.savefig(paths["png"], dpi=110)
    plt.close(fig)
    return paths


def _is_rate(cell: Any) -> bool:
    return isinstance(cell, Mapping) and "rate" in cell


def table_figure(table: Mapping[str, Any]):
    """The bar chart of a :func:`write_table` table (a matplotlib figure, Agg backend).

    One bar per row and column with its error bar (SR cells: the 95 % Wilson interval, labelled
    ``k/n``, a 0 % rate drawn as a hatched stub; mean cells: ± std over seeds). A column where no
    row has a value says "no data"; the legend sits below the panels, clear of every bar.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from lerobot_gvla.benchmark.rollup import draw_rate_bars

    columns, rows = list(table["columns"]), list(table["rows"])
    plot_cols = table.get("plot_columns") or [
        c for c in columns if any(_plot_value(r["cells"].get(c)) is not None for r in rows)
    ]
    # one panel per column when the columns have different units (``separate_axes``), else one
    groups = [[c] for c in plot_cols] if table.get("separate_axes") else [plot_cols]
    drawn = [r for r in rows if any(_plot_value(r["cells"].get(c)) is not None for c in plot_cols)]
    per_panel = max(5.0, 0.6 * len(groups[0]) * max(len(drawn), 1) + 2) if len(groups) == 1 else 3.4
    legend_cols = min(4, max(len(drawn), 1))
    legend_h = 0.22 * math.ceil(len(drawn) / legend_cols) if drawn else 0.0
    fig, axes = plt.subplots(
        1, len(groups), figsize=(per_panel * len(groups), 3.8 + legend_h), squeeze=False, layout="constrained"
    )
    width = 0.8 / max(len(drawn), 1)
    # many bars per group: their k/n labels turn upright so that neighbours do not overlap
    label_rotation = 90 if len(drawn) > 4 else 0
    for ax, cols in zip(axes[0], groups, strict=True):
        top = 0.0
        for i, row in enumerate(drawn):
            # more than ten rows: the 20-colour map, so that no two legend entries share a colour
            color = f"C{i % 10}" if len(drawn) <= 10 else plt.get_cmap("tab20")(i % 20)
            xs, ys, errs, labels, zero = [], [], [[], []], [], []
            for j, col in enumerate(cols):
                cell = row["cells"].get(col)
                v = _plot_value(cell)
                if v is None:
                    continue
                x = j + (i - (len(drawn) - 1) / 2) * width
                xs.append(x)
                ys.append(v[0])
                errs[0].append(v[1][0])
                errs[1].append(v[1][1])
                top = max(top, v[0] + v[1][1])
                if _is_rate(cell):
                    labels.append((x, v[0] + v[1][1], f"{cell['k']}/{cell['n']}"))
                    zero.append(cell["k"] == 0)
                else:
                    zero.append(False)
            draw_rate_bars(
                ax,
                xs,
                ys,
                errs,
                labels,
                zero,
                color=color,
                width=width,
                label=row["label"],
                capsize=2,
                linewidth=1.0,
                fontsize=6,
                offset=3,
                rotation=label_rotation,
            )
        for j, col in enumerate(cols):
            if all(_plot_value(r["cells"].get(col)) is None for r in drawn):
                ax.text(
                    j,
                    0.5,
                    "no data",
                    transform=ax.get_xaxis_transform(),
                    ha="center",
                    va="center",
                    fontsize=8,
                    color="0.4",
                    style="italic",
                )
        ax.set_xticks(range(len(cols)), cols, fontsize=8)
        ax.set_xlim(-0.5, len(cols) - 0.5)
        rates = any(_is_rate(r["cells"].get(c)) for r in drawn for c in cols)
        if rates:  # room above a 100 % interval for its k/n label
            ax.set_ylim(0, max(100.0, top) * (1.22 if label_rotation else 1.12))
        if len(groups) == 1:
            if table.get("ylabel"):
                ax.set_ylabel(table["ylabel"])
        elif rates:  # one panel per column: each axis says what it measures
            ax.set_ylabel(table.get("ylabel") or "success rate (%)", fontsize=8)
        else:
            means = any(isinstance(r["cells"].get(c), Mapping) for r in drawn for c in cols)
            ax.set_ylabel(f"{cols[0]} (mean ± std over seeds)" if means else cols[0], fontsize=8)
    fig.suptitle(table["title"], fontsize=9)
    if drawn:
        fig.legend(
            *axes[0][0].get_legend_handles_labels(), fontsize=7, ncols=legend_cols, loc="outside lower center"
        )
    return fig


def finish(
    runner: Runner, name: str, table: dict[str, Any], cfg: Mapping[str, Any], seeds: Sequence[int]
) -> dict[str, Path]:
    """Write the table (with the run's scale, seeds and step counts) and ``run.json``."""
    summary = runner.summary()
    table.setdefault("notes", [])
    note = f"scale {cfg['scale']}, training seeds {list(seeds)}"
    if any(r["kind"] == "eval" for r in runner.records):  # table3 only analyses its checkpoints
        note += (
            f", evaluation: miga-benchmark protocol seeds from --seed={cfg['eval_seed']} "
            f"({cfg['eval']['n_episodes']} episodes per cell and seed)"
        )
    table["notes"].append(note)
    table["meta"] = {
        "scale": cfg["scale"],
        "seeds": list(seeds),
        "steps": summary["counts"],
        "store": summary["store"],
    }
    runner.write_summary()
    if runner.dry_run:
        n = len(runner.records)
        print(f"[plan] {name}: {n} steps, {summary['counts']}; nothing run")
        return {}
    if runner.deferred:
        print(f"[later] {name}: steps {summary['counts']}; the table waits for the deferred steps")
        return {}
    paths = write_table(runner.out, name, table)
    print(
        f"{name}: steps {summary['counts']}, {summary['wall_s']:.0f} s of step wall time; wrote {paths['md']}"
    )
    return paths


def main_wrapper(fn: Any, argv: Sequence[str] | None) -> int:
    """Run a driver's body, turning :class:`ExperimentError` into exit code 2 with one message.

    When the pass left steps that another process was running (``--busy=later``), a second pass
    with ``--busy=wait`` waits for them, skips every finished step and writes the tables.
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    try:
        _STARTED.clear()
        fn(argv)
        deferred = sum(len(r.deferred) for r in _STARTED)
        if deferred:
            print(f"[later] {deferred} steps were left for another process: second pass", flush=True)
            fn([*argv, "--busy=wait"])
    except ExperimentError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    return 0
