"""Check a dataset against the MiGA format; every problem is reported with where it is.

Checks, in order (a failed structural check stops the checks that depend on it):

1. LeRobot structure: every meta file LeRobot reads (``meta/info.json`` (codebase v3.0),
   ``meta/tasks.parquet`` (task_index 0..n-1 by row), the episodes table (contiguous indices,
   lengths, frame ranges), ``meta/stats.json``), each data file's columns exactly the non-video
   features, data rows per episode, and the bookkeeping LeRobotDataset indexes by without checking
   it (a wrong value loads other frames, not an error): ``index`` = the row's position in the data,
   each episode one run of rows at its ``dataset_from_index``/``dataset_to_index``, ``frame_index``
   0..n-1 in order, ``timestamp`` = ``frame_index / fps`` within LeRobot's tolerance, ``task_index``
   a row of tasks.parquet. Every numeric frame column finite (no NaN or inf), video files present
   and as long as the episode. Every video is decoded (PyAV, frames
   counted, no pixel conversion): it must decode to the end, and each frame LeRobotDataset will
   ask for (the episode's ``from_timestamp`` plus the frame's ``timestamp``) must be there within
   LeRobot's tolerance, with the episode's number of frames and the feature's size;
   ``decode_videos=False`` (``miga-validate --quick``) skips the decoding.
2. Features: state (8,) / action (7,) float32, the identity columns int64 (1,), every camera of
   ``meta/miga.json`` as an RGB feature and every depth camera as a LeRobot depth feature
   (``is_depth_map`` with a ``depth_unit``).
3. Vocabularies of record: the ``names`` of the ``observation.gripper.*`` and ``substep_index``
   features (``{"vocabulary": [...]}``).
4. ``meta/miga.json``: present (a LeRobot tool that dropped it is named, with ``miga-repair`` as
   the fix), format version, its cached vocabularies equal to the features', gripper
   descriptors, a description for each sub-step.
5. Per-episode metadata: every ``miga/...`` column present (the ones a LeRobot edit dropped are
   listed together) and typed, names in the vocabulary, category valid, success flag a boolean,
   failure mode consistent with it.
6. Frames, read through the features' vocabularies: identity indices in range, constant in an
   episode and equal to the episode's ``miga/platform|type|instance`` names; every frame labelled
   with a sub-step of the sub-step vocabulary.
7. Statistics (``meta/stats.json`` and the per-episode ``stats/...`` columns): every feature, every
   statistic including the quantiles q01..q99, shapes, ordering, and min / max / mean / count
   against the data. LeRobot's own bookkeeping columns (``index``, ``episode_index``, ...) are
   left out of the comparison with the data: LeRobot's edit tools leave their global statistics
   stale, which is no MiGA problem.
"""

from __future__ import annotations

import json
import math
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from miga_dataset.episodes import data_files, episode_files
from miga_dataset.metadata import dataset_vocabularies
from miga_dataset.schema import (
    ACTION_DIM,
    ACTION_KEY,
    ACTION_LAYOUT,
    ACTION_LAYOUTS,
    ENV_STATE_KEY,
    EPISODE_COLUMNS,
    EPISODE_FIELD_TYPES,
    FAILURE_MODES,
    GRIPPER_KEYS,
    GRIPPER_LEVELS,
    GRIPPER_POS_NAME,
    JOINT_POS_LAYOUT,
    MIGA_INFO_PATH,
    NATIVE_LAYOUT,
    ORIGINS,
    REPAIR_COMMAND,
    STATE_DIM,
    STATE_KEY,
    STATE_LAYOUT,
    STATE_LAYOUTS,
    SUBSTEP_KEY,
    TASK_CATEGORIES,
    MigaFormatError,
    check_format_version,
    depth_key,
    is_joint_pos_names,
    layout_names,
    rgb_key,
)
from miga_taxonomy import DESCRIPTOR_FIELDS, Taxonomy, default_taxonomy

STAT_KEYS = ("min", "max", "mean", "std", "count", "q01", "q10", "q50", "q90", "q99")
QUANTILE_ORDER = ("min", "q01", "q10", "q50", "q90", "q99", "max")


@dataclass(frozen=True)
class Problem:
    where: str
    message: str

    def __str__(self) -> str:
        return f"{self.where}: {self.message}"


class _Report:
    def __init__(self, limit_per_kind: int = 20) -> None:
        self.problems: list[Problem] = []
        self._counts: dict[str, int] = {}
        self.limit = limit_per_kind

    def add(self, where: str, message: str, kind: str | None = None) -> None:
        kind = kind or message.split(":")[0][:40]
        n = self._counts.get(kind, 0)
        self._counts[kind] = n + 1
        if n < self.limit:
            self.problems.append(Problem(where, message))
        elif n == self.limit:
            self.problems.append(Problem(where, f"(more problems like the above are not listed: {kind})"))


#: LeRobot's own per-frame columns; its edit tools leave their global statistics stale
BOOKKEEPING_KEYS = ("timestamp", "frame_index", "episode_index", "index", "task_index")
#: what LeRobot's tools drop (``meta/miga.json``; the extra episode columns for some)
LEROBOT_TOOLS_HINT = (
    "LeRobot's aggregate_datasets / lerobot-edit-dataset (merge, delete_episodes, split, remove_feature) "
    "copy only info.json, stats.json, tasks and the episodes table"
)
#: per-episode fields that repair restores from the frames (and the taxonomy) when their columns are gone
RESTORABLE_FIELDS = ("platform", "type", "instance", "gripper_description")


#: LeRobotDataset's default ``tolerance_s``: how far a decoded frame may be from the asked timestamp
VIDEO_TOLERANCE_S = 1e-4
#: LeRobot's task list, read with info.json, stats.json and the episodes table
TASKS_PATH = "meta/tasks.parquet"


def validate_dataset(
    root: str | os.PathLike,
    *,
    taxonomy: Taxonomy | None = None,
    check_data: bool = True,
    decode_videos: bool = True,
    progress: bool = False,
) -> list[Problem]:
    """All problems found in the dataset at ``root`` (an empty list means it is valid).

    ``check_data=False`` reads no data file (metadata only); ``decode_videos=False`` keeps the
    data checks but does not decode the videos. ``progress``: progress bars (stderr) over the data
    files read and the video files decoded.
    """
    root = Path(root)
    rep = _Report()
    taxonomy = taxonomy or default_taxonomy()
    if not root.is_dir():
        return [Problem(str(root), "dataset folder does not exist")]

    info = _load_json(root / "meta" / "info.json", rep)
    if info is None:
        return rep.problems
    features: dict[str, dict] = info.get("features", {})
    vocab = _feature_vocabularies(features, rep)
    if vocab["vocabulary"] is not None and not (root / MIGA_INFO_PATH).is_file():
        rep.add(
            MIGA_INFO_PATH,
            f"missing: the features carry a gripper identity, so a LeRobot tool dropped this file ({LEROBOT_TOOLS_HINT}); "
            f"rebuild it with `{REPAIR_COMMAND}`",
        )
        miga = None
    else:
        miga = _load_json(root / MIGA_INFO_PATH, rep, hint="not a MiGA dataset; make it one with miga-tag")
    if vocab["vocabulary"] is None and isinstance(miga, dict):  # an older layout: check against its record
        vocab = {
            "vocabulary": miga.get("vocabulary") if isinstance(miga.get("vocabulary"), dict) else None,
            "substep_vocabulary": vocab["substep_vocabulary"] or miga.get("substep_vocabulary"),
        }
    if info.get("codebase_version") != "v3.0":
        rep.add("meta/info.json", f"codebase_version is {info.get('codebase_version')!r}, expected 'v3.0'")

    episodes = _check_episodes_table(root, info, rep)
    num_tasks = _check_tasks(root, info, rep)
    _check_features(features, miga, rep)
    if miga is not None:
        _check_miga_info(miga, vocab, taxonomy, rep)
    if episodes is not None and vocab["vocabulary"] is not None:
        _check_episode_metadata(episodes, vocab, miga or {}, rep)
    frame_cols = None
    if check_data and episodes is not None:
        frame_cols = _check_data(root, info, episodes, rep, progress, num_tasks)
        if frame_cols is not None and vocab["vocabulary"] is not None:
            _check_frames(frame_cols, episodes, vocab, miga or {}, rep)
        _check_videos(
            root, info, episodes, rep, frame_cols if decode_videos else None, decode_videos, progress
        )
    _check_stats(root, info, episodes, frame_cols, rep)
    return rep.problems


def _feature_vocabularies(features: dict, rep: _Report) -> dict[str, Any]:
    """The vocabularies of record (the features' ``names``); unreadable ones are reported."""
    out: dict[str, Any] = {"vocabulary": None, "substep_vocabulary": None}
    try:
        vocab, subs = dataset_vocabularies(features)
    except MigaFormatError as err:
        rep.add("meta/info.json features", str(err).split(": ", 1)[-1])
        return out
    out["vocabulary"], out["substep_vocabulary"] = vocab, subs
    return out


# --- helpers ------------------------------------------------------------------------------------
def column_to_numpy(col: pa.ChunkedArray) -> np.ndarray:
    """A parquet column as an array of shape (rows,) or (rows, dim)."""
    if (
        pa.types.is_list(col.type)
        or pa.types.is_fixed_size_list(col.type)
        or pa.types.is_large_list(col.type)
    ):
        arr = col.combine_chunks()
        if len(arr) == 0:
            return np.zeros((0, 0))
        return arr.flatten().to_numpy(zero_copy_only=False).reshape(len(arr), -1)
    return col.to_numpy()


def _load_json(path: Path, rep: _Report, hint: str = "") -> Any:
    where = f"{path.parent.name}/{path.name}"
    if not path.is_file():
        rep.add(where, "missing" + (f" ({hint})" if hint else ""))
        return None
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError as err:
        rep.add(where, f"not valid JSON ({err})")
        return None


def _check_episodes_table(root: Path, info: dict, rep: _Report) -> list[dict] | None:
    files = episode_files(root)
    if not files:
        rep.add("meta/episodes", "no episodes parquet file")
        return None
    rows = []
    for path in files:
        try:
            rows += pq.read_table(path).to_pylist()
        except Exception as err:
            rep.add(str(path.relative_to(root)), f"unreadable parquet ({err})")
            return None
    rows.sort(key=lambda r: r.get("episode_index", -1))
    idx = [r.get("episode_index") for r in rows]
    if idx != list(range(len(rows))):
        dup = sorted({i for i in idx if idx.count(i) > 1})
        rep.add(
            "meta/episodes",
            f"episode indices are not 0..{len(rows) - 1} exactly once (duplicates: {dup[:10]})",
        )
    if info.get("total_episodes") != len(rows):
        rep.add(
            "meta/info.json",
            f"total_episodes is {info.get('total_episodes')} but the episodes table has {len(rows)} rows",
        )
    total = sum(int(r.get("length") or 0) for r in rows)
    if info.get("total_frames") != total:
        rep.add(
            "meta/info.json", f"total_frames is {info.get('total_frames')} but episode lengths sum to {total}"
        )
    pos = 0
    for r in rows:
        e = r.get("episode_index")
        if r.get("dataset_from_index") != pos or r.get("dataset_to_index") != pos + int(r.get("length") or 0):
            rep.add(
                f"meta/episodes episode {e}",
                f"frame range [{r.get('dataset_from_index')}, {r.get('dataset_to_index')}) "
                f"does not follow the previous episode (expected [{pos}, {pos + int(r.get('length') or 0)}))",
            )
        pos += int(r.get("length") or 0)
        if not r.get("tasks"):
            rep.add(f"meta/episodes episode {e}", "no task (language instruction)")
    return rows


def _check_tasks(root: Path, info: dict, rep: _Report) -> int | None:
    """``meta/tasks.parquet``, which LeRobotDatasetMetadata reads with info.json and the episodes
    table: the number of tasks, or None when it cannot be used."""
    where = TASKS_PATH
    path = root / TASKS_PATH
    if not path.is_file():
        rep.add(
            where,
            "missing (LeRobotDataset reads the tasks with the rest of meta/: without them it tries to "
            "download the dataset's metadata from the hub, and fails)",
        )
        return None
    try:
        if "task_index" not in pq.read_schema(path).names:
            rep.add(where, "no 'task_index' column")
            return None
        ti = pq.read_table(path, columns=["task_index"]).column("task_index").to_numpy()
    except Exception as err:
        rep.add(where, f"unreadable parquet ({' '.join(str(err).split())})")
        return None
    if not np.array_equal(ti, np.arange(len(ti))):
        # LeRobot takes a frame's task from row task_index (tasks.iloc[task_index]), not by value
        rep.add(
            where,
            f"task_index is {ti[:10].tolist()}, not 0..{len(ti) - 1} in row order (LeRobot reads a frame's "
            "task from row task_index, so frames would get another task)",
        )
    if info.get("total_tasks") != len(ti):
        rep.add(
            "meta/info.json",
            f"total_tasks is {info.get('total_tasks')} but meta/tasks.parquet has {len(ti)} row(s)",
        )
    return len(ti)


def _check_features(features: dict, miga: dict | None, rep: _Report) -> None:
    where = "meta/info.json features"
    declared = {
        STATE_KEY: (miga or {}).get("state_layout", STATE_LAYOUT),
        ACTION_KEY: (miga or {}).get("action_layout", ACTION_LAYOUT),
    }
    expected = {
        STATE_KEY: ("float32", [STATE_DIM]),
        ACTION_KEY: ("float32", [ACTION_DIM]),
        **{k: ("int64", [1]) for k in (*GRIPPER_KEYS.values(), SUBSTEP_KEY)},
    }
    for key, (dtype, shape) in expected.items():
        ft = features.get(key)
        if ft is None:
            rep.add(where, f"missing feature {key!r} ({dtype} {tuple(shape)})")
            continue
        if declared.get(key) in (NATIVE_LAYOUT, JOINT_POS_LAYOUT):  # any float vector
            if "float" not in str(ft.get("dtype")) or len(ft.get("shape", [])) != 1:
                rep.add(
                    where,
                    f"feature {key!r} is {ft.get('dtype')} {tuple(ft.get('shape', []))}, expected a float vector",
                )
            elif declared[key] == JOINT_POS_LAYOUT:
                _check_joint_pos_names(key, ft, rep, where)
            continue
        if key in declared and ft.get("names") is not None and list(ft["names"]) != layout_names(key):
            rep.add(
                where,
                f"feature {key!r} has names {ft['names']}, not those of its layout {declared[key]} "
                f"({layout_names(key)}); a joint-position dataset declares {JOINT_POS_LAYOUT!r} in "
                f"{MIGA_INFO_PATH}, another one {NATIVE_LAYOUT!r}",
            )
        if ft.get("dtype") != dtype or list(ft.get("shape", [])) != shape:
            rep.add(
                where,
                f"feature {key!r} is {ft.get('dtype')} {tuple(ft.get('shape', []))}, expected {dtype} {tuple(shape)}",
            )
    if miga is None:
        return
    for cam in miga.get("cameras", []):
        ft = features.get(rgb_key(cam))
        if ft is None:
            rep.add(where, f"camera {cam!r} of miga.json has no feature {rgb_key(cam)!r}")
        elif (
            ft.get("dtype") not in ("video", "image") or len(ft.get("shape", [])) != 3 or ft["shape"][2] != 3
        ):
            rep.add(
                where,
                f"{rgb_key(cam)!r} must be an RGB video or image (H, W, 3), got {ft.get('dtype')} {ft.get('shape')}",
            )
    for cam in miga.get("depth_cameras", []):
        key = depth_key(cam)
        ft = features.get(key)
        if ft is None:
            rep.add(where, f"depth camera {cam!r} of miga.json has no feature {key!r}")
            continue
        finfo = ft.get("info") or {}
        if ft.get("dtype") not in ("video", "image") or list(ft.get("shape", []))[2:] != [1]:
            rep.add(
                where,
                f"{key!r} must be a depth video or image (H, W, 1), got {ft.get('dtype')} {ft.get('shape')}",
            )
        if not finfo.get("is_depth_map"):
            rep.add(where, f"{key!r} is not marked as a LeRobot depth map (info.is_depth_map)")
        if finfo.get("depth_unit") not in ("m", "mm"):
            rep.add(
                where,
                f"{key!r} has no depth_unit ('m' or 'mm') in its info; depth cannot be returned in metres",
            )


def _check_joint_pos_names(key: str, ft: dict, rep: _Report, where: str) -> None:
    """A ``joint_pos`` feature: one ``<joint>.pos`` name per value, ``gripper.pos`` last."""
    names, dim = ft.get("names"), int(next(iter(ft.get("shape", [0]))))
    if not is_joint_pos_names(names) or len(names) != dim:
        rep.add(
            where,
            f"feature {key!r} is declared {JOINT_POS_LAYOUT!r} in {MIGA_INFO_PATH} but its names {names!r} "
            f"are not {dim} distinct '<joint>.pos' names ending with {GRIPPER_POS_NAME!r} (LeRobot's "
            f"joint-position layout); declare {NATIVE_LAYOUT!r} for another layout",
        )


def _unique_names(names: Any, where: str, what: str, rep: _Report) -> list[str]:
    if not isinstance(names, list) or not all(isinstance(n, str) and n for n in names):
        rep.add(where, f"{what} must be a list of non-empty strings, got {names!r}")
        return []
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        rep.add(where, f"{what} has duplicate names {dup}")
    return names


def _check_miga_info(miga: dict, record: dict[str, Any], taxonomy: Taxonomy, rep: _Report) -> None:
    where = MIGA_INFO_PATH
    try:
        check_format_version(miga.get("format_version"), where)
    except MigaFormatError as err:
        rep.add(where, str(err).split(": ", 1)[-1])
    cached = miga.get("vocabulary")
    if not isinstance(cached, dict):
        rep.add(where, f"missing 'vocabulary' with levels {list(GRIPPER_LEVELS)}")
        cached = {}
    for level in GRIPPER_LEVELS:
        if level not in cached:
            rep.add(where, f"vocabulary has no {level!r} level")
        _unique_names(cached.get(level, []), where, f"vocabulary[{level!r}]", rep)
    vocab = record["vocabulary"] or cached
    for name, ours, theirs in (
        ("vocabulary", cached, vocab),
        ("substep_vocabulary", miga.get("substep_vocabulary"), record["substep_vocabulary"]),
    ):
        if theirs is not None and ours != theirs:
            rep.add(
                where,
                f"its cached {name} {ours!r} differs from the features' names {theirs!r} (the vocabularies "
                f"of record); rebuild it with `{REPAIR_COMMAND}`",
            )
    for name, allowed in (("state_layout", STATE_LAYOUTS), ("action_layout", ACTION_LAYOUTS)):
        if miga.get(name, allowed[0]) not in allowed:
            rep.add(where, f"{name} is {miga.get(name)!r}, expected one of {allowed}")
    fields = miga.get("descriptor_fields")
    if fields != list(DESCRIPTOR_FIELDS):
        rep.add(where, f"descriptor_fields is {fields}, expected {list(DESCRIPTOR_FIELDS)}")
    insts = miga.get("gripper_instances") or {}
    for name in vocab.get("instance", []):
        entry = insts.get(name)
        if not isinstance(entry, dict):
            rep.add(where, f"gripper instance {name!r} of the vocabulary has no entry in gripper_instances")
            continue
        gtype = entry.get("type")
        if gtype not in vocab.get("type", []):
            rep.add(
                where,
                f"gripper instance {name!r} has type {gtype!r}, not in vocabulary['type'] {vocab.get('type')}",
            )
        desc = entry.get("descriptor")
        if (
            not isinstance(desc, list)
            or len(desc) != len(DESCRIPTOR_FIELDS)
            or not all(isinstance(v, int | float) and math.isfinite(v) for v in desc)
        ):
            rep.add(
                where,
                f"gripper instance {name!r} descriptor must be {len(DESCRIPTOR_FIELDS)} finite numbers, got {desc!r}",
            )
        if name in taxonomy.gripper_instances and taxonomy.type_of(name) != gtype:
            rep.add(
                where,
                f"gripper instance {name!r} has type {gtype!r} but the taxonomy says {taxonomy.type_of(name)!r}",
            )
    for name in vocab.get("platform", []):
        if name not in (miga.get("platforms") or {}):
            rep.add(where, f"platform {name!r} of the vocabulary has no entry in platforms")
    _unique_names(miga.get("substep_vocabulary", []), where, "substep_vocabulary", rep)
    subs = record["substep_vocabulary"] or miga.get("substep_vocabulary") or []
    descs = miga.get("substep_descriptions") or {}
    for name in subs:
        if not isinstance(descs.get(name), str) or not descs.get(name):
            rep.add(where, f"sub-step {name!r} has no description in substep_descriptions")
    for cam_list in ("cameras", "depth_cameras"):
        _unique_names(miga.get(cam_list, []), where, cam_list, rep)


def _check_episode_metadata(episodes: list[dict], record: dict[str, Any], miga: dict, rep: _Report) -> None:
    vocab = record["vocabulary"] or {}
    insts = miga.get("gripper_instances") or {}
    missing_cols = [c for c in EPISODE_COLUMNS.values() if c not in episodes[0]] if episodes else []
    if missing_cols:
        restorable = [EPISODE_COLUMNS[f] for f in RESTORABLE_FIELDS if EPISODE_COLUMNS[f] in missing_cols]
        lost = [c for c in missing_cols if c not in restorable]
        how = (
            f"; `{REPAIR_COMMAND}` restores {restorable} from the frames' ids and the taxonomy"
            if restorable
            else ""
        )
        lost_note = f" and reports {lost} as not restorable (LeRobot kept no copy)" if lost else ""
        rep.add(
            "meta/episodes",
            f"missing per-episode column(s) {missing_cols} (LeRobot's delete_episodes and split_dataset "
            f"rebuild the episodes table without extra columns){how}{lost_note}",
        )
    for r in episodes:
        e = r.get("episode_index")
        where = f"meta/episodes episode {e}"
        for field, col in EPISODE_COLUMNS.items():
            if col in missing_cols:
                continue
            v = r.get(col)
            typ = EPISODE_FIELD_TYPES[field]
            if v is None or (typ is int and isinstance(v, bool)) or not isinstance(v, typ):
                rep.add(where, f"{col} is {v!r}, expected a {typ.__name__}", kind=f"type {col}")
        for level in GRIPPER_LEVELS:
            v = r.get(EPISODE_COLUMNS[level])
            if isinstance(v, str) and v not in vocab.get(level, []):
                rep.add(
                    where,
                    f"{EPISODE_COLUMNS[level]} {v!r} is not in vocabulary[{level!r}] {vocab.get(level)}",
                )
        inst, gtype = r.get(EPISODE_COLUMNS["instance"]), r.get(EPISODE_COLUMNS["type"])
        if isinstance(inst, str) and inst in insts and insts[inst].get("type") != gtype:
            rep.add(
                where,
                f"gripper {inst!r} is of type {insts[inst].get('type')!r}, but the episode says type {gtype!r}",
            )
        cat = r.get(EPISODE_COLUMNS["category"])
        if isinstance(cat, str) and cat not in TASK_CATEGORIES:
            rep.add(where, f"category {cat!r} is not one of {', '.join(TASK_CATEGORIES)}")
        origin = r.get(EPISODE_COLUMNS["origin"])
        if isinstance(origin, str) and origin not in ORIGINS:
            rep.add(where, f"origin {origin!r} is not one of {', '.join(ORIGINS)}")
        for col in ("strategy", "task_name"):
            v = r.get(EPISODE_COLUMNS[col])
            if isinstance(v, str) and not v.strip():
                rep.add(where, f"{EPISODE_COLUMNS[col]} is empty")
        success, fmode = r.get(EPISODE_COLUMNS["success"]), r.get(EPISODE_COLUMNS["failure_mode"])
        if isinstance(fmode, str):
            if fmode not in FAILURE_MODES and not re.fullmatch(r"[a-z][a-z0-9_]*", fmode):
                rep.add(
                    where,
                    f"failure_mode {fmode!r} is not a mode name (known: {', '.join(FAILURE_MODES[1:])})",
                )
            elif success is True and fmode:
                rep.add(where, f"episode is marked successful but has failure_mode {fmode!r}")


def _check_data(
    root: Path,
    info: dict,
    episodes: list[dict],
    rep: _Report,
    progress: bool = False,
    num_tasks: int | None = None,
) -> dict[str, np.ndarray] | None:
    """Read the frame columns of every data file, in LeRobot's order (files sorted, rows as stored),
    and check what LeRobotDataset relies on when it indexes them (see :func:`_check_frame_layout`)."""
    from tqdm import tqdm

    files = data_files(root)
    if not files:
        rep.add("data", "no data parquet file")
        return None
    features = info.get("features", {})
    # LeRobot loads the data files with exactly the non-video features as their schema
    # (Dataset.from_parquet(features=...)): an extra column fails the load, a missing one reads as None
    declared = [k for k, ft in features.items() if ft.get("dtype") != "video"]
    wanted = [k for k in declared if features[k].get("dtype") not in ("image", "string")]
    cols: dict[str, list[np.ndarray]] = {k: [] for k in wanted}
    row_file: list[np.ndarray] = []
    rels: list[str] = []
    complete = True
    for path in tqdm(files, desc="miga-validate: data files", unit="file", disable=not progress):
        rel = str(path.relative_to(root))
        try:
            names = pq.read_schema(path).names
        except Exception as err:
            rep.add(rel, f"unreadable parquet ({err})")
            return None
        missing = [k for k in declared if k not in names]
        extra = [c for c in names if c not in declared]
        if missing:
            rep.add(
                rel,
                f"missing column(s) {missing} declared in meta/info.json (LeRobotDataset reads them as None)",
                kind="datacols missing",
            )
            complete = False
        if extra:
            rep.add(
                rel,
                f"column(s) {extra} not among the features of meta/info.json (LeRobotDataset cannot load "
                "the data: its column names don't match the features); drop them, or declare them as "
                "features",
                kind="datacols extra",
            )
        if missing:
            continue  # the other files are still checked for columns; the frames need every column
        table = pq.read_table(path, columns=wanted)
        for k in wanted:
            cols[k].append(column_to_numpy(table.column(k)))
        row_file.append(np.full(table.num_rows, len(rels), dtype=np.int32))
        rels.append(rel)
    if not complete:
        return None
    out = {k: np.concatenate(v) for k, v in cols.items()}
    _check_finite(out, rep)
    ep = out.get("episode_index")
    if ep is not None:
        counts = (
            np.bincount(ep.astype(np.int64), minlength=len(episodes))
            if len(ep)
            else np.zeros(len(episodes), int)
        )
        for r in episodes:
            e = r["episode_index"]
            n = int(counts[e]) if e < len(counts) else 0
            if n != r.get("length"):
                rep.add(
                    f"data episode {e}",
                    f"{n} frames in the data but length {r.get('length')} in meta/episodes",
                )
        _check_frame_layout(out, np.concatenate(row_file), rels, info, episodes, num_tasks, rep)
    return out


def _check_frame_layout(
    cols: dict[str, np.ndarray],
    row_file: np.ndarray,
    rels: list[str],
    info: dict,
    episodes: list[dict],
    num_tasks: int | None,
    rep: _Report,
) -> None:
    """LeRobot's bookkeeping columns, which it trusts rather than checks.

    LeRobotDataset reads the data rows by position (files sorted, rows as stored): ``index`` and
    the episodes table's ``dataset_from_index`` / ``dataset_to_index`` are positions there (delta
    timestamps are queried by them), a frame's video is decoded at its episode's ``from_timestamp``
    plus its ``timestamp``, and its task is ``tasks.parquet``'s row ``task_index``. A wrong value is
    no error to LeRobot: it returns another frame, another episode's video frames, or fails
    mid-training. Problems are named by data file, episode and frame (the frame's position in its
    episode), one line per episode and kind with a count. Vectorised over all frames: only the
    episodes with a problem are looked at one by one (datasets have thousands of episodes).
    """
    ep = cols["episode_index"].astype(np.int64)
    n = len(ep)
    if n == 0:
        return
    order = np.argsort(ep, kind="stable")  # rows grouped by episode, in data order inside each
    starts = np.flatnonzero(np.r_[True, ep[order][1:] != ep[order][:-1]])
    lengths = np.diff(np.r_[starts, n])
    group = np.empty(n, np.int64)  # each row's episode group (0..G-1, by episode index)
    group[order] = np.repeat(np.arange(len(starts)), lengths)
    pos = np.empty(n, np.int64)  # each row's position within its episode
    pos[order] = np.arange(n) - np.repeat(starts, lengths)
    first, last = order[starts], order[starts + lengths - 1]

    def where(i: int) -> str:
        return f"{rels[row_file[i]]} episode {int(ep[i])} frame {int(pos[i])}"

    def first_bad(mask: np.ndarray) -> list[tuple[int, int]]:
        """(first bad row, number of bad rows) of each episode with a bad row, by episode."""
        bad = order[mask[order]]  # grouped by episode, in data order inside each
        if not len(bad):
            return []
        _, at, count = np.unique(group[bad], return_index=True, return_counts=True)
        return list(zip(bad[at].tolist(), count.tolist(), strict=True))

    index = cols.get("index")
    if index is not None:
        bad = np.flatnonzero(index.astype(np.int64) != np.arange(n))
        if len(bad):
            i = int(bad[0])
            rep.add(
                where(i),
                f"index is {int(index[i])}, expected {i} (its row in the data: LeRobot looks frames up by "
                f"position, so 'index' must run 0..{n - 1} in file order); {len(bad)} frame(s) in all "
                "are off",
            )
    by_ep = {r.get("episode_index"): r for r in episodes}
    for g, (i, j) in enumerate(zip(first.tolist(), last.tolist(), strict=True)):
        e, length, r = int(ep[i]), int(lengths[g]), by_ep.get(int(ep[i]))
        at = f"{rels[row_file[i]]} episode {e}"
        if r is None:
            rep.add(
                where(i),
                f"{length} frame(s) of an episode that meta/episodes does not have",
                kind="layout unknown episode",
            )
        elif j - i + 1 != length:
            rep.add(
                at,
                f"its frames are not contiguous in the data (rows {i}..{j} mix in other episodes' "
                "frames); LeRobot reads an episode as one run of rows",
                kind="layout contiguous",
            )
        elif length == r.get("length") and (i, j + 1) != (
            r.get("dataset_from_index"),
            r.get("dataset_to_index"),
        ):
            rep.add(
                at,
                f"its frames are rows [{i}, {j + 1}) of the data but meta/episodes gives "
                f"dataset_from_index/dataset_to_index [{r.get('dataset_from_index')}, "
                f"{r.get('dataset_to_index')}) (LeRobot would read another episode's frames)",
                kind="layout range",
            )
    fi = cols.get("frame_index")
    if fi is not None:
        fi = fi.astype(np.int64).reshape(-1)
        for i, count in first_bad(fi != pos):
            g = int(group[i])
            length = int(lengths[g])
            mine = fi[order[starts[g] : starts[g] + length]]
            dup = " (a duplicate)" if np.count_nonzero(mine == fi[i]) > 1 else ""
            rep.add(
                where(i),
                f"frame_index is {int(fi[i])}{dup}, expected {int(pos[i])}: an episode's frame_index must "
                f"run 0..{length - 1} in order (wrong in {count} of its {length} frames)",
                kind="layout frame_index",
            )
    ts, fps = cols.get("timestamp"), float(info.get("fps") or 0)
    if ts is not None and fps > 0:
        ts = ts.astype(np.float64).reshape(-1)
        expected = pos / fps
        # a float32 timestamp is only as exact as its rounding: allow that on top of LeRobot's tolerance
        tol = VIDEO_TOLERANCE_S + np.spacing(np.abs(expected).astype(np.float32)).astype(np.float64)
        off = ts - expected
        for i, count in first_bad(np.abs(off) > tol):
            g = int(group[i])
            length = int(lengths[g])
            mine = order[starts[g] : starts[g] + length]
            if count == length and np.ptp(off[mine]) <= 2 * tol[mine].max():
                how = (
                    f"all by {off[i]:+.4f} s: LeRobotDataset would return the video frames of another "
                    "time, or of the next episode"
                )
            elif np.any(np.diff(ts[mine]) <= 0):
                how = (
                    "and the timestamps are out of order: LeRobotDataset would return these frames' "
                    "video out of order"
                )
            else:
                how = "LeRobotDataset would return the video frames of another time"
            rep.add(
                where(i),
                f"timestamp is {ts[i]:.4f} s, expected frame_index / fps = {int(pos[i])} / {fps:g} = "
                f"{expected[i]:.4f} s (LeRobot's tolerance: {VIDEO_TOLERANCE_S:g} s); {count} of the "
                f"episode's {length} timestamps are off, {how}",
                kind="layout timestamp",
            )
    ti = cols.get("task_index")
    if ti is not None and num_tasks is not None:
        ti = ti.astype(np.int64).reshape(-1)
        for i, count in first_bad((ti < 0) | (ti >= num_tasks)):
            rep.add(
                where(i),
                f"task_index {int(ti[i])} has no row in meta/tasks.parquet (task_index 0..{num_tasks - 1}); "
                f"LeRobotDataset raises IndexError on this frame ({count} of the episode's "
                f"{int(lengths[group[i]])} frames have no task)",
                kind="layout task_index",
            )


def _check_finite(cols: dict[str, np.ndarray], rep: _Report) -> None:
    """Every floating-point frame column holds finite values only."""
    ep, fi = cols.get("episode_index"), cols.get("frame_index")
    for key, values in cols.items():
        if not np.issubdtype(values.dtype, np.floating) or values.size == 0:
            continue
        bad = ~np.isfinite(values.reshape(len(values), -1))
        rows = np.nonzero(bad.any(axis=1))[0]
        if not len(rows):
            continue
        i = int(rows[0])
        where = (
            f"data episode {int(ep[i])} frame {int(fi[i])}" if ep is not None and fi is not None else "data"
        )
        kinds = sorted({"NaN" if np.isnan(v) else "inf" for v in values.reshape(len(values), -1)[i][bad[i]]})
        rep.add(
            where,
            f"{key!r} holds non-finite values ({'/'.join(kinds)} at dimension(s) "
            f"{np.nonzero(bad[i])[0].tolist()}); {len(rows)} frame(s) in all have NaN or inf in {key!r}",
            kind=f"finite {key}",
        )


def _decode_video(path: Path) -> tuple[np.ndarray, tuple[int, int] | None, str | None]:
    """Decode every frame of ``path`` (no pixel conversion): sorted frame times in seconds, the
    frame size (height, width) and the error that stopped decoding, if any."""
    import av

    times: list[float] = []
    size = None
    try:
        with av.open(str(path)) as container:
            stream = container.streams.video[0]
            stream.thread_type = "AUTO"
            base = stream.time_base
            for frame in container.decode(stream):
                if frame.pts is not None:
                    times.append(float(frame.pts * base))
                size = (frame.height, frame.width)
    except Exception as err:  # av.error.FFmpegError and friends: the file is damaged
        return np.sort(np.asarray(times)), size, " ".join(f"{type(err).__name__}: {err}".split())
    return np.sort(np.asarray(times)), size, None


def _check_frames(
    cols: dict[str, np.ndarray], episodes: list[dict], record: dict[str, Any], miga: dict, rep: _Report
) -> None:
    vocab = record["vocabulary"] or {}
    subs = record["substep_vocabulary"] or []
    ep = cols.get("episode_index")
    fi = cols.get("frame_index")
    if ep is None:
        return
    by_ep = {r["episode_index"]: r for r in episodes}
    for level, key in GRIPPER_KEYS.items():
        if key not in cols:
            continue
        vals = cols[key].astype(np.int64)
        names = vocab.get(level, [])
        bad = np.nonzero((vals < 0) | (vals >= len(names)))[0]
        for i in bad[:5]:
            rep.add(
                f"data episode {int(ep[i])} frame {int(fi[i])}",
                f"{key}={int(vals[i])} is outside vocabulary[{level!r}] (0..{len(names) - 1})",
                kind=f"range {key}",
            )
        if len(bad) > 5:
            rep.add("data", f"{key}: {len(bad)} frames outside the vocabulary in total", kind=f"range {key}")
        for e in np.unique(ep):
            m = ep == e
            u = np.unique(vals[m])
            r = by_ep.get(int(e), {})
            expected = r.get(EPISODE_COLUMNS[level])
            if len(u) != 1:
                rep.add(
                    f"data episode {int(e)}",
                    f"{key} changes inside the episode ({u.tolist()})",
                    kind=f"const {key}",
                )
            elif 0 <= u[0] < len(names) and isinstance(expected, str) and names[u[0]] != expected:
                rep.add(
                    f"data episode {int(e)}",
                    f"{key}={int(u[0])} reads {names[u[0]]!r} in the features' vocabulary but the episode's "
                    f"{EPISODE_COLUMNS[level]} says {expected!r}",
                    kind=f"match {key}",
                )
    dims = miga.get("environment_state_dims") or {}
    if ENV_STATE_KEY in cols and dims:
        env = cols[ENV_STATE_KEY].reshape(len(ep), -1)
        for task, d in dims.items():
            if not isinstance(d, int) or not 0 <= d <= env.shape[1]:
                rep.add(
                    MIGA_INFO_PATH, f"environment_state_dims[{task!r}] = {d!r} is not in [0, {env.shape[1]}]"
                )
                continue
            eps = [e for e, r in by_ep.items() if r.get(EPISODE_COLUMNS["task_name"]) == task]
            m = np.isin(ep, eps)
            if m.any() and np.any(env[m, d:] != 0):
                rep.add(f"data (task {task})", f"{ENV_STATE_KEY} is non-zero past its valid length {d}")
    if SUBSTEP_KEY in cols:
        vals = cols[SUBSTEP_KEY].astype(np.int64)
        bad = np.nonzero((vals < 0) | (vals >= len(subs)))[0]
        for i in bad[:5]:
            rep.add(
                f"data episode {int(ep[i])} frame {int(fi[i])}",
                f"{SUBSTEP_KEY}={int(vals[i])} is outside the sub-step vocabulary (0..{len(subs) - 1})",
                kind="range substep",
            )
        if len(bad) > 5:
            rep.add(
                "data",
                f"{SUBSTEP_KEY}: {len(bad)} frames have no valid sub-step in total",
                kind="range substep",
            )


def _check_videos(
    root: Path,
    info: dict,
    episodes: list[dict],
    rep: _Report,
    frame_cols: dict[str, np.ndarray] | None = None,
    decode: bool = False,
    progress: bool = False,
) -> None:
    from tqdm import tqdm

    features = info.get("features", {})
    fps = info.get("fps") or 1
    video_path = info.get("video_path")
    ep_col = frame_cols.get("episode_index") if frame_cols else None
    ts_col = frame_cols.get("timestamp") if frame_cols else None
    for key, ft in features.items():
        if ft.get("dtype") != "video":
            continue
        by_file: dict[Path, list[dict]] = {}
        for r in episodes:
            e = r["episode_index"]
            c, f = r.get(f"videos/{key}/chunk_index"), r.get(f"videos/{key}/file_index")
            if c is None or f is None or not video_path:
                rep.add(
                    f"meta/episodes episode {e}", f"no video location for {key!r}", kind=f"videoloc {key}"
                )
                continue
            path = root / video_path.format(video_key=key, chunk_index=c, file_index=f)
            if not path.is_file():
                rep.add(
                    f"meta/episodes episode {e}",
                    f"video file {path.relative_to(root)} of {key!r} is missing",
                    kind=f"videofile {key}",
                )
                continue
            dur = (r.get(f"videos/{key}/to_timestamp") or 0) - (r.get(f"videos/{key}/from_timestamp") or 0)
            if abs(dur * fps - (r.get("length") or 0)) > 1.5:
                rep.add(
                    f"meta/episodes episode {e}",
                    f"{key!r} video covers {dur * fps:.1f} frames but the episode has {r.get('length')}",
                    kind=f"videodur {key}",
                )
            by_file.setdefault(path, []).append(r)
        if not decode:
            continue
        bar = tqdm(by_file.items(), desc=f"miga-validate: decode {key}", unit="file", disable=not progress)
        for path, rows in bar:
            _check_decoded(root, path, key, ft, rows, fps, ep_col, ts_col, rep)


def _check_decoded(
    root: Path,
    path: Path,
    key: str,
    ft: dict,
    rows: list[dict],
    fps: float,
    ep_col: np.ndarray | None,
    ts_col: np.ndarray | None,
    rep: _Report,
) -> None:
    """The decoded frames of one video file against the episodes stored in it."""
    rel = str(path.relative_to(root))
    times, size, error = _decode_video(path)
    if error is not None:
        rep.add(rel, f"cannot be decoded past frame {len(times)} ({error})", kind=f"videodecode {key}")
    shape = list(ft.get("shape", []))[:2]
    if size is not None and len(shape) == 2 and list(size) != shape:
        rep.add(rel, f"frames are {size[0]}x{size[1]} but {key!r} is declared {shape[0]}x{shape[1]}")
    tol = VIDEO_TOLERANCE_S
    for r in rows:
        e, length = r["episode_index"], int(r.get("length") or 0)
        start, stop = r.get(f"videos/{key}/from_timestamp"), r.get(f"videos/{key}/to_timestamp")
        if start is None or stop is None or length == 0:
            continue
        if ep_col is not None and ts_col is not None and len(ep_col) == len(ts_col):
            ts = ts_col[ep_col == e].astype(np.float64).reshape(-1)
        else:
            ts = np.arange(length) / fps
        wanted = float(start) + ts
        where = f"meta/episodes episode {e}"
        if len(times):
            j = np.searchsorted(times, wanted)
            lo, hi = np.clip(j - 1, 0, len(times) - 1), np.clip(j, 0, len(times) - 1)
            nearest = np.minimum(np.abs(times[lo] - wanted), np.abs(times[hi] - wanted))
            missing = np.nonzero(nearest > tol)[0]
        else:
            missing = np.arange(len(wanted))
        if len(missing):
            rep.add(
                where,
                f"{key!r}: {rel} has no frame within {tol:g} s of {len(missing)} of the episode's "
                f"{len(wanted)} frame timestamps (the first at {wanted[missing[0]]:.4f} s); LeRobotDataset "
                "would raise FrameTimestampError",
                kind=f"videots {key}",
            )
            continue
        inside = int(np.count_nonzero((times >= float(start) - tol) & (times < float(stop) - tol)))
        if inside != length:
            rep.add(
                where,
                f"{key!r}: {rel} holds {inside} frames in [{float(start):.4f}, {float(stop):.4f}) s but the "
                f"episode has {length}",
                kind=f"videocount {key}",
            )


def _stat_array(v: Any) -> np.ndarray | None:
    try:
        a = np.asarray(v, dtype=np.float64)
    except (TypeError, ValueError):
        return None
    return a


def _check_stat_block(
    block: Any, key: str, ft: dict, where: str, rep: _Report, total: int | None
) -> dict | None:
    if not isinstance(block, dict):
        rep.add(where, f"no statistics for feature {key!r}", kind=f"nostats {where}")
        return None
    missing = [s for s in STAT_KEYS if s not in block]
    if missing:
        rep.add(where, f"{key}: missing statistic(s) {missing}", kind=f"missingstat {where}")
    arrs = {s: _stat_array(block[s]) for s in STAT_KEYS if s in block}
    is_visual = ft.get("dtype") in ("video", "image")
    shape = (ft["shape"][2], 1, 1) if is_visual else tuple(ft.get("shape", ()))
    for s, a in arrs.items():
        if a is None:
            rep.add(where, f"{key}.{s} is not numeric", kind=f"stattype {where}")
            continue
        want = (1,) if s == "count" else shape
        if a.shape != want and a.size != int(np.prod(want)):
            rep.add(where, f"{key}.{s} has shape {a.shape}, expected {want}", kind=f"statshape {where}")
        if not np.all(np.isfinite(a)):
            rep.add(where, f"{key}.{s} has non-finite values", kind=f"statfinite {where}")
    if "std" in arrs and arrs["std"] is not None and np.any(arrs["std"] < 0):
        rep.add(where, f"{key}.std is negative", kind=f"statstd {where}")
    seq = [arrs.get(s) for s in QUANTILE_ORDER]
    if all(a is not None for a in seq):
        try:
            for lo_name, hi_name, lo, hi in zip(
                QUANTILE_ORDER, QUANTILE_ORDER[1:], seq, seq[1:], strict=False
            ):
                if np.any(lo.reshape(-1) > hi.reshape(-1) + 1e-6 * (1 + np.abs(hi.reshape(-1)))):
                    rep.add(
                        where,
                        f"{key}: {lo_name} > {hi_name} (statistics out of order)",
                        kind=f"statorder {where}",
                    )
                    break
        except ValueError:
            pass
    count = arrs.get("count")
    if total is not None and not is_visual and count is not None and int(count.reshape(-1)[0]) != total:
        rep.add(
            where,
            f"{key}.count is {int(arrs['count'].reshape(-1)[0])}, expected {total} frames",
            kind=f"statcount {where}",
        )
    return arrs


def _check_stats(
    root: Path, info: dict, episodes: list[dict] | None, cols: dict | None, rep: _Report
) -> None:
    features = info.get("features", {})
    stats = _load_json(
        root / "meta" / "stats.json",
        rep,
        hint="LeRobotDataset loads without it, but lerobot-train takes the normalisation statistics from it",
    )
    keys = [k for k, ft in features.items() if ft.get("dtype") not in ("string", "language")]
    if stats is not None:
        for key in keys:
            arrs = _check_stat_block(
                stats.get(key), key, features[key], "meta/stats.json", rep, info.get("total_frames")
            )
            if (
                arrs is None
                or cols is None
                or key not in cols
                or key in BOOKKEEPING_KEYS  # LeRobot's edits leave these stale: not a MiGA problem
                or features[key].get("dtype") in ("video", "image")
            ):
                continue
            data = cols[key].astype(np.float64).reshape(len(cols[key]), -1)
            if len(data) == 0:
                continue
            for s, ref in (("min", data.min(0)), ("max", data.max(0)), ("mean", data.mean(0))):
                a = arrs.get(s)
                if a is None or a.size != ref.size:
                    continue
                tol = 1e-4 * (1 + np.abs(ref)) if s == "mean" else 1e-5 * (1 + np.abs(ref))
                if np.any(np.abs(a.reshape(-1) - ref) > tol):
                    rep.add(
                        "meta/stats.json",
                        f"{key}.{s} does not match the data ({np.round(a.reshape(-1)[:4], 5).tolist()} vs {np.round(ref[:4], 5).tolist()})",
                        kind=f"statdata {key}",
                    )
    if episodes is None:
        return
    for path in episode_files(root):
        names = set(pq.read_schema(path).names)
        rel = str(path.relative_to(root))
        for key in keys:
            missing = [s for s in STAT_KEYS if f"stats/{key}/{s}" not in names]
            if missing:
                rep.add(rel, f"per-episode statistics of {key!r} lack {missing}", kind=f"epstats {rel}")
