"""Which frames an analysis reads, and what each one's gripper and task are (by name).

A sample is one frame of a selected episode with its action chunk (LeRobot's
``delta_timestamps`` from the policy config, so the chunk is what the policy predicts).
Gripper ids are read in the vocabulary the dataset's features declare and carried as names.
"""

from __future__ import annotations

import json
import math
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch

from miga_taxonomy import EPISODE_COLUMNS, GRIPPER_KEYS, GRIPPER_LEVELS, feature_vocabulary


class AnalysisError(ValueError):
    """Unusable input of the analysis (the message names the input and what would be valid)."""


@dataclass
class Sample:
    """One analysed frame: its dataset index, episode, task and gripper names."""

    index: int
    episode: int
    task: str
    platform: str
    type: str
    instance: str


def dataset_vocabulary(features: dict, label: str) -> dict[str, list[str]]:
    """The gripper vocabulary of a dataset's features; an error naming the dataset when absent."""
    vocab = feature_vocabulary(features)
    if vocab is None:
        raise AnalysisError(
            f"{label} has no gripper identity features ({', '.join(GRIPPER_KEYS.values())}); the "
            "analysis compares grippers, so it needs a MiGA dataset (miga-generate / miga-tag)"
        )
    return vocab


def select_episodes(
    episode_instances: dict[int, str],
    episodes: Sequence[int] | None = None,
    heldout_fraction: float | None = None,
) -> list[int]:
    """The analysed episodes: ``episodes`` as given, or the last ``heldout_fraction`` of each instance's.

    ``heldout_fraction`` mirrors a train split made of the first episodes of each gripper instance
    (at least one episode per instance is held out). Neither: every episode.
    """
    known = sorted(episode_instances)
    if episodes is not None and heldout_fraction is not None:
        raise AnalysisError("give either --dataset.episodes or --dataset.heldout_fraction, not both")
    if episodes is not None:
        unknown = sorted(set(episodes) - set(known))
        if unknown:
            raise AnalysisError(
                f"--dataset.episodes: episode(s) {unknown} are not in the dataset (it has episodes "
                f"{known[0]}..{known[-1]})"
                if known
                else "--dataset.episodes: the dataset has no episodes"
            )
        return sorted(set(episodes))
    if heldout_fraction is None:
        return known
    if not 0.0 < heldout_fraction <= 1.0:
        raise AnalysisError(f"--dataset.heldout_fraction must be in (0, 1], got {heldout_fraction}")
    chosen = []
    by_instance: dict[str, list[int]] = {}
    for ep in known:
        by_instance.setdefault(episode_instances[ep], []).append(ep)
    for eps in by_instance.values():
        n = max(1, math.ceil(heldout_fraction * len(eps)))
        chosen += eps[-n:]
    return sorted(chosen)


def spread(indices: Sequence[int], max_samples: int | None, stride: int = 1) -> list[int]:
    """Every ``stride``-th index, then at most ``max_samples`` of them evenly spread."""
    if stride < 1:
        raise AnalysisError(f"--frame_stride must be >= 1, got {stride}")
    picked = list(indices)[::stride]
    if max_samples is not None and len(picked) > max_samples:
        if max_samples < 1:
            raise AnalysisError(f"--max_samples must be >= 1, got {max_samples}")
        pos = np.linspace(0, len(picked) - 1, max_samples).round().astype(int)
        picked = [picked[i] for i in pos]
    return picked


def dataset_samples(
    dataset, vocab: dict[str, list[str]], episodes: Sequence[int], max_samples: int | None, stride: int
) -> list[Sample]:
    """The samples of ``episodes`` (names of each frame's gripper and task)."""
    cols = ["index", "episode_index", "task_index", *GRIPPER_KEYS.values()]
    table = dataset.hf_dataset.select_columns(cols).with_format(None)[:]
    tasks = {
        int(i): str(t)
        for t, i in zip(dataset.meta.tasks.index, dataset.meta.tasks["task_index"], strict=True)
    }
    task_names = episode_column(dataset.meta, EPISODE_COLUMNS["task_name"])
    wanted = set(episodes)
    rows = [r for r in range(len(table["index"])) if int(table["episode_index"][r]) in wanted]
    out = []
    for pos in spread(rows, max_samples, stride):
        ep = int(table["episode_index"][pos])
        names = {lv: vocab[lv][_scalar(table[GRIPPER_KEYS[lv]][pos])] for lv in GRIPPER_LEVELS}
        out.append(
            Sample(
                index=pos,
                episode=ep,
                task=task_names.get(ep) or tasks.get(int(table["task_index"][pos]), "?"),
                **names,
            )
        )
    return out


def _scalar(value) -> int:
    return int(np.asarray(value).reshape(-1)[0])


def episode_column(meta, column: str) -> dict[int, Any]:
    """episode index -> value of one column of LeRobot's episodes table ({} when absent)."""
    episodes = getattr(meta, "episodes", None)
    if episodes is None or column not in (episodes.column_names or []):
        return {}
    data = episodes.select_columns(["episode_index", column]).to_dict()
    return {int(e): v for e, v in zip(data["episode_index"], data[column], strict=True) if v}


def episode_instances(dataset, vocab: dict[str, list[str]]) -> dict[int, str]:
    """episode index -> gripper instance name, from the frames' ids."""
    table = dataset.hf_dataset.select_columns(["episode_index", GRIPPER_KEYS["instance"]]).with_format(None)[
        :
    ]
    out = {}
    for ep, inst in zip(table["episode_index"], table[GRIPPER_KEYS["instance"]], strict=True):
        out.setdefault(int(ep), vocab["instance"][_scalar(inst)])
    return out


def frame_grippers(root: Path, episodes: Sequence[int] | None = None) -> list[tuple[str, str]]:
    """(platform, instance) pairs of a dataset folder's frames (most frequent first)."""
    import pyarrow.parquet as pq

    info = json.loads((root / "meta" / "info.json").read_text())
    vocab = dataset_vocabulary(info.get("features", {}), f"dataset at {root}")
    counts: Counter = Counter()
    wanted = None if episodes is None else set(episodes)
    for path in sorted((root / "data").rglob("*.parquet")):
        t = pq.read_table(path, columns=["episode_index", GRIPPER_KEYS["platform"], GRIPPER_KEYS["instance"]])
        for ep, p, i in zip(*(t.column(c).to_pylist() for c in t.column_names), strict=True):
            if wanted is None or ep in wanted:
                counts[(vocab["platform"][_scalar(p)], vocab["instance"][_scalar(i)])] += 1
    return [pair for pair, _ in counts.most_common()]


def trained_grippers(checkpoint: Path) -> tuple[list[tuple[str, str]] | None, str]:
    """The (platform, instance) pairs the checkpoint was trained on, when its train config says.

    ``lerobot-train`` saves ``train_config.json`` next to the weights; its dataset root (and
    episodes) name the training data. Returns (None, reason) when that cannot be read.
    """
    cfg_file = checkpoint / "train_config.json"
    if not cfg_file.is_file():
        return None, f"no train_config.json in {checkpoint}"
    try:
        ds = json.loads(cfg_file.read_text()).get("dataset") or {}
    except json.JSONDecodeError as err:
        return None, f"{cfg_file} is not JSON ({err})"
    root = ds.get("root")
    if not root or not (Path(root) / "meta" / "info.json").is_file():
        return (
            None,
            f"the training dataset of {cfg_file} ({ds.get('repo_id')!r}, root {root!r}) is not on disk",
        )
    try:
        pairs = frame_grippers(Path(root), ds.get("episodes"))
    except (AnalysisError, OSError, KeyError) as err:
        return None, f"could not read the training dataset at {root} ({err})"
    return pairs, f"the training dataset {ds.get('repo_id')!r} at {root}"


def collate(items: list[dict]) -> dict[str, Any]:
    """Stack a list of dataset items (tensors stacked, strings listed)."""
    out: dict[str, Any] = {}
    for key in items[0]:
        values = [it[key] for it in items]
        if isinstance(values[0], torch.Tensor):
            out[key] = torch.stack(values)
        elif isinstance(values[0], str):
            out[key] = values
        elif isinstance(values[0], int | float | np.integer | np.floating):
            out[key] = torch.as_tensor(values)
    return out
