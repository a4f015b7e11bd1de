"""GVLA on datasets that LeRobot's own tools edited: the identity survives by construction.

Each dataset goes through one of LeRobot's functions (what ``lerobot-edit-dataset`` runs: merge,
delete_episodes, split, remove_feature), with no MiGA code after it; then the policy and its
processors are made the way ``lerobot-train`` makes them (``make_policy`` with the dataset's
metadata, ``make_pre_post_processors`` with its stats). The processed batch of every episode must
carry that episode's gripper by name, and swapping the gripper keys must change the action.
"""

from __future__ import annotations

import pytest
import torch
from gvla_helpers import make_dataset, tiny_kwargs
from lerobot.datasets import LeRobotDataset
from lerobot.datasets.dataset_tools import delete_episodes, merge_datasets, remove_feature, split_dataset
from lerobot.policies.factory import make_policy, make_pre_post_processors

from lerobot_gvla.configuration_gvla import GVLAConfig
from miga_taxonomy import GRIPPER_KEYS, GRIPPER_LEVELS, default_taxonomy

BASE = [("franka_panda", "franka_hand"), ("ur10", "ur10_suction_cup"), ("ur5", "robotiq_3f")]


def _edited(kind: str, tmp_path) -> tuple[LeRobotDataset, list[tuple[str, str]]]:
    """The edited dataset and the (platform, instance) of each of its episodes, in order."""
    if kind == "merge":
        a = make_dataset(tmp_path / "a", grippers=[BASE[0]], episodes=2, frames=4, repo_id="test/a")
        b = make_dataset(tmp_path / "b", grippers=[BASE[1]], episodes=1, frames=4, repo_id="test/b")
        return merge_datasets([a, b], "test/merged", output_dir=tmp_path / "out"), [BASE[0], BASE[0], BASE[1]]
    base = make_dataset(tmp_path / "base", grippers=BASE, episodes=3, frames=4)
    if kind == "delete_episodes":
        return delete_episodes(base, [0], output_dir=tmp_path / "out", repo_id="test/out"), BASE[1:]
    if kind == "split":
        parts = split_dataset(base, {"train": [0, 1], "val": [2]}, output_dir=tmp_path / "out")
        return parts["val"], BASE[2:]
    if kind == "remove_feature":
        out = remove_feature(
            base, "observation.images.wrist", output_dir=tmp_path / "out", repo_id="test/out"
        )
        return out, BASE
    raise ValueError(kind)


def _frame_batch(ds: LeRobotDataset, episodes: list[int], chunk: int) -> dict:
    starts = ds.meta.episodes["dataset_from_index"]
    items = [ds[int(starts[e])] for e in episodes]
    batch = {}
    for key in items[0]:
        values = [it[key] for it in items]
        batch[key] = (
            values if isinstance(values[0], str) else torch.stack([torch.as_tensor(v) for v in values])
        )
    batch["action"] = batch["action"][:, None].repeat(1, chunk, 1)
    return batch


@pytest.mark.parametrize("kind", ["merge", "delete_episodes", "split", "remove_feature"])
def test_lerobot_edited_dataset_keeps_each_episodes_gripper(kind, tmp_path):
    ds, expected = _edited(kind, tmp_path)
    ds = LeRobotDataset(ds.repo_id, root=ds.root)  # read back from disk, as lerobot-train does
    assert not (ds.root / "meta" / "miga.json").exists()  # LeRobot's tools drop it; nothing needs it
    torch.manual_seed(0)
    cfg = GVLAConfig(**tiny_kwargs())
    policy = make_policy(cfg, ds_meta=ds.meta)
    pre, _ = make_pre_post_processors(policy.config, dataset_stats=ds.meta.stats)
    with torch.no_grad():  # trained-looking adapters, so the MoA also carries the identity
        for moa in policy.moa.values():
            moa.gripper_adapters.up_weight.normal_(std=0.5)
            moa.platform_adapters.up_weight.normal_(std=0.5)
    episodes = list(range(len(expected)))
    batch = pre(_frame_batch(ds, episodes, cfg.chunk_size))
    vocab = policy.config.gripper_vocabulary
    tax = default_taxonomy()
    for e, (platform, instance) in enumerate(expected):
        names = {lv: vocab[lv][int(batch[GRIPPER_KEYS[lv]].reshape(-1)[e])] for lv in GRIPPER_LEVELS}
        assert names == {"platform": platform, "type": tax.type_of(instance), "instance": instance}, (kind, e)
    # swapping the gripper keys of two episodes with different grippers changes the action
    first = 0
    other = (
        next(e for e, g in enumerate(expected) if g != expected[first]) if len(set(expected)) > 1 else None
    )
    if other is None:  # a single-gripper result (the split): swap in another gripper of the vocabulary
        swapped = dict(batch)
        for lv, name in zip(GRIPPER_LEVELS, ("franka_panda", "parallel_jaw", "franka_hand"), strict=True):
            swapped[GRIPPER_KEYS[lv]] = torch.full_like(batch[GRIPPER_KEYS[lv]], vocab[lv].index(name))
    else:
        order = list(range(len(expected)))
        order[first], order[other] = other, first
        swapped = dict(batch)
        for lv in GRIPPER_LEVELS:
            swapped[GRIPPER_KEYS[lv]] = batch[GRIPPER_KEYS[lv]][order]
    noise = torch.randn(len(expected), cfg.chunk_size, policy.config.max_action_dim)
    actions = policy.predict_action_chunk(batch, noise=noise)
    changed = policy.predict_action_chunk(swapped, noise=noise)
    assert not torch.allclose(actions[first], changed[first])
