"""Whether a saved checkpoint is whole, and which of a run's checkpoints to resume from.

``lerobot-train`` writes a checkpoint in place (``<output_dir>/checkpoints/<step>/``: the
``pretrained_model/`` folder first, then ``training_state/``) and then re-points the ``last`` link
by unlinking and re-creating it. A kill, a full disk or a pre-empted node can therefore leave a
numbered folder that is only partly written, or no ``last`` link at all, while every earlier
checkpoint is intact. This module tells those apart from the files alone, without loading tensors:
a ``.safetensors`` file is whole when its header parses and the file is exactly as long as the
header says; a JSON file when it parses. It reads headers only (a few KiB), so checking a full-size
checkpoint costs milliseconds.

It also serves the main job's shell script: ``python -m lerobot_gvla.checkpoints --output_dir=<run>
--steps=<N>`` says whether a re-run is done, resumes (from which checkpoint) or starts afresh.
"""

from __future__ import annotations

import json
import re
import struct
from dataclasses import dataclass
from pathlib import Path

from lerobot.utils.constants import (
    CHECKPOINTS_DIR,
    LAST_CHECKPOINT_LINK,
    PRETRAINED_MODEL_DIR,
    TRAINING_STATE_DIR,
    TRAINING_STEP,
)

#: a safetensors header is JSON of a few KiB (a full pi0.5 has ~800 tensors): a larger length field
#: means the file is not safetensors at all
MAX_HEADER_BYTES = 100 * 1024 * 1024
#: the files a complete ``training_state/`` holds (``scheduler_state.json`` too when the run has a
#: scheduler), in the order LeRobot writes them
TRAINING_STATE_FILES = (TRAINING_STEP, "rng_state.safetensors", "optimizer_state.safetensors")
#: LeRobot names a step's folder by its zero-padded step number
STEP_FOLDER = re.compile(r"^\d+$")


class CheckpointError(RuntimeError):
    """A checkpoint (or a run's checkpoints) cannot be used; the message names the file and the way out."""


def safetensors_problem(path: Path) -> str | None:
    """What is wrong with the ``.safetensors`` file ``path`` (``None`` when it is whole)."""
    try:
        size = path.stat().st_size
        with path.open("rb") as f:
            head = f.read(8)
            if len(head) < 8:
                return f"{path.name} is empty or cut short ({size} bytes)"
            (length,) = struct.unpack("<Q", head)
            if length > MAX_HEADER_BYTES:
                return f"{path.name} is not a safetensors file (its header length field reads {length})"
            if length > size - 8:
                return (
                    f"{path.name} is cut short ({size} bytes, inside its {length}-byte header): it was not "
                    "written to its end"
                )
            header = json.loads(f.read(length))
    except FileNotFoundError:
        return f"{path.name} is missing"
    except OSError as err:
        return f"{path.name} cannot be read ({err.strerror or err})"
    except (ValueError, UnicodeDecodeError):
        return f"{path.name} is not a safetensors file (its header is not JSON)"
    if not isinstance(header, dict):
        return f"{path.name} is not a safetensors file (its header is not a table)"
    ends = [
        entry["data_offsets"][1]
        for name, entry in header.items()
        if name != "__metadata__" and isinstance(entry, dict) and len(entry.get("data_offsets") or ()) == 2
    ]
    expected = 8 + length + max(ends, default=0)
    if size < expected:
        return f"{path.name} is cut short ({size} of {expected} bytes): it was not written to its end"
    if size > expected:
        return (
            f"{path.name} has {size - expected} bytes after its last tensor: it is not one safetensors file"
        )
    return None


def json_problem(path: Path) -> str | None:
    """What is wrong with the JSON file ``path`` (``None`` when it parses)."""
    try:
        json.loads(path.read_text())
    except FileNotFoundError:
        return f"{path.name} is missing"
    except OSError as err:
        return f"{path.name} cannot be read ({err.strerror or err})"
    except ValueError:
        return f"{path.name} is not valid JSON (cut short or overwritten)"
    return None


def pretrained_folder_problem(
    folder: Path, *, training: bool = False, require_weights: bool = True
) -> str | None:
    """What is wrong with a ``pretrained_model`` folder (``None`` when every file is whole).

    ``config.json`` and the weights (``model.safetensors``, or a PEFT adapter's
    ``adapter_model.safetensors``; unless ``require_weights=False``, for a reader of the config
    alone) must be there; every ``.json`` and ``.safetensors`` file in it must be whole.
    ``training=True`` also asks for ``train_config.json`` (what a resume reads).
    """
    if not folder.is_dir():
        return f"{folder} is not a folder"
    required = ["config.json"] + (["train_config.json"] if training else [])
    for name in required:
        if not (folder / name).is_file():
            return f"{name} is missing"
    weights = ("model.safetensors", "adapter_model.safetensors")
    if require_weights and not any((folder / name).is_file() for name in weights):
        return "model.safetensors (the weights) is missing"
    for path in sorted(folder.iterdir()):
        if path.suffix == ".json":
            problem = json_problem(path)
        elif path.suffix == ".safetensors":
            problem = safetensors_problem(path)
        else:
            continue
        if problem:
            return problem
    return None


def _has_scheduler(pretrained: Path) -> bool:
    try:
        return json.loads((pretrained / "train_config.json").read_text()).get("scheduler") is not None
    except (OSError, ValueError):
        return False


def checkpoint_problem(step_dir: Path) -> str | None:
    """What keeps the numbered checkpoint ``step_dir`` from being resumed (``None`` when complete)."""
    problem = pretrained_folder_problem(step_dir / PRETRAINED_MODEL_DIR, training=True)
    if problem:
        return f"{PRETRAINED_MODEL_DIR}/{problem}"
    state = step_dir / TRAINING_STATE_DIR
    names = [*TRAINING_STATE_FILES, "optimizer_param_groups.json"]
    if _has_scheduler(step_dir / PRETRAINED_MODEL_DIR):
        names.append("scheduler_state.json")
    for name in names:
        path = state / name
        problem = safetensors_problem(path) if path.suffix == ".safetensors" else json_problem(path)
        if problem:
            return f"{TRAINING_STATE_DIR}/{problem}"
    return None


@dataclass(frozen=True)
class StepCheckpoint:
    """One numbered checkpoint folder of a run and what keeps it from being resumed."""

    path: Path
    step: int
    problem: str | None

    @property
    def complete(self) -> bool:
        return self.problem is None


def step_checkpoints(output_dir: Path) -> list[StepCheckpoint]:
    """The numbered checkpoint folders of the run ``output_dir``, oldest first."""
    folder = Path(output_dir) / CHECKPOINTS_DIR
    if not folder.is_dir():
        return []
    found = [
        StepCheckpoint(path, int(path.name), checkpoint_problem(path))
        for path in folder.iterdir()
        if STEP_FOLDER.match(path.name) and path.is_dir() and not path.is_symlink()
    ]
    return sorted(found, key=lambda c: c.step)


def newest_complete_checkpoint(output_dir: Path) -> Path | None:
    """The newest numbered checkpoint of ``output_dir`` that can be resumed, or ``None``."""
    complete = [c for c in step_checkpoints(output_dir) if c.complete]
    return complete[-1].path if complete else None


def run_folder_of(path: Path) -> Path | None:
    """The run (``output_dir``) that holds ``path`` when ``path`` lies in its ``checkpoints/``."""
    parts = Path(path).absolute().parts
    if CHECKPOINTS_DIR not in parts:
        return None
    index = len(parts) - 1 - parts[::-1].index(CHECKPOINTS_DIR)
    return Path(*parts[:index])


def resume_hint(output_dir: Path | None, *, excluding: Path | None = None) -> str:
    """How to resume the run ``output_dir`` from its newest complete checkpoint (or why not)."""
    if output_dir is None:
        return ""
    complete = [
        c.path
        for c in step_checkpoints(output_dir)
        if c.complete and (excluding is None or c.path.resolve() != Path(excluding).resolve())
    ]
    if not complete:
        return f"; {output_dir} holds no complete checkpoint to resume from"
    newest = complete[-1]
    config = newest / PRETRAINED_MODEL_DIR / "train_config.json"
    return f"; the newest complete checkpoint is {newest}: resume with --config_path={config} --resume=true"


def check_pretrained_folder(folder: Path, flag: str, *, require_weights: bool = True) -> None:
    """Raise :class:`CheckpointError` naming the file when the ``pretrained_model`` folder is not whole."""
    problem = pretrained_folder_problem(Path(folder), require_weights=require_weights)
    if problem is None:
        return
    run = run_folder_of(folder)
    other = ""
    if run is not None:
        complete = [c.path for c in step_checkpoints(run) if c.complete]
        owner = Path(folder).resolve().parent
        complete = [p for p in complete if p.resolve() != owner]
        if complete:
            other = f"; the run's newest complete checkpoint is {complete[-1] / PRETRAINED_MODEL_DIR}"
    raise CheckpointError(f"{flag}={folder}: {problem}; this checkpoint cannot be loaded{other}")


def check_resumable(step_dir: Path) -> None:
    """Raise :class:`CheckpointError` when the checkpoint a resume names is not complete."""
    problem = checkpoint_problem(Path(step_dir))
    if problem is None:
        return
    run = run_folder_of(step_dir)
    raise CheckpointError(
        f"cannot resume from {step_dir}: {problem} (the save was interrupted)"
        f"{resume_hint(run, excluding=step_dir)}"
    )


def missing_last_hint(config_path: str) -> str:
    """For a ``--config_path`` below a run's missing ``checkpoints/last``: the checkpoint to use instead."""
    parts = Path(config_path).parts
    if LAST_CHECKPOINT_LINK not in parts:
        return ""
    index = parts.index(LAST_CHECKPOINT_LINK)
    if index == 0 or parts[index - 1] != CHECKPOINTS_DIR:
        return ""
    link = Path(*parts[: index + 1])
    if link.exists():
        return ""
    run = link.parent.parent
    if not step_checkpoints(run):
        return ""
    return f"; the run's {CHECKPOINTS_DIR}/{LAST_CHECKPOINT_LINK} link is missing (a save was interrupted){resume_hint(run)}"


def resume_decision(output_dir: Path, steps: int) -> tuple[str, Path | None]:
    """What a re-run of a training job should do with the run folder ``output_dir``.

    * ``("done", <checkpoint>)``: its newest complete checkpoint is of step ``steps``;
    * ``("resume", <checkpoint>)``: resume from its newest complete checkpoint;
    * ``("fresh", None)``: it holds no checkpoint files at all (absent, or a run killed before its
      first save), so it may be started over.

    A folder with checkpoint files but no complete checkpoint raises :class:`CheckpointError`:
    nothing that holds a checkpoint is ever given up for deletion.
    """
    found = step_checkpoints(output_dir)
    complete = [c for c in found if c.complete]
    if complete:
        return ("done" if complete[-1].step == steps else "resume"), complete[-1].path
    if found:
        problems = "; ".join(f"{c.path.name}: {c.problem}" for c in found)
        raise CheckpointError(
            f"{output_dir} holds only partial checkpoints ({problems}); inspect them, then delete the "
            "folder to train from scratch"
        )
    return "fresh", None


@dataclass
class ResumePointConfig:
    """Say what a re-run of a ``lerobot-train`` job does with its run folder.

    Prints ``done <checkpoint>``, ``resume <checkpoint>`` (the newest complete numbered checkpoint,
    whether or not ``checkpoints/last`` exists) or ``fresh`` (no checkpoint files at all); a folder
    holding only partial checkpoints is an error (exit 1), never a folder to delete.
    """

    # the run's folder (lerobot-train's --output_dir)
    output_dir: str = ""
    # the run's total number of steps (lerobot-train's --steps): its last checkpoint means done
    steps: int = 0


def main(argv: list[str] | None = None) -> int:
    """``python -m lerobot_gvla.checkpoints --output_dir=<run> --steps=<N>``."""
    import sys

    from miga_cli import parse

    prog = "python -m lerobot_gvla.checkpoints"
    cfg = parse(ResumePointConfig, argv, prog=prog, argparse_forms=False)
    if not cfg.output_dir or cfg.steps < 1:
        print(f"{prog}: error: --output_dir (a run folder) and --steps (>= 1) are required", file=sys.stderr)
        return 2
    try:
        action, path = resume_decision(Path(cfg.output_dir), cfg.steps)
    except CheckpointError as err:
        print(f"{prog}: error: {err}", file=sys.stderr)
        return 1
    print(action if path is None else f"{action} {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
