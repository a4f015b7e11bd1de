"""The stock pipeline end to end: miga-generate -> lerobot-train (gvla) -> lerobot-eval (miga env)."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

from cli_testlib import TINY_GVLA_ARGS

BIN = Path(sys.executable).parent
TINY = [
    *TINY_GVLA_ARGS,
]


def _run(tool: str, *args: str) -> str:
    env = dict(
        os.environ, HF_HUB_OFFLINE="1", WANDB_MODE="disabled", MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl")
    )
    exe = shutil.which(tool, path=str(BIN)) or tool
    proc = subprocess.run([exe, *args], capture_output=True, text=True, env=env, timeout=900)
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, f"{tool} failed:\n{out[-4000:]}"
    return out


def test_generate_train_and_evaluate_with_lerobots_own_commands(tmp_path):
    data, run, evald = tmp_path / "data", tmp_path / "run", tmp_path / "eval"
    _run(
        "miga-generate",
        "--repo_id=test/pipeline",
        f"--root={data}",
        "--source=expert",
        "--tasks=[Minimal]",
        "--grippers=[franka_hand,cobot_pump]",
        "--episodes_per_cell=1",
        "--image_size=48",
        "--failure_rate=0.0",
    )
    _run("miga-validate", "--repo_id=test/pipeline", f"--root={data}")
    _run(
        "lerobot-train",
        *TINY,
        "--dataset.repo_id=test/pipeline",
        f"--dataset.root={data}",
        "--dataset.video_backend=pyav",
        f"--output_dir={run}",
        "--steps=2",
        "--batch_size=2",
        "--save_freq=2",
        "--num_workers=0",
        "--wandb.enable=false",
    )
    ckpt = run / "checkpoints" / "last" / "pretrained_model"
    assert (ckpt / "config.json").is_file()
    _run(
        "lerobot-eval",
        f"--policy.path={ckpt}",
        "--policy.device=cpu",
        "--env.type=miga",
        "--env.task=Minimal",
        "--env.grippers=[franka_hand,cobot_pump]",
        "--env.image_size=48",
        "--env.episode_length=6",
        "--eval.n_episodes=1",
        "--eval.batch_size=1",
        f"--output_dir={evald}",
    )
    info = json.loads((evald / "eval_info.json").read_text())
    groups = {t["task_group"]: t["metrics"] for t in info["per_task"]}
    assert set(groups) == {"Minimal__franka_panda__franka_hand", "Minimal__franka_panda__cobot_pump"}
    for metrics in groups.values():
        assert len(metrics["successes"]) == 1
