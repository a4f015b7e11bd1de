"""What the tests that run LeRobot's console scripts share: the tiny gvla flags of ``lerobot-train``
and a runner of the venv's console scripts."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

#: the venv's console scripts (lerobot-train, miga-*, ...) sit beside its interpreter
BIN = Path(sys.executable).parent

#: a gvla small enough that a few ``lerobot-train`` steps take seconds on a CPU (8 query heads:
#: LeRobot's joint attention assumes them; head_dim = width / 8)
TINY_GVLA_ARGS: tuple[str, ...] = (
    "--policy.type=gvla",
    "--policy.backbone_size=tiny",
    "--policy.device=cpu",
    "--policy.push_to_hub=false",
    "--policy.chunk_size=4",
    "--policy.n_action_steps=4",
    "--policy.tiny_width=64",
    "--policy.tiny_depth=2",
    "--policy.tiny_expert_width=32",
    "--policy.tiny_vision_width=32",
    "--policy.tiny_vision_depth=1",
    "--policy.tiny_vision_heads=2",
    "--policy.tiny_patch_size=16",
)


def run_console_script(name: str, *args: str, timeout: int = 600) -> str:
    """Run console script ``name`` offline (no hub, no wandb); assert it succeeds; its stdout + stderr."""
    env = dict(os.environ, HF_HUB_OFFLINE="1", WANDB_MODE="disabled")
    exe = shutil.which(name, path=str(BIN)) or name
    proc = subprocess.run([exe, *args], capture_output=True, text=True, env=env, timeout=timeout)
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, f"{name} {' '.join(args)} failed:\n{out[-4000:]}"
    return out


def refused_line(name: str, *args: str, timeout: int = 300) -> str:
    """Run console script ``name`` offline; assert it is refused in one line (exit status 1, no
    traceback) and return that last line of its stderr."""
    env = dict(os.environ, HF_HUB_OFFLINE="1", WANDB_MODE="disabled")
    env.pop("GVLA_TRACEBACK", None)
    exe = shutil.which(name, path=str(BIN)) or name
    proc = subprocess.run([exe, *args], capture_output=True, text=True, env=env, timeout=timeout)
    assert proc.returncode == 1 and "Traceback" not in proc.stderr, proc.stderr[-3000:]
    assert "Making environment" not in proc.stderr + proc.stdout  # refused before any env starts
    return proc.stderr.strip().splitlines()[-1]
