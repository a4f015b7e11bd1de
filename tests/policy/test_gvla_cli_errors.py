"""Through the real console scripts: the reason of a refused input is the last line on stderr.

Plus the hooks behind it (``lerobot_gvla.cli_hooks``), checked against the LeRobot and draccus code
they rely on, so that a change there fails here loudly.
"""

from __future__ import annotations

import json
import logging
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from gvla_helpers import make_dataset, make_policy
from lerobot.configs import PreTrainedConfig

from cli_testlib import TINY_GVLA_ARGS

BIN = Path(sys.executable).parent
TINY = [
    *TINY_GVLA_ARGS,
    "--wandb.enable=false",
    "--num_workers=0",
    "--batch_size=2",
    "--steps=1",
]

pytest.importorskip("accelerate", reason="lerobot-train needs accelerate (lerobot[training])")


def _fails(tool: str, *args: str) -> tuple[str, str]:
    """Run a console script that must refuse its input; its stderr and last non-empty stderr line."""
    env = dict(os.environ, HF_HUB_OFFLINE="1", WANDB_MODE="disabled")
    env.pop("GVLA_TRACEBACK", None)
    exe = shutil.which(tool, path=str(BIN)) or tool
    proc = subprocess.run(
        [exe, *args], capture_output=True, text=True, env=env, timeout=300, start_new_session=True
    )
    assert proc.returncode != 0, (proc.stdout + proc.stderr)[-3000:]
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    return proc.stderr, lines[-1]


@pytest.fixture(scope="module")
def dataset(tmp_path_factory) -> Path:
    root = tmp_path_factory.mktemp("cli") / "ds"
    make_dataset(root, episodes=2, frames=4)
    return root


def _train(dataset: Path, tmp_path: Path, *extra: str) -> tuple[str, str]:
    return _fails(
        "lerobot-train",
        *TINY,
        f"--dataset.root={dataset}",
        "--dataset.repo_id=test/miga_tiny",
        f"--output_dir={tmp_path / 'run'}",
        *extra,
    )


def test_config_error_reason_is_the_last_line(dataset, tmp_path):
    stderr, last = _train(dataset, tmp_path, "--policy.backbone=pi07")
    assert "Invalid backbone 'pi07'; valid: pi05, pi0" in last, stderr[-2000:]
    assert "libtorchcodec loading traceback" not in stderr  # reduced to one line at plugin import
    stderr, last = _train(
        dataset,
        tmp_path,
        "--policy.fixed_gripper={platform: ur10, type: parallel_jaw, instance: ur10_suction_cup}",
    )
    assert "'ur10_suction_cup' is a 'suction' gripper, not 'parallel_jaw'" in last, stderr[-2000:]


def test_dataset_refused_before_training_in_one_line(dataset, tmp_path):
    bad = tmp_path / "bad"
    shutil.copytree(dataset, bad)
    stats_file = bad / "meta" / "stats.json"
    stats = json.loads(stats_file.read_text())
    stats["observation.gripper.instance"]["max"] = [99]
    stats_file.write_text(json.dumps(stats))
    stderr, last = _train(bad, tmp_path)
    assert last.startswith("error: ") and "observation.gripper.instance" in last and "99" in last, stderr
    assert "Traceback" not in stderr and not (tmp_path / "run" / "checkpoints").exists()


def test_eval_selection_errors_are_one_line(tmp_path):
    ckpt = tmp_path / "ckpt"
    make_policy().save_pretrained(ckpt)
    common = [
        f"--policy.path={ckpt}",
        "--policy.device=cpu",
        "--env.type=miga",
        f"--output_dir={tmp_path / 'e'}",
    ]
    stderr, last = _fails("lerobot-eval", *common, "--env.task=Minimal", "--env.grippers=[nope_gripper]")
    assert last.startswith("error: unknown gripper instance 'nope_gripper'; known"), stderr[-2000:]
    assert "Traceback" not in stderr
    stderr, last = _fails("lerobot-eval", *common, "--env.task=NoSuch")
    assert last.startswith("error: --env.task='NoSuch' selects no task; valid: all, flat"), stderr[-2000:]


# --- the hooks themselves ---------------------------------------------------------------------------
def test_hooks_still_match_lerobot_and_draccus():
    from lerobot_gvla import cli_hooks

    cli_hooks.check_hooks()


def test_draccus_parse_error_names_its_cause():
    from dataclasses import dataclass

    import draccus
    from draccus.utils import DecodingError

    from lerobot_gvla import register  # noqa: F401  (installs the hooks, as LeRobot's plugin import does)

    @dataclass
    class Pipeline:  # how lerobot-train's config holds its policy
        policy: PreTrainedConfig | None = None

    with pytest.raises(DecodingError) as err:
        draccus.parse(Pipeline, args=["--policy.type=gvla", "--policy.backbone=pi07"])
    last = str(err.value).splitlines()[-1]
    assert last.endswith("GVLAConfig using the given arguments: Invalid backbone 'pi07'; valid: pi05, pi0"), (
        last
    )


def test_own_errors_print_one_line_others_keep_their_traceback(capsys, monkeypatch):
    from lerobot_gvla import cli_hooks, register  # noqa: F401
    from lerobot_gvla.vocabulary import GripperVocabularyError

    seen = []
    monkeypatch.setattr(cli_hooks, "_installed", False)
    monkeypatch.setattr(sys, "excepthook", lambda *a: seen.append(a[0]))
    cli_hooks.install()
    try:
        raise GripperVocabularyError("the reason") from KeyError("x")
    except GripperVocabularyError as e:
        sys.excepthook(type(e), e, e.__traceback__)
    assert capsys.readouterr().err.strip() == "error: 'x'"  # the root of the raise-from chain
    try:
        raise GripperVocabularyError("the reason")
    except GripperVocabularyError as e:
        sys.excepthook(type(e), e, e.__traceback__)
    assert capsys.readouterr().err.strip() == "error: the reason" and not seen
    err = RuntimeError("a bug")
    sys.excepthook(RuntimeError, err, None)
    assert seen == [RuntimeError]  # handed to the previous hook (a full traceback)
    monkeypatch.setenv("GVLA_TRACEBACK", "1")
    sys.excepthook(GripperVocabularyError, GripperVocabularyError("r"), None)
    assert seen == [RuntimeError, GripperVocabularyError]


def test_torchcodec_warning_is_one_line(monkeypatch, caplog):
    import importlib

    from lerobot.utils import import_utils

    from lerobot_gvla import cli_hooks

    cli_hooks.install()
    for f in logging.getLogger(cli_hooks.TORCHCODEC_LOGGER).filters:
        if isinstance(f, cli_hooks.TorchcodecNoiseFilter):
            monkeypatch.setattr(f, "reported", False)
    real = importlib.import_module

    def broken(name, *args, **kwargs):
        if name == "torchcodec":
            raise RuntimeError(
                "Could not load libtorchcodec. Likely causes:\n" + "\n".join(["  detail"] * 80)
            )
        return real(name, *args, **kwargs)

    monkeypatch.setattr(import_utils.importlib, "import_module", broken)
    with caplog.at_level(logging.WARNING, logger=cli_hooks.TORCHCODEC_LOGGER):
        assert import_utils.get_safe_default_video_backend() == "pyav"
        import_utils.get_safe_default_video_backend()
    messages = [r.getMessage() for r in caplog.records if r.name == cli_hooks.TORCHCODEC_LOGGER]
    assert messages == [cli_hooks.TORCHCODEC_ONE_LINE]
