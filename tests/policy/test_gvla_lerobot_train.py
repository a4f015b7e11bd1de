"""The real ``lerobot-train`` entry point: train tiny, checkpoint, resume, adapt; load like lerobot-eval."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import torch
from gvla_helpers import make_dataset

from cli_testlib import TINY_GVLA_ARGS
from miga_taxonomy import default_taxonomy

LEROBOT_TRAIN = shutil.which("lerobot-train", path=str(Path(sys.executable).parent)) or "lerobot-train"
TINY = [
    *TINY_GVLA_ARGS,
]

pytest.importorskip("accelerate", reason="lerobot-train needs accelerate (lerobot[training])")


def _run(args: list[str], log: Path) -> str:
    env = dict(os.environ, HF_HUB_OFFLINE="1", WANDB_MODE="disabled")
    proc = subprocess.run([LEROBOT_TRAIN, *args], capture_output=True, text=True, env=env, timeout=600)
    log.write_text(proc.stdout + proc.stderr)
    assert proc.returncode == 0, (proc.stdout + proc.stderr)[-4000:]
    return proc.stdout + proc.stderr


def _logged(log: str, name: str) -> list[float]:
    """The values of one logged metric, in order (lerobot-train averages them over each log period)."""
    return [float(v) for v in re.findall(rf"(?<![\w/]){name}:([-0-9.e]+)", log)]


FAST = [
    "--policy.optimizer_lr=1e-3",
    "--policy.scheduler_warmup_steps=1",
    "--policy.scheduler_decay_steps=1000",
]


def test_lerobot_train_checkpoint_resume_adapt_and_eval_load(tmp_path):
    ds_root = tmp_path / "ds"
    make_dataset(ds_root, episodes=3, frames=8)
    out = tmp_path / "run"
    common = [
        f"--dataset.root={ds_root}",
        "--dataset.repo_id=test/miga_tiny",
        "--batch_size=4",
        "--num_workers=0",
    ]
    log = _run(
        [*TINY, *FAST, *common, f"--output_dir={out}", "--steps=40", "--save_freq=20", "--log_freq=5"],
        tmp_path / "a.log",
    )
    for part in ("loss_action", "loss_gripper", "loss_lb"):
        assert len(_logged(log, part)) == 8, part
    losses, gripper = _logged(log, "loss"), _logged(log, "loss_gripper")
    # one batch's flow-matching loss is noisy (random noise and time per sample): compare the first and
    # the last two log periods (5 steps each)
    assert len(losses) == 8 and sum(losses[-2:]) < sum(losses[:2]), losses
    assert sum(gripper[-2:]) < sum(gripper[:2]), gripper
    ckpt = out / "checkpoints" / "last" / "pretrained_model"
    assert (ckpt / "model.safetensors").is_file() and (ckpt / "policy_preprocessor.json").is_file()
    assert "gvla_gripper_processor" in (ckpt / "policy_preprocessor.json").read_text()

    # resume from the last checkpoint
    log = _run(
        [f"--config_path={ckpt / 'train_config.json'}", "--resume=true", "--steps=46"], tmp_path / "b.log"
    )
    assert "step:45 " in log
    assert (out / "checkpoints" / "000046").is_dir()

    # adapt the checkpoint to an unseen parallel-jaw gripper, training only the gripper parts
    vocab = default_taxonomy().vocabulary()
    vocab["instance"].append("new_jaw")
    new_root = tmp_path / "ds_new"
    make_dataset(
        new_root,
        grippers=[("franka_panda", "new_jaw")],
        episodes=2,
        frames=16,
        vocabulary=vocab,
        instance_types={"new_jaw": "parallel_jaw"},
        repo_id="test/miga_new",
    )
    adapt_out = tmp_path / "adapt"
    log = _run(
        [
            "--policy.type=gvla",
            f"--policy.init_from={out / 'checkpoints' / 'last' / 'pretrained_model'}",
            "--policy.adapt_instances=[new_jaw]",
            "--policy.train_mode=gripper",
            "--policy.device=cpu",
            "--policy.push_to_hub=false",
            f"--dataset.root={new_root}",
            "--dataset.repo_id=test/miga_new",
            "--batch_size=4",
            "--num_workers=0",
            f"--output_dir={adapt_out}",
            "--policy.optimizer_lr=1e-2",
            "--policy.scheduler_warmup_steps=1",
            "--steps=12",
            "--save_freq=12",
            "--log_freq=4",
        ],
        tmp_path / "c.log",
    )
    assert "new gripper instance(s) ['new_jaw']" in log
    # only the gripper parts train: the gripper-type loss of the new gripper's data falls fast (the
    # action loss moves little in 12 steps of flow-matching noise)
    gripper = _logged(log, "loss_gripper")
    assert len(gripper) == 3 and gripper[-1] < 0.5 * gripper[0], gripper

    # load the adapted checkpoint the way lerobot-eval does (config from path, processors from path)
    from lerobot.configs import PreTrainedConfig
    from lerobot.datasets import LeRobotDataset
    from lerobot.policies.factory import make_policy, make_pre_post_processors

    from lerobot_gvla import register  # noqa: F401  (what LeRobot's plugin discovery imports)

    adapted = adapt_out / "checkpoints" / "last" / "pretrained_model"
    cfg = PreTrainedConfig.from_pretrained(adapted)
    cfg.pretrained_path = adapted
    ds = LeRobotDataset("test/miga_new", root=new_root)
    policy = make_policy(cfg, ds_meta=ds.meta)
    assert policy.config.gripper_vocabulary["instance"][-1] == "new_jaw"
    pre, post = make_pre_post_processors(
        cfg,
        pretrained_path=str(adapted),
        preprocessor_overrides={
            "device_processor": {"device": "cpu"},
            "rename_observations_processor": {"rename_map": {}},
        },
    )
    item = ds[0]
    batch = {k: (v[None] if isinstance(v, torch.Tensor) else [v]) for k, v in item.items() if k != "action"}
    action = post(policy.select_action(pre(batch)))
    assert action.shape == (1, 7) and torch.isfinite(action).all()
