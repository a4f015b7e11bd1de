"""A mistyped local checkpoint path is refused in one line naming what is valid, not handed to the Hub.

Through the real console scripts (``lerobot-eval``, ``lerobot-train``, ``miga-benchmark``: the
plugin's hooks are installed by LeRobot's own plugin import), started together to share their
start-up time; then the checks behind them in this process, including that a hub id still reaches
LeRobot's Hub code.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from lerobot.configs import PreTrainedConfig

from lerobot_gvla import register  # noqa: F401  (installs the hooks, as LeRobot's plugin import does)
from lerobot_gvla.cli_hooks import (
    CHECKPOINT_VALID,
    CheckpointPathError,
    check_checkpoint_path,
    looks_local,
    surely_local,
)

BIN = Path(sys.executable).parent
MISTYPED = "outputs/nope"
ONE_LINE = f"error: --policy.path={MISTYPED}: no such checkpoint folder ({CHECKPOINT_VALID})"
COMMANDS = {
    "lerobot-eval": ["--env.type=miga", "--env.task=Minimal", "--policy.device=cpu"],
    "lerobot-train": ["--dataset.repo_id=test/miga_tiny", "--policy.device=cpu", "--wandb.enable=false"],
    "miga-benchmark": ["--env.task=Minimal", "--policy.device=cpu"],
}


@pytest.fixture(scope="module")
def refused(tmp_path_factory) -> dict[str, subprocess.CompletedProcess]:
    """Each command run with ``--policy.path=outputs/nope`` in an empty folder (all at once)."""
    cwd = tmp_path_factory.mktemp("cwd")
    env = dict(os.environ, HF_HUB_OFFLINE="1", WANDB_MODE="disabled")
    env.pop("GVLA_TRACEBACK", None)
    procs = {
        name: subprocess.Popen(
            [shutil.which(name, path=str(BIN)) or name, f"--policy.path={MISTYPED}", *args],
            cwd=cwd,
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for name, args in COMMANDS.items()
    }
    out = {}
    for name, proc in procs.items():
        stdout, stderr = proc.communicate(timeout=300)
        out[name] = subprocess.CompletedProcess(proc.args, proc.returncode, stdout, stderr)
    return out


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_mistyped_policy_path_is_one_line(refused, command):
    proc = refused[command]
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert proc.returncode == 1, proc.stderr[-3000:]
    assert lines[-1] == ONE_LINE, proc.stderr[-3000:]
    assert "Traceback" not in proc.stderr and "Repo id" not in proc.stderr, proc.stderr[-3000:]
    assert len(lines) <= 8, proc.stderr  # start-up notices (a warning or two) and the reason


# --- the checks behind it -----------------------------------------------------------------------------
def test_what_looks_local(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for local in ("outputs/nope", "outputs", "./ckpt", "../ckpt", "/abs/ckpt", "~/ckpt", "a/b/c"):
        assert surely_local(local) and looks_local(local), local
    assert looks_local("ckpt") and not surely_local("ckpt")  # a bare name: maybe a hub id
    assert not looks_local("user/repo")  # a hub id, while ./user does not exist
    (tmp_path / "user").mkdir()
    assert looks_local("user/repo") and not surely_local("user/repo")  # either: the Hub is asked


def test_folder_refusals_say_what_is_wrong(tmp_path):
    run = tmp_path / "run"
    (run / "checkpoints" / "last" / "pretrained_model").mkdir(parents=True)
    (run / "checkpoints" / "last" / "pretrained_model" / "config.json").write_text("{}")
    with pytest.raises(
        CheckpointPathError, match=r"no config.json in it\); did you mean .*last/pretrained_model"
    ):
        check_checkpoint_path("--policy.path", run)
    with pytest.raises(CheckpointPathError, match="a file, not a checkpoint folder"):
        check_checkpoint_path(
            "--policy.path", run / "checkpoints" / "last" / "pretrained_model" / "config.json"
        )
    check_checkpoint_path("--policy.path", run / "checkpoints" / "last" / "pretrained_model")  # a checkpoint
    check_checkpoint_path("--policy.path", "someuser/somerepo")  # a hub id: left to the Hub code


def test_from_pretrained_refuses_a_missing_folder_and_loads_a_real_one(tmp_path):
    from lerobot_gvla.configuration_gvla import GVLAConfig

    with pytest.raises(CheckpointPathError, match=r"pretrained path=.*nope: no such checkpoint folder"):
        PreTrainedConfig.from_pretrained(str(tmp_path / "nope"))
    GVLAConfig(backbone_size="tiny", device="cpu").save_pretrained(tmp_path / "ckpt")  # its config.json
    assert PreTrainedConfig.from_pretrained(tmp_path / "ckpt").type == "gvla"


def test_a_hub_id_still_reaches_the_hub_code(monkeypatch):
    import huggingface_hub
    from huggingface_hub import constants

    monkeypatch.setattr(constants, "HF_HUB_OFFLINE", True)  # no network here: the Hub client refuses
    with pytest.raises(Exception) as err:
        PreTrainedConfig.from_pretrained("someuser/somerepo")
    assert isinstance(err.value, huggingface_hub.errors.LocalEntryNotFoundError), repr(err.value)


def test_a_folder_below_an_existing_one_is_tried_on_the_hub_then_refused(tmp_path, monkeypatch):
    from huggingface_hub import constants

    monkeypatch.setattr(constants, "HF_HUB_OFFLINE", True)
    monkeypatch.chdir(tmp_path)
    (tmp_path / "user").mkdir()
    for name in ("user/repo", "ckpt"):
        with pytest.raises(
            CheckpointPathError, match="no such checkpoint folder, and the Hub did not provide"
        ):
            PreTrainedConfig.from_pretrained(name)


def test_config_path_refusals(tmp_path, monkeypatch):
    from lerobot.configs import parser

    monkeypatch.chdir(tmp_path)
    for missing in ("outputs/nope", "train.yaml", "configs/train.json"):
        with pytest.raises(CheckpointPathError, match=f"--config_path={missing}: no such config file"):
            parser.extract_path_fields_from_config(missing, ["policy"])
    folder = tmp_path / "pretrained_model"
    folder.mkdir()
    with pytest.raises(CheckpointPathError, match="no train_config.json in that folder"):
        parser.extract_path_fields_from_config(str(folder), ["policy"])
    (tmp_path / "train.yaml").write_text("seed: 1\n")
    assert parser.extract_path_fields_from_config("train.yaml", ["policy"]) == "train.yaml"
    assert parser.extract_path_fields_from_config("someuser/somerepo", ["policy"]) == "someuser/somerepo"


def test_init_from_is_checked_the_same_way(tmp_path):
    from lerobot_gvla.configuration_gvla import GVLAConfig

    with pytest.raises(
        CheckpointPathError, match=r"--policy.init_from=outputs/nope: no such checkpoint folder"
    ):
        GVLAConfig(backbone_size="tiny", init_from="outputs/nope")
