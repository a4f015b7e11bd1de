"""Shared helpers of the policy tests: tiny configs, small MiGA-like LeRobotDatasets, batches."""

from __future__ import annotations

import os
from pathlib import Path

os.environ.setdefault("HF_HUB_OFFLINE", "1")

import numpy as np
import torch
from lerobot.configs import FeatureType, PolicyFeature
from lerobot.utils.constants import ACTION, OBS_LANGUAGE_ATTENTION_MASK, OBS_LANGUAGE_TOKENS, OBS_STATE

from miga_taxonomy import default_taxonomy

IMG = 64
STATE_DIM, ACTION_DIM = 8, 7
CHUNK = 4

# (platform, instance) of the episodes of the test datasets; types come from the taxonomy.
DEFAULT_GRIPPERS = [("franka_panda", "franka_hand"), ("ur10", "ur10_suction_cup"), ("ur5", "robotiq_3f")]


def tiny_kwargs(**overrides) -> dict:
    kw = dict(
        backbone_size="tiny",
        chunk_size=CHUNK,
        n_action_steps=CHUNK,
        num_inference_steps=2,
        device="cpu",
        tiny_width=64,
        tiny_depth=2,
        tiny_mlp_dim=128,
        tiny_expert_width=32,
        tiny_expert_mlp_dim=64,
        tiny_vision_width=32,
        tiny_vision_depth=1,
        tiny_vision_heads=2,
        tiny_vision_mlp_dim=64,
        tiny_patch_size=16,
        platform_prompt_len=2,
        type_prompt_len=2,
        instance_prompt_len=2,
        tokenizer_max_length=24,
    )
    kw.update(overrides)
    return kw


def features() -> tuple[dict, dict]:
    inputs = {
        "observation.images.front": PolicyFeature(FeatureType.VISUAL, (3, IMG, IMG)),
        "observation.images.wrist": PolicyFeature(FeatureType.VISUAL, (3, IMG, IMG)),
        OBS_STATE: PolicyFeature(FeatureType.STATE, (STATE_DIM,)),
    }
    return inputs, {ACTION: PolicyFeature(FeatureType.ACTION, (ACTION_DIM,))}


def make_config(**overrides):
    from lerobot_gvla.configuration_gvla import GVLAConfig

    inputs, outputs = features()
    return GVLAConfig(input_features=inputs, output_features=outputs, **tiny_kwargs(**overrides))


def make_policy(**overrides):
    from lerobot_gvla.modeling_gvla import GVLAPolicy

    torch.manual_seed(0)
    return GVLAPolicy(make_config(**overrides))


def gripper_indices(instances: list[str], platforms: list[str], vocab: dict | None = None) -> dict:
    tax = default_taxonomy()
    vocab = vocab or tax.vocabulary()
    types = [tax.type_of(i) for i in instances]
    return {
        "observation.gripper.platform": torch.tensor([vocab["platform"].index(p) for p in platforms]),
        "observation.gripper.type": torch.tensor([vocab["type"].index(t) for t in types]),
        "observation.gripper.instance": torch.tensor([vocab["instance"].index(i) for i in instances]),
    }


def model_batch(bsize: int = 3, seed: int = 0, grippers=None, lang_len: int = 24) -> dict:
    """A batch as the policy sees it after its preprocessor (normalized, tokenized)."""
    g = torch.Generator().manual_seed(seed)
    grippers = grippers or [DEFAULT_GRIPPERS[i % len(DEFAULT_GRIPPERS)] for i in range(bsize)]
    batch = {
        "observation.images.front": torch.rand(bsize, 3, IMG, IMG, generator=g),
        "observation.images.wrist": torch.rand(bsize, 3, IMG, IMG, generator=g),
        OBS_STATE: torch.randn(bsize, STATE_DIM, generator=g),
        ACTION: torch.randn(bsize, CHUNK, ACTION_DIM, generator=g),
        OBS_LANGUAGE_TOKENS: torch.randint(4, 500, (bsize, lang_len), generator=g),
        OBS_LANGUAGE_ATTENTION_MASK: torch.ones(bsize, lang_len, dtype=torch.bool),
    }
    batch[OBS_LANGUAGE_ATTENTION_MASK][:, lang_len - 5 :] = False
    batch.update(gripper_indices([i for _, i in grippers], [p for p, _ in grippers]))
    return batch


def task_text(instance: str) -> str:
    """The (gripper-agnostic) objective of the test datasets' episodes."""
    return "pick up the red cube"


def gripper_text(instance: str) -> str:
    """The per-episode gripper description of the test datasets (``miga/gripper_description``)."""
    return f"grip the cube with the {instance.replace('_', ' ')} from above"


def make_dataset(
    root: Path,
    grippers=None,
    episodes: int = 3,
    frames: int = 6,
    vocabulary: dict | None = None,
    write_miga_json: bool = True,
    suction_dim_constant: bool = True,
    repo_id: str = "test/miga_tiny",
    instance_types: dict[str, str] | None = None,
    vocabulary_in_features: bool = True,
    episode_columns: bool = True,
):
    """A small MiGA-like LeRobotDataset written to ``root``.

    The gripper ids index into ``vocabulary`` (default: the whole taxonomy's), stored in the
    features' ``names`` (``vocabulary_in_features=False`` leaves them out, as a MiGA 1.x or a
    hand-edited dataset would). Each episode's ``task`` is the objective only; the episodes table
    gets ``miga/instance`` and ``miga/gripper_description`` columns (``episode_columns``). Names
    outside the taxonomy are described (type, descriptor) in ``meta/miga.json``.

    The gripper command (action dim 6) is -1 on every frame (a suction cup never switched on in
    these demos): q01 == q99, the degenerate statistics of a binary suction command.
    """
    from lerobot.datasets import LeRobotDataset

    from miga_taxonomy import EPISODE_COLUMNS, GRIPPER_KEYS, GRIPPER_LEVELS, vocabulary_feature

    tax = default_taxonomy()
    vocab = vocabulary or tax.vocabulary()
    grippers = grippers or DEFAULT_GRIPPERS
    feats = {
        "observation.images.front": {
            "dtype": "image",
            "shape": (IMG, IMG, 3),
            "names": ["height", "width", "channels"],
        },
        "observation.images.wrist": {
            "dtype": "image",
            "shape": (IMG, IMG, 3),
            "names": ["height", "width", "channels"],
        },
        "observation.state": {"dtype": "float32", "shape": (STATE_DIM,), "names": None},
        "action": {"dtype": "float32", "shape": (ACTION_DIM,), "names": None},
    }
    for level in GRIPPER_LEVELS:
        feats[GRIPPER_KEYS[level]] = (
            vocabulary_feature(vocab[level])
            if vocabulary_in_features
            else {"dtype": "int64", "shape": (1,), "names": None}
        )
    ds = LeRobotDataset.create(repo_id, fps=10, features=feats, root=root, use_videos=False)
    rng = np.random.default_rng(0)
    for ep in range(episodes):
        platform, instance = grippers[ep % len(grippers)]
        gtype = (instance_types or {}).get(instance) or tax.type_of(instance)
        for _ in range(frames):
            action = rng.normal(size=ACTION_DIM).astype(np.float32)
            if suction_dim_constant:
                action[6] = -1.0
            ds.add_frame(
                {
                    "observation.images.front": rng.integers(0, 255, (IMG, IMG, 3), dtype=np.uint8),
                    "observation.images.wrist": rng.integers(0, 255, (IMG, IMG, 3), dtype=np.uint8),
                    "observation.state": rng.normal(size=STATE_DIM).astype(np.float32),
                    "action": action,
                    "observation.gripper.platform": np.array([vocab["platform"].index(platform)]),
                    "observation.gripper.type": np.array([vocab["type"].index(gtype)]),
                    "observation.gripper.instance": np.array([vocab["instance"].index(instance)]),
                    "task": task_text(instance),
                }
            )
        ds.save_episode()
    ds.finalize()
    if episode_columns:
        _add_episode_columns(
            Path(root),
            {
                EPISODE_COLUMNS["instance"]: [grippers[e % len(grippers)][1] for e in range(episodes)],
                EPISODE_COLUMNS["gripper_description"]: [
                    gripper_text(grippers[e % len(grippers)][1]) for e in range(episodes)
                ],
            },
        )
    if write_miga_json:
        _write_miga_json(Path(root), vocab, instance_types or {})
    return LeRobotDataset(repo_id, root=root)


def _add_episode_columns(root: Path, columns: dict[str, list[str]]) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    for path in sorted((root / "meta" / "episodes").rglob("*.parquet")):
        table = pq.read_table(path)
        order = table.column("episode_index").to_pylist()
        for name, values in columns.items():
            table = table.append_column(name, pa.array([values[e] for e in order], type=pa.string()))
        pq.write_table(table.replace_schema_metadata(None), path)


def _write_miga_json(root: Path, vocab: dict, instance_types: dict[str, str]) -> None:
    from miga_dataset.metadata import MigaInfo, write_miga_info

    tax = default_taxonomy()
    info = MigaInfo(vocabulary={k: list(v) for k, v in vocab.items()})
    for name in vocab["instance"]:
        if name in tax.gripper_instances:
            inst = tax.instance(name)
            entry = {
                "type": inst.type,
                "description": inst.description,
                "descriptor": list(inst.descriptor()),
            }
        else:
            entry = {"type": instance_types[name], "description": f"a new {instance_types[name]} gripper"}
            entry["descriptor"] = list(tax.instance(tax.instances_of_type(entry["type"])[0]).descriptor())
        info.gripper_instances[name] = entry
    for name in vocab["type"]:
        info.gripper_types[name] = {"description": name.replace("_", " ")}
    for name in vocab["platform"]:
        info.platforms[name] = {}
    write_miga_info(root, info)
