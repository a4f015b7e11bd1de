"""Fixtures: a tiny, untrained LeRobot ACT checkpoint that consumes the miga env's observations."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

BIN = Path(sys.executable).parent
#: the selection every end-to-end test here evaluates (two cells, short episodes, small images)
ENV_ARGS = [
    "--env.type=miga",
    "--env.task=Minimal",
    "--env.grippers=[franka_hand,cobot_pump]",
    "--env.image_size=32",
    "--env.episode_length=8",
]


def run_tool(tool: str, *args: str, timeout: int = 600) -> str:
    env = dict(
        os.environ, HF_HUB_OFFLINE="1", WANDB_MODE="disabled", MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl")
    )
    exe = shutil.which(tool, path=str(BIN)) or tool
    proc = subprocess.run([exe, *args], capture_output=True, text=True, env=env, timeout=timeout)
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, f"{tool} failed:\n{out[-4000:]}"
    return out


def save_tiny_act(path: Path, image_size: int = 32) -> Path:
    """An untrained ACT (tiny dims, no pretrained backbone) with its processors, as lerobot-train saves one."""
    import torch
    from lerobot.policies import make_policy, make_pre_post_processors
    from lerobot.policies.act.configuration_act import ACTConfig

    from lerobot_gvla.env_config import MigaEnvConfig

    torch.manual_seed(0)
    env_cfg = MigaEnvConfig(task="Minimal", grippers=["franka_hand"], image_size=image_size)
    cfg = ACTConfig(
        device="cpu",
        push_to_hub=False,
        chunk_size=4,
        n_action_steps=4,
        dim_model=32,
        n_heads=2,
        dim_feedforward=64,
        n_encoder_layers=1,
        n_decoder_layers=1,
        n_vae_encoder_layers=1,
        latent_dim=8,
        pretrained_backbone_weights=None,
    )
    policy = make_policy(cfg, env_cfg=env_cfg)
    pre, post = make_pre_post_processors(policy.config)
    path.mkdir(parents=True, exist_ok=True)
    policy.save_pretrained(path)
    pre.save_pretrained(path)
    post.save_pretrained(path)
    return path


@pytest.fixture(scope="session")
def act_checkpoint(tmp_path_factory) -> Path:
    return save_tiny_act(tmp_path_factory.mktemp("act") / "pretrained_model")
