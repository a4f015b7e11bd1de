"""Helpers of the analysis tests: a small MiGA-like dataset and tiny saved GVLA checkpoints."""

from __future__ import annotations

import sys
from pathlib import Path

import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "policy"))

from gvla_helpers import make_dataset, make_policy

REPO_ID = "test/miga_analysis"
# two parallel-jaw instances (one is the probe's held-out gripper), a suction cup and a three-finger hand
GRIPPERS = [
    ("franka_panda", "franka_hand"),
    ("ur10", "ur10_suction_cup"),
    ("ur5", "robotiq_3f"),
    ("franka_panda", "robotiq_2f85"),
]


def analysis_dataset(root: Path, episodes: int = 8, frames: int = 6):
    """A LeRobotDataset with ``episodes`` episodes cycling over :data:`GRIPPERS`."""
    return make_dataset(root, grippers=GRIPPERS, episodes=episodes, frames=frames, repo_id=REPO_ID)


def save_checkpoint(out: Path, dataset, **overrides) -> Path:
    """A tiny GVLA checkpoint folder (policy + processors) for ``dataset``, as lerobot-train saves one.

    The MoA up-projections get random weights (a fresh MoA adds exactly nothing), so the gripper
    changes the actions the way a trained checkpoint's would.
    """
    from lerobot_gvla.processor_gvla import make_gvla_pre_post_processors

    policy = make_policy(**overrides)
    with torch.no_grad():
        for moa in (policy.moa or {}).values():
            for pool in (moa.gripper_adapters, moa.platform_adapters):
                if pool is not None:
                    pool.up_weight.normal_(std=0.5)
    pre, post = make_gvla_pre_post_processors(
        policy.config, dataset_stats=dataset.meta.stats, dataset_meta=dataset.meta
    )
    policy.save_pretrained(out)
    pre.save_pretrained(out)
    post.save_pretrained(out)
    return out
