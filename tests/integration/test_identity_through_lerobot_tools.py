"""The gripper identity survives LeRobot's own dataset tools and reaches a gvla policy by name.

No MiGA code runs between the tools and the training run: two recordings tagged with ``miga-tag``
and merged by LeRobot's ``aggregate_datasets``, and a ``miga-generate`` dataset edited by
``lerobot-edit-dataset`` (delete_episodes, split, remove_feature, merge). Each result trains a tiny
gvla with the real ``lerobot-train``; the checkpoint's saved preprocessor must then give every
episode's frames that episode's gripper by name (the truth is taken from the untouched source, not
from the edited dataset), and swapping the gripper keys of a frame must change the predicted action.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np
import pytest
import torch

os.environ.setdefault("HF_HUB_OFFLINE", "1")
os.environ.setdefault("MUJOCO_GL", "egl")

import lerobot_policy_gvla  # noqa: F401  (what LeRobot's plugin discovery imports: registers gvla)
from cli_testlib import TINY_GVLA_ARGS
from cli_testlib import run_console_script as _cli
from miga_taxonomy import GRIPPER_KEYS, GRIPPER_LEVELS, default_taxonomy, feature_vocabulary

pytest.importorskip("accelerate", reason="lerobot-train needs accelerate (lerobot[training])")

IMG = 48
TINY = [
    *TINY_GVLA_ARGS,
    "--policy.num_inference_steps=2",
    "--policy.optimizer_lr=3e-4",
    "--policy.scheduler_warmup_steps=1",
]


def _plain_recording(root: Path, repo_id: str, seed: int, episodes: int = 2, frames: int = 8) -> Path:
    """A user's own LeRobotDataset: one camera (images), 8-D state, 7-D action, no MiGA metadata."""
    from lerobot.datasets import LeRobotDataset

    feats = {
        "observation.images.front": {
            "dtype": "image",
            "shape": (IMG, IMG, 3),
            "names": ["height", "width", "channels"],
        },
        "observation.state": {"dtype": "float32", "shape": (8,), "names": None},
        "action": {"dtype": "float32", "shape": (7,), "names": None},
    }
    ds = LeRobotDataset.create(
        repo_id, fps=20, features=feats, root=root, robot_type="sim_arm", use_videos=False
    )
    rng = np.random.default_rng(seed)
    for _ in range(episodes):
        for _ in range(frames):
            ds.add_frame(
                {
                    "observation.images.front": rng.integers(0, 255, (IMG, IMG, 3), dtype=np.uint8),
                    "observation.state": rng.normal(size=8).astype(np.float32),
                    "action": np.clip(rng.normal(scale=0.3, size=7), -1, 1).astype(np.float32),
                    "task": "pick up the box",
                }
            )
        ds.save_episode()
    ds.finalize()
    return root


def _episode_actions(repo_id: str, root: Path) -> list[np.ndarray]:
    """Each episode's action column: a fingerprint that identifies an episode across edits."""
    from lerobot.datasets import LeRobotDataset

    ds = LeRobotDataset(repo_id, root=root)
    table = ds.hf_dataset.with_format("numpy")
    actions = np.asarray(table["action"])
    episodes = np.asarray(table["episode_index"]).reshape(-1)
    return [actions[episodes == e] for e in sorted(set(episodes.tolist()))]


def _truth_by_fingerprint(sources: list[tuple[str, Path, dict[str, str]]]) -> list[tuple[np.ndarray, dict]]:
    """(action fingerprint, gripper names) for every episode of the untouched sources."""
    out = []
    for repo_id, root, names in sources:
        for actions in _episode_actions(repo_id, root):
            out.append((actions, names))
    return out


def _expected_names(fingerprints, actions: np.ndarray) -> dict[str, str]:
    matches = [
        names for fp, names in fingerprints if fp.shape == actions.shape and np.array_equal(fp, actions)
    ]
    assert len(matches) == 1, "every edited episode matches exactly one source episode"
    return matches[0]


def _train(repo_id: str, root: Path, out: Path, steps: int = 3) -> Path:
    _cli(
        "lerobot-train",
        *TINY,
        f"--dataset.repo_id={repo_id}",
        f"--dataset.root={root}",
        "--batch_size=4",
        "--num_workers=0",
        f"--steps={steps}",
        f"--save_freq={steps}",
        f"--log_freq={steps}",
        f"--output_dir={out}",
    )
    return out / "checkpoints" / "last" / "pretrained_model"


def _check_identity(ckpt: Path, repo_id: str, root: Path, fingerprints) -> None:
    """Every episode reaches the policy as its own gripper; swapping the keys changes the action."""
    from lerobot.configs import PreTrainedConfig
    from lerobot.datasets import LeRobotDataset
    from lerobot.policies.factory import make_policy, make_pre_post_processors

    cfg = PreTrainedConfig.from_pretrained(ckpt)
    cfg.pretrained_path = ckpt
    ds = LeRobotDataset(repo_id, root=root)
    assert feature_vocabulary(ds.meta.features) is not None, "the identity's vocabulary survived the edit"
    policy = make_policy(cfg, ds_meta=ds.meta)
    policy.eval()
    pre, _ = make_pre_post_processors(
        cfg,
        pretrained_path=str(ckpt),
        preprocessor_overrides={"device_processor": {"device": "cpu"}},
    )
    model_vocab = policy.config.gripper_vocabulary
    table = ds.hf_dataset.with_format("numpy")
    episode_of_frame = np.asarray(table["episode_index"]).reshape(-1)
    actions = np.asarray(table["action"])
    first_frames = {}
    for ep in sorted(set(episode_of_frame.tolist())):
        frames = np.flatnonzero(episode_of_frame == ep)
        expected = _expected_names(fingerprints, actions[frames])
        item = ds[int(frames[0])]
        batch = {k: (v[None] if isinstance(v, torch.Tensor) else [v]) for k, v in item.items()}
        processed = pre(batch)
        got = {
            level: model_vocab[level][int(processed[GRIPPER_KEYS[level]].reshape(-1)[0])]
            for level in GRIPPER_LEVELS
        }
        assert got == expected, (
            f"episode {ep}: the policy saw {got}, the episode was recorded with {expected}"
        )
        first_frames[expected["instance"]] = batch
    assert len(first_frames) >= 2, "the dataset holds at least two grippers"
    (a_name, a), (b_name, b) = list(first_frames.items())[:2]
    swapped = {**a, **{GRIPPER_KEYS[level]: b[GRIPPER_KEYS[level]] for level in GRIPPER_LEVELS}}

    def chunk(batch):
        policy.reset()
        torch.manual_seed(0)
        with torch.no_grad():
            return policy.predict_action_chunk(pre(batch))

    own, other = chunk(a), chunk(swapped)
    assert not torch.allclose(own, other), f"swapping {a_name} for {b_name} left the action unchanged"


# slow (about 30 s, two recordings and a lerobot-train run): LeRobot's aggregate of tagged recordings
# keeping each frame's gripper is tests/miga/test_miga_tag_aggregate.py, a LeRobot-merged dataset
# feeding the policy each episode's gripper is tests/policy/test_gvla_lerobot_tools.py[merge], and a
# real lerobot-train run on a LeRobot-edited dataset is test_lerobot_edit_dataset_keeps_the_identity
@pytest.mark.slow
def test_tagged_recordings_merged_by_lerobot_keep_their_grippers(tmp_path):
    from lerobot.datasets.aggregate import aggregate_datasets

    tax = default_taxonomy()
    sources = []
    for repo_id, platform, gripper, seed in (
        ("test/rec_panda", "franka_panda", "franka_hand", 0),
        ("test/rec_ur10", "ur10", "ur10_suction_cup", 1),
    ):
        root = _plain_recording(tmp_path / repo_id.split("/")[1], repo_id, seed)
        _cli(
            "miga-tag",
            f"--repo_id={repo_id}",
            f"--root={root}",
            f"--platform={platform}",
            f"--gripper={gripper}",
            # unnamed 8-D / 7-D vectors: miga-tag needs their layout declared
            "--state_layout=miga_eef8",
            "--action_layout=miga_eef_delta7",
        )
        names = {"platform": platform, "type": tax.type_of(gripper), "instance": gripper}
        sources.append((repo_id, root, names))
    merged = tmp_path / "merged"
    # LeRobot's own merge: no MiGA code between the tags and the training run
    aggregate_datasets(
        repo_ids=[s[0] for s in sources],
        aggr_repo_id="test/merged",
        roots=[s[1] for s in sources],
        aggr_root=merged,
    )
    assert not (merged / "meta" / "miga.json").exists()  # LeRobot drops our cache; nothing needs it
    ckpt = _train("test/merged", merged, tmp_path / "run")
    _check_identity(ckpt, "test/merged", merged, _truth_by_fingerprint(sources))


@pytest.fixture(scope="module")
def generated(tmp_path_factory) -> tuple[Path, list]:
    """A miga-generate dataset of Minimal-v0 with two grippers whose strategies differ."""
    root = tmp_path_factory.mktemp("gen") / "ds"
    _cli(
        "miga-generate",
        "--repo_id=test/gen",
        f"--root={root}",
        "--tasks=[Minimal]",
        "--platforms=[franka_panda]",
        "--grippers=[franka_hand,ur10_suction_cup]",
        "--episodes_per_cell=2",
        "--failure_rate=0",
        f"--image_size={IMG}",
        "--depth=false",
        "--num_workers=0",
    )
    from lerobot.datasets import LeRobotDataset

    ds = LeRobotDataset("test/gen", root=root)
    episodes = ds.meta.episodes
    tax = default_taxonomy()
    fingerprints = []
    for ep, actions in enumerate(_episode_actions("test/gen", root)):
        instance = episodes[ep]["miga/instance"]
        names = {
            "platform": episodes[ep]["miga/platform"],
            "type": tax.type_of(instance),
            "instance": instance,
        }
        fingerprints.append((actions, names))
    return root, fingerprints


EDITS = {
    "delete_episodes": ["--operation.type=delete_episodes", "--operation.episode_indices=[0]"],
    "remove_feature": [
        "--operation.type=remove_feature",
        "--operation.feature_names=[observation.images.wrist]",
    ],
}


@pytest.mark.parametrize("edit", ["delete_episodes", pytest.param("remove_feature", marks=pytest.mark.slow)])
def test_lerobot_edit_dataset_keeps_the_identity(generated, edit, tmp_path):
    root, fingerprints = generated
    new_root = tmp_path / edit
    _cli(
        "lerobot-edit-dataset",
        "--repo_id=test/gen",
        f"--root={root}",
        "--new_repo_id=test/edited",
        f"--new_root={new_root}",
        *EDITS[edit],
    )
    ckpt = _train("test/edited", new_root, tmp_path / "run")
    _check_identity(ckpt, "test/edited", new_root, fingerprints)


@pytest.mark.slow
def test_lerobot_split_then_merge_keeps_the_identity(generated, tmp_path):
    root, fingerprints = generated
    splits = tmp_path / "splits"
    _cli(
        "lerobot-edit-dataset",
        "--repo_id=test/gen",
        f"--root={root}",
        f"--new_root={splits}",
        "--operation.type=split",
        '--operation.splits={"train": [0, 2], "val": [1, 3]}',
    )
    parts = sorted(p for p in splits.iterdir() if (p / "meta" / "info.json").is_file())
    assert [p.name for p in parts] == ["train", "val"]
    for part in parts:
        info = json.loads((part / "meta" / "info.json").read_text())
        assert feature_vocabulary(info["features"]) is not None
    merged = tmp_path / "merged"
    _cli(
        "lerobot-edit-dataset",
        "--new_repo_id=test/remerged",
        f"--new_root={merged}",
        "--operation.type=merge",
        "--operation.repo_ids=[test/gen_train,test/gen_val]",
        f"--operation.roots=[{parts[0]},{parts[1]}]",
    )
    ckpt = _train("test/remerged", merged, tmp_path / "run")
    _check_identity(ckpt, "test/remerged", merged, fingerprints)
    # the split halves train too (each holds both grippers)
    ckpt = _train("test/gen_val", parts[1], tmp_path / "run_val")
    _check_identity(ckpt, "test/gen_val", parts[1], fingerprints)
