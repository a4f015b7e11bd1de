"""Shared fixtures of the MiGA dataset tests: tiny datasets written once per session."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import numpy as np
import pytest

os.environ.setdefault("HF_HUB_OFFLINE", "1")
os.environ.setdefault("SVT_LOG", "1")
os.environ.setdefault("MUJOCO_GL", "egl")

from miga_dataset.scripts._common import quiet_codecs

quiet_codecs()

IMAGE_SIZE = 48  # x265 "lossless" HEVC is not exact on 32x32 frames (depth), it is from 48 up


def synthetic_plan(repo_id: str = "test/miga_synth", **kw):
    from miga_dataset.generate import GenerationPlan

    base = dict(
        repo_id=repo_id,
        tasks=["SyntheticLift"],
        platforms=["franka_panda"],
        grippers=["franka_hand", "ur10_suction_cup"],
        episodes_per_cell=3,
        episodes_per_part=3,
        failure_rate=0.2,
        seed=7,
        source="synthetic",
        source_options={"image_size": IMAGE_SIZE, "episode_length": [8, 12]},
    )
    base.update(kw)
    return GenerationPlan(**base)


@pytest.fixture(scope="session")
def synth_dataset(tmp_path_factory) -> tuple[Path, object]:
    """A generated synthetic MiGA dataset (2 grippers x 3 episodes, one injected failure)."""
    from miga_dataset.generate import generate

    root = tmp_path_factory.mktemp("synth") / "ds"
    plan = synthetic_plan()
    generate(plan, root, num_workers=0, progress=False)
    return root, plan


@pytest.fixture
def synth_copy(synth_dataset, tmp_path) -> Path:
    """A private copy of the synthetic dataset, free to corrupt."""
    root, _ = synth_dataset
    dst = tmp_path / "copy"
    shutil.copytree(root, dst)
    return dst


def make_plain_dataset(
    root: Path,
    repo_id: str,
    *,
    n_episodes: int = 2,
    length: int = 6,
    seed: int = 0,
    task: str = "pick up the cube",
    robot_type: str | None = "my_arm",
    state_dim: int = 8,
    action_dim: int = 7,
    images: bool = False,
    named: bool = True,
) -> Path:
    """A user's own LeRobotDataset (no MiGA metadata): one RGB camera (a video, or images in the
    parquet files), an 8-D state and a 7-D action by default.

    ``named``: an 8-D state / 7-D action carry the MiGA eef names (miga-tag refuses them unnamed:
    their layout cannot be known); other sizes, or ``named=False``, are unnamed."""
    from lerobot.datasets import LeRobotDataset

    from miga_dataset.schema import ACTION_NAMES, STATE_NAMES

    feats = {
        "observation.images.front": {
            "dtype": "image" if images else "video",
            "shape": (IMAGE_SIZE, IMAGE_SIZE, 3),
            "names": ["height", "width", "channels"],
        },
        "observation.state": {
            "dtype": "float32",
            "shape": (state_dim,),
            "names": list(STATE_NAMES) if named and state_dim == len(STATE_NAMES) else None,
        },
        "action": {
            "dtype": "float32",
            "shape": (action_dim,),
            "names": list(ACTION_NAMES) if named and action_dim == len(ACTION_NAMES) else None,
        },
    }
    rng = np.random.default_rng(seed)
    ds = LeRobotDataset.create(
        repo_id,
        fps=10,
        features=feats,
        root=root,
        robot_type=robot_type,
        video_backend="pyav",
        use_videos=not images,
    )
    for _ in range(n_episodes):
        for _ in range(length):
            ds.add_frame(
                {
                    "observation.images.front": rng.integers(
                        0, 255, (IMAGE_SIZE, IMAGE_SIZE, 3), dtype=np.uint8
                    ),
                    "observation.state": rng.normal(size=state_dim).astype(np.float32),
                    "action": rng.normal(size=action_dim).astype(np.float32),
                    "task": task,
                }
            )
        ds.save_episode(parallel_encoding=False)
    ds.finalize()
    return root


def tree_digest(root: Path) -> dict[str, tuple[int, int]]:
    """(size, mtime_ns) of every file under ``root``: equal digests mean untouched files."""
    return {
        str(p.relative_to(root)): (p.stat().st_size, p.stat().st_mtime_ns)
        for p in sorted(root.rglob("*"))
        if p.is_file()
    }


def leftovers(parent: Path, name: str) -> list[str]:
    """Hidden staging folders our writers could leave beside ``parent/name``."""
    return [p.name for p in parent.iterdir() if p.name.startswith(f".{name}.")]
