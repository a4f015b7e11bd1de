"""lerobot-eval on grippers a checkpoint never trained on: a warning naming them, or a one-line refusal."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "policy"))

from gvla_helpers import make_config, make_dataset

from miga_taxonomy import default_taxonomy

BIN = Path(sys.executable).parent
LOCAL = {
    "platform": ["franka_panda", "ur10", "ur5"],
    "type": ["parallel_jaw", "suction", "three_finger"],
    "instance": ["franka_hand", "ur10_suction_cup", "robotiq_3f"],
}


def _checkpoint(tmp_path: Path, **config) -> Path:
    """A GVLA checkpoint (weights, config, processors) made for a small dataset, as lerobot-train saves it."""
    from lerobot_gvla.modeling_gvla import GVLAPolicy
    from lerobot_gvla.processor_gvla import make_gvla_pre_post_processors

    ds = make_dataset(
        tmp_path / "ds", episodes=3, frames=2, vocabulary=config.pop("dataset_vocabulary", None)
    )
    cfg = make_config(**config)
    policy = GVLAPolicy(cfg, dataset_meta=ds.meta)
    pre, post = make_gvla_pre_post_processors(cfg, dataset_stats=ds.meta.stats, dataset_meta=ds.meta)
    ckpt = tmp_path / "ckpt"
    policy.save_pretrained(ckpt)
    pre.save_pretrained(ckpt)
    post.save_pretrained(ckpt)
    return ckpt


def _eval(ckpt: Path, out: Path, gripper: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, HF_HUB_OFFLINE="1", MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl"))
    args = [
        shutil.which("lerobot-eval", path=str(BIN)) or "lerobot-eval",
        f"--policy.path={ckpt}",
        "--policy.device=cpu",
        "--env.type=miga",
        "--env.task=Minimal",
        f"--env.grippers=[{gripper}]",
        "--env.image_size=64",
        "--env.episode_length=4",
        "--eval.n_episodes=1",
        "--eval.batch_size=1",
        f"--output_dir={out}",
    ]
    return subprocess.run(args, capture_output=True, text=True, env=env, timeout=600, start_new_session=True)


def test_unseen_instance_is_named_at_start_up(tmp_path):
    ckpt = _checkpoint(tmp_path)
    proc = _eval(ckpt, tmp_path / "eval", "robotiq_2f85")
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, out[-3000:]
    warnings = [line for line in out.splitlines() if "never trained on" in line]
    assert len(warnings) == 1, warnings
    assert "gripper instance 'robotiq_2f85' (type 'parallel_jaw')" in warnings[0]
    assert "P(g)" in warnings[0] and "'parallel_jaw' adapter pool" in warnings[0]


def test_unknown_type_is_refused_in_one_line(tmp_path):
    tax = default_taxonomy()
    ckpt = _checkpoint(
        tmp_path,
        dataset_vocabulary=LOCAL,
        gripper_vocabulary=LOCAL,
        gripper_instance_types={n: tax.type_of(n) for n in LOCAL["instance"]},
        gripper_descriptors={n: list(tax.instance(n).descriptor()) for n in LOCAL["instance"]},
        gripper_descriptions={},
    )
    proc = _eval(ckpt, tmp_path / "eval", "soft_2f")
    assert proc.returncode != 0
    last = [line for line in proc.stderr.splitlines() if line.strip()][-1]
    assert last.startswith("error: ") and "'soft'" in last, proc.stderr[-3000:]
    assert "known types: parallel_jaw, suction, three_finger" in last
    assert "Traceback" not in proc.stderr
