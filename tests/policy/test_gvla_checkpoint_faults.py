"""A run whose save was interrupted: what ``lerobot-train``, the main job and the loaders now do.

The faults are injected into real ``lerobot-train`` processes (``fault_injection/sitecustomize.py``):
a SIGKILL in the window of LeRobot's save between unlinking ``checkpoints/last`` and relinking it,
and a full disk in the middle of a checkpoint. The checks on the files (``lerobot_gvla.checkpoints``)
then run in-process on copies of the run those processes left.
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from cli_testlib import TINY_GVLA_ARGS, refused_line
from lerobot_gvla import register  # noqa: F401  (installs the hooks, as LeRobot's plugin import does)
from lerobot_gvla.checkpoints import (
    CheckpointError,
    check_pretrained_folder,
    checkpoint_problem,
    newest_complete_checkpoint,
    pretrained_folder_problem,
    resume_decision,
)
from lerobot_gvla.checkpoints import main as resume_point_main

pytest.importorskip("accelerate", reason="lerobot-train needs accelerate (lerobot[training])")

BIN = Path(sys.executable).parent
ROOT = Path(__file__).resolve().parents[2]
INJECTION = Path(__file__).parent / "fault_injection"


def _env(**faults: str) -> dict[str, str]:
    env = dict(os.environ, HF_HUB_OFFLINE="1", WANDB_MODE="disabled", **faults)
    env.pop("GVLA_TRACEBACK", None)
    if faults:
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(INJECTION), env.get("PYTHONPATH")]))
    return env


def _train_args(ds_root: Path, out: Path, steps: int) -> list[str]:
    return [
        *TINY_GVLA_ARGS,
        f"--dataset.root={ds_root}",
        "--dataset.repo_id=test/miga_tiny",
        "--batch_size=2",
        "--num_workers=0",
        f"--output_dir={out}",
        f"--steps={steps}",
        "--save_freq=1",
        "--wandb.enable=false",
    ]


def _lerobot_train(*args: str, env: dict[str, str], cwd: Path | None = None) -> subprocess.Popen:
    exe = shutil.which("lerobot-train", path=str(BIN)) or "lerobot-train"
    return subprocess.Popen(
        [exe, *args],
        env=env,
        cwd=cwd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: os.umask(0o022),
    )


def _finish(proc: subprocess.Popen) -> subprocess.CompletedProcess:
    out, err = proc.communicate(timeout=300)
    return subprocess.CompletedProcess(proc.args, proc.returncode, out, err)


@pytest.fixture(scope="module")
def runs(tmp_path_factory) -> dict:
    """Two real runs of 3 steps (a checkpoint per step), started together: one killed in the relink
    window of step 2's save, one whose disk fills during step 2's training state."""
    from gvla_helpers import make_dataset

    base = tmp_path_factory.mktemp("faults")
    ds_root = base / "ds"
    make_dataset(ds_root, episodes=2, frames=6)
    killed, full = base / "killed", base / "full"
    procs = {
        "killed": _lerobot_train(*_train_args(ds_root, killed, 3), env=_env(GVLA_FAULT_KILL_AT_RELINK="2")),
        # 5 safetensors files per checkpoint (weights, 2 normalisers, rng, optimizer): the 9th is step
        # 2's rng state, the first file of its training_state/
        "full": _lerobot_train(*_train_args(ds_root, full, 3), env=_env(GVLA_FAULT_NO_SPACE_AT_WRITE="9")),
    }
    done = {name: _finish(proc) for name, proc in procs.items()}
    return {"ds": ds_root, "killed": killed, "full": full, **{f"{k}_proc": v for k, v in done.items()}}


def _copy(run: Path, tmp_path: Path) -> Path:
    dest = tmp_path / run.name
    shutil.copytree(run, dest, symlinks=True)
    return dest


# --- the kill between unlinking `last` and relinking it --------------------------------------------
def test_killed_in_the_relink_window_leaves_two_complete_checkpoints_and_no_last(runs):
    proc, run = runs["killed_proc"], runs["killed"]
    assert proc.returncode == -signal.SIGKILL, proc.stderr[-3000:]
    checkpoints = run / "checkpoints"
    assert sorted(p.name for p in checkpoints.iterdir()) == ["000001", "000002"]  # no `last`
    assert newest_complete_checkpoint(run) == checkpoints / "000002"
    assert resume_decision(run, 3) == ("resume", checkpoints / "000002")
    assert resume_decision(run, 2) == ("done", checkpoints / "000002")


def test_main_job_train_stage_resumes_from_the_newest_complete_checkpoint(runs, tmp_path):
    """scripts/main.sh's own train() function, run on the killed run: it resumes, deletes nothing."""
    run = _copy(runs["killed"], tmp_path)
    # the copy's train_config.json still names the original folder as output_dir: point it here
    for config in run.rglob("train_config.json"):
        raw = json.loads(config.read_text())
        raw["output_dir"] = str(run)
        config.write_text(json.dumps(raw))
    train_fn = _main_sh_train_function()
    script = f'{train_fn}\nstamp() {{ echo "$@"; }}\nOUT={tmp_path}\nSTEPS=3\ntrain killed gvla\n'
    script = script.replace('dir="$OUT/train_$1"', 'dir="$OUT/$1"')
    proc = subprocess.run(["bash", "-c", script], env=_env(), capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, (proc.stdout + proc.stderr)[-3000:]
    assert "resuming from 000002" in proc.stdout
    checkpoints = run / "checkpoints"
    assert sorted(p.name for p in checkpoints.iterdir()) == ["000001", "000002", "000003", "last"]
    assert (
        os.readlink(checkpoints / "last") == "000003" and checkpoint_problem(checkpoints / "000003") is None
    )
    # a second re-run sees the job done
    proc = subprocess.run(["bash", "-c", script], env=_env(), capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0 and "checkpoint of step 3 exists, skipped" in proc.stdout, proc.stderr


def _main_sh_train_function() -> str:
    text = (ROOT / "scripts" / "main.sh").read_text()
    start = text.index("train() {")
    return text[start : text.index("\n}\n", start) + 3]


def test_main_job_never_deletes_a_folder_that_holds_checkpoint_files(runs, tmp_path):
    run = _copy(runs["killed"], tmp_path)
    for step in ("000001", "000002"):  # every checkpoint partial: nothing to resume, nothing to delete
        (run / "checkpoints" / step / "training_state" / "optimizer_state.safetensors").unlink()
    before = sorted(str(p.relative_to(run)) for p in run.rglob("*"))
    script = (
        f'{_main_sh_train_function()}\nstamp() {{ echo "$@"; }}\nOUT={tmp_path}\nSTEPS=3\ntrain killed gvla\n'
    )
    script = script.replace('dir="$OUT/train_$1"', 'dir="$OUT/$1"')
    proc = subprocess.run(["bash", "-c", script], env=_env(), capture_output=True, text=True, timeout=120)
    assert proc.returncode == 1
    assert (
        "holds only partial checkpoints" in proc.stderr
        and "optimizer_state.safetensors is missing" in proc.stderr
    )
    assert sorted(str(p.relative_to(run)) for p in run.rglob("*")) == before


def test_resume_point_command(runs, tmp_path, capsys):
    assert resume_point_main([f"--output_dir={runs['killed']}", "--steps=3"]) == 0
    assert capsys.readouterr().out.strip() == f"resume {runs['killed'] / 'checkpoints' / '000002'}"
    assert resume_point_main([f"--output_dir={tmp_path / 'never_started'}", "--steps=3"]) == 0
    assert capsys.readouterr().out.strip() == "fresh"
    assert resume_point_main([f"--output_dir={runs['killed']}"]) == 2  # --steps missing


# --- the full disk ---------------------------------------------------------------------------------
def test_full_disk_during_a_save_is_one_line_and_leaves_no_partial_checkpoint(runs):
    proc, run = runs["full_proc"], runs["full"]
    lines = [line for line in proc.stderr.splitlines() if line.strip() and not line.startswith("INFO")]
    assert proc.returncode == 1, proc.stderr[-3000:]
    assert "Traceback" not in proc.stderr, proc.stderr[-3000:]
    checkpoints = run / "checkpoints"
    expected = (
        f"error: saving the checkpoint of step 2 to {checkpoints / '000002'} failed (no space left on the "
        f"device); the partial folder was removed; the newest complete checkpoint is {checkpoints / '000001'}: "
        f"resume with --config_path={checkpoints / '000001' / 'pretrained_model' / 'train_config.json'} "
        "--resume=true"
    )
    assert lines[-1].strip() == expected, proc.stderr[-3000:]
    assert sorted(p.name for p in checkpoints.iterdir()) == ["000001", "last"]
    assert os.readlink(checkpoints / "last") == "000001"


def test_checkpoint_files_follow_the_umask(runs):
    """LeRobot's processor and training-state safetensors are written 0600; the hook gives them 0644."""
    files = [p for p in (runs["full"] / "checkpoints" / "000001").rglob("*") if p.is_file()]
    assert any(p.name == "optimizer_state.safetensors" for p in files)
    assert {oct(p.stat().st_mode & 0o777) for p in files} == {"0o644"}


# --- what a resume or a load says about an incomplete checkpoint -----------------------------------
def test_resume_refusals_name_the_newest_complete_checkpoint(runs, tmp_path):
    """Real lerobot-train resumes (started together): through the missing `last`, and from a partial
    checkpoint; plus a read-only --output_dir refused before the first step."""
    killed = runs["killed"]
    partial = _copy(killed, tmp_path)
    (partial / "checkpoints" / "000002" / "training_state" / "optimizer_state.safetensors").unlink()
    last_config = killed / "checkpoints" / "last" / "pretrained_model" / "train_config.json"
    partial_config = partial / "checkpoints" / "000002" / "pretrained_model" / "train_config.json"
    read_only = _read_only_folder(tmp_path)
    procs = {
        "last": _lerobot_train(f"--config_path={last_config}", "--resume=true", "--steps=3", env=_env()),
        "partial": _lerobot_train(
            f"--config_path={partial_config}", "--resume=true", "--steps=3", env=_env()
        ),
    }
    if read_only is not None:
        args = _train_args(runs["ds"], read_only / "run", 2)
        procs["read_only"] = _lerobot_train(*args, env=_env())
    done = {name: _finish(proc) for name, proc in procs.items()}
    for name, proc in done.items():
        assert proc.returncode == 1 and "Traceback" not in proc.stderr, (name, proc.stderr[-3000:])
    newest = killed / "checkpoints" / "000002"
    resume = f"resume with --config_path={newest / 'pretrained_model' / 'train_config.json'} --resume=true"
    assert done["last"].stderr.strip().splitlines()[-1] == (
        f"error: --config_path={last_config}: no such file; the run's checkpoints/last link is missing (a save "
        f"was interrupted); the newest complete checkpoint is {newest}: {resume}"
    )
    older = partial / "checkpoints" / "000001"
    assert done["partial"].stderr.strip().splitlines()[-1] == (
        f"error: cannot resume from {partial / 'checkpoints' / '000002'}: training_state/optimizer_state."
        "safetensors is missing (the save was interrupted); the newest complete checkpoint is "
        f"{older}: resume with --config_path={older / 'pretrained_model' / 'train_config.json'} --resume=true"
    )
    if read_only is not None:
        last = done["read_only"].stderr.strip().splitlines()[-1]
        assert last.startswith(f"error: --output_dir={read_only / 'run'}: {read_only} is not writable")
        assert "Training:" not in done["read_only"].stderr  # refused before the first step
        _release(read_only)


def _read_only_folder(tmp_path: Path) -> Path | None:
    """A folder this process cannot write: mode 0555, or for root (who ignores modes) a read-only tmpfs."""
    folder = tmp_path / "read_only"
    folder.mkdir()
    if os.geteuid() != 0:
        folder.chmod(0o555)
        return folder
    proc = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", "ro,size=64k", "tmpfs", str(folder)], capture_output=True
    )
    return folder if proc.returncode == 0 else None


def _release(folder: Path) -> None:
    if os.geteuid() == 0:
        subprocess.run(["umount", str(folder)], capture_output=True)
    else:
        folder.chmod(0o755)


@pytest.mark.parametrize(
    ("fault", "problem"),
    [
        ("truncate_weights", r"model\.safetensors is cut short \(\d+ of \d+ bytes\)"),
        ("truncate_header", r"model\.safetensors is cut short \(100 bytes, inside its \d+-byte header\)"),
        ("random_weights", r"model\.safetensors is not a safetensors file \(its header length field"),
        ("garbled_header", r"model\.safetensors is not a safetensors file \(its header is not JSON\)"),
        ("empty_weights", r"model\.safetensors is empty or cut short \(0 bytes\)"),
        ("appended_weights", r"model\.safetensors has 7 bytes after its last tensor"),
        (
            "truncate_normalizer",
            r"policy_preprocessor_step_\d+_normalizer_processor\.safetensors is cut short",
        ),
        ("no_config", r"config\.json is missing"),
        ("bad_config", r"config\.json is not valid JSON"),
        ("no_weights", r"model\.safetensors \(the weights\) is missing"),
    ],
)
def test_a_damaged_checkpoint_is_named_before_it_loads(runs, tmp_path, fault, problem):
    import re

    run = _copy(runs["killed"], tmp_path)
    folder = run / "checkpoints" / "000002" / "pretrained_model"
    assert pretrained_folder_problem(folder) is None
    weights = folder / "model.safetensors"
    normalizer = next(folder.glob("policy_preprocessor_step_*_normalizer_processor.safetensors"))
    damage = {
        "truncate_weights": lambda: os.truncate(weights, weights.stat().st_size - 1000),
        "truncate_header": lambda: os.truncate(weights, 100),
        "random_weights": lambda: weights.write_bytes(b"\xff" * 8 + os.urandom(4096)),
        "garbled_header": lambda: weights.write_bytes(
            (16).to_bytes(8, "little") + os.urandom(16) + b"\0" * 64
        ),
        "empty_weights": lambda: weights.write_bytes(b""),
        "appended_weights": lambda: weights.write_bytes(weights.read_bytes() + b"garbage"),
        "truncate_normalizer": lambda: os.truncate(normalizer, normalizer.stat().st_size // 2),
        "no_config": lambda: (folder / "config.json").unlink(),
        "bad_config": lambda: (folder / "config.json").write_text('{"type": "gv'),
        "no_weights": lambda: weights.unlink(),
    }
    damage[fault]()
    assert re.match(problem, pretrained_folder_problem(folder))
    with pytest.raises(CheckpointError) as err:
        check_pretrained_folder(folder, "--policy.path")
    message = str(err.value)
    assert message.startswith(f"--policy.path={folder}: ") and re.search(problem, message)
    assert message.endswith(
        f"the run's newest complete checkpoint is {run / 'checkpoints' / '000001' / 'pretrained_model'}"
    )


def test_every_loader_refuses_a_damaged_checkpoint_in_one_line(runs, tmp_path):
    """lerobot-eval's and miga-benchmark's route (PreTrainedConfig.from_pretrained), the Python API
    (GVLAPolicy.from_pretrained) and --policy.init_from."""
    from lerobot.configs import PreTrainedConfig

    from lerobot_gvla.cli_hooks import own_error_types
    from lerobot_gvla.configuration_gvla import GVLAConfig
    from lerobot_gvla.modeling_gvla import GVLAPolicy

    assert CheckpointError in own_error_types()  # printed as one line by the plugin's excepthook
    run = _copy(runs["killed"], tmp_path)
    folder = run / "checkpoints" / "000002" / "pretrained_model"
    GVLAPolicy.from_pretrained(folder)  # whole: loads
    os.truncate(folder / "model.safetensors", 5000)
    with pytest.raises(CheckpointError, match=r"model\.safetensors is cut short"):
        PreTrainedConfig.from_pretrained(str(folder))
    with pytest.raises(CheckpointError, match=r"^pretrained path=.*model\.safetensors is cut short"):
        GVLAPolicy.from_pretrained(folder)
    with pytest.raises(CheckpointError, match=r"^--policy\.init_from=.*model\.safetensors is cut short"):
        GVLAConfig(backbone_size="tiny", init_from=str(folder))


def test_lerobot_eval_on_a_truncated_checkpoint_is_one_line(runs, tmp_path):
    run = _copy(runs["killed"], tmp_path)
    folder = run / "checkpoints" / "000002" / "pretrained_model"
    os.truncate(folder / "model.safetensors", 5000)
    line = refused_line(
        "lerobot-eval",
        f"--policy.path={folder}",
        "--env.type=miga",
        "--env.task=Minimal",
        "--policy.device=cpu",
    )
    assert line.startswith(f"error: --policy.path={folder}: model.safetensors is cut short")


# --- the vocabulary's third copy -------------------------------------------------------------------
def test_instances_swapped_in_config_and_processor_are_caught_by_train_config(runs, tmp_path):
    from lerobot_gvla.modeling_gvla import GVLAPolicy
    from lerobot_gvla.vocabulary import GripperVocabularyError

    run = _copy(runs["killed"], tmp_path)
    folder = run / "checkpoints" / "000002" / "pretrained_model"

    def swap(names: list[str]) -> None:
        a, b = names.index("franka_hand"), names.index("ur10_suction_cup")
        names[a], names[b] = names[b], names[a]

    config = json.loads((folder / "config.json").read_text())
    swap(config["gripper_vocabulary"]["instance"])
    (folder / "config.json").write_text(json.dumps(config))
    pre = json.loads((folder / "policy_preprocessor.json").read_text())
    for step in pre["steps"]:
        if step.get("registry_name") == "gvla_gripper_processor":
            swap(step["config"]["model_vocabulary"]["instance"])
    (folder / "policy_preprocessor.json").write_text(json.dumps(pre))
    with pytest.raises(GripperVocabularyError, match=r"config\.json.*train_config\.json.*disagree"):
        GVLAPolicy.from_pretrained(folder)
