"""Merge MiGA datasets through LeRobot's own aggregation; vocabularies reconciled by name.

Datasets written with the same taxonomy have identical features (the vocabularies live in the
``names`` of ``observation.gripper.*`` and ``substep_index``), so LeRobot's
``lerobot.datasets.aggregate.aggregate_datasets`` merges them correctly by itself and this module
only adds the merged ``meta/miga.json`` (which LeRobot does not copy).

Datasets with different vocabularies (e.g. one written with a user-added gripper through
``MIGA_TAXONOMY_PATH``) are refused by LeRobot's feature check. :func:`aggregate_miga` reconciles
them by name: the merged vocabulary lists every name (taxonomy order, then names the taxonomy
lacks), each source whose vocabulary differs is staged as a copy with its index columns, their
statistics and its features' ``names`` rewritten (videos linked, not copied), and LeRobot
aggregates the staged copies. The result is renamed into place.

A dataset given twice (the same folder under two spellings, or a copy of it: the same frames) is
refused before any work: the merge would hold each of its episodes twice. A full disk is reported
as such, naming the output folder, and the staging folder is removed.
"""

from __future__ import annotations

import contextlib
import errno
import json
import logging
import os
import shutil
from collections import Counter
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa

from miga_dataset.atomic import atomic_write_text, follow_umask_tree
from miga_dataset.episodes import (
    atomic_write_table,
    data_files,
    episode_files,
    read_parquet,
    read_parquet_schema,
)
from miga_dataset.metadata import MigaInfo, canonical_order, read_miga_info, write_miga_info
from miga_dataset.schema import (
    ACTION_KEY,
    GRIPPER_KEYS,
    GRIPPER_LEVELS,
    STATE_KEY,
    SUBSTEP_KEY,
    LayoutMismatchError,
    MigaFormatError,
    describe_layout,
    identity_features,
    index_keys,
)
from miga_dataset.writer import clean_stale_staging, ensure_writable_parent, staging_path
from miga_taxonomy import Taxonomy, default_taxonomy

logger = logging.getLogger(__name__)

Source = tuple[str, Path]
#: LeRobot's own per-frame columns whose global statistics aggregation leaves stale
BOOKKEEPING_KEYS = ("timestamp", "frame_index", "episode_index", "index", "task_index")


def _as_sources(sources: Sequence[Source | str | os.PathLike]) -> list[Source]:
    out = []
    for s in sources:
        if isinstance(s, tuple):
            out.append((str(s[0]), Path(s[1])))
        else:
            p = Path(s)
            out.append((p.name, p))
    return out


#: what a full disk says, whatever wraps it (a ``shutil.Error`` list, PyAV, pyarrow)
_NO_SPACE_TEXTS = (os.strerror(errno.ENOSPC), os.strerror(errno.EDQUOT))


def is_out_of_space(err: BaseException | None) -> bool:
    """Whether ``err`` (or what it wraps) means the disk or the quota is full."""
    for _ in range(8):  # the exception, its cause / context, ...: a short chain
        if err is None:
            return False
        if isinstance(err, OSError) and err.errno in (errno.ENOSPC, errno.EDQUOT):
            return True
        # also copytree's shutil.Error: its text lists (src, dst, why) for every file that failed
        if any(t in str(err) for t in _NO_SPACE_TEXTS):
            return True
        err = err.__cause__ or err.__context__
    return False


def human_size(n: float) -> str:
    """``1.5 GB``: a byte count for a message."""
    for unit in ("B", "kB", "MB", "GB", "TB"):
        if n < 1000 or unit == "TB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1000
    return f"{n:.1f} TB"  # pragma: no cover - the loop returns


def tree_size(folders: Sequence[Path]) -> int:
    """Bytes of the files under ``folders`` (following the links a staged source has)."""
    total = 0
    for folder in folders:
        for dirpath, _, files in os.walk(folder, followlinks=True):
            for name in files:
                with contextlib.suppress(OSError):  # a file removed meanwhile: not counted
                    total += os.stat(os.path.join(dirpath, name)).st_size
    return total


def free_space(folder: Path) -> str:
    """The free space of the file system holding ``folder``, for a message."""
    try:
        return human_size(shutil.disk_usage(folder).free)
    except OSError:
        return "unknown"


def _vocab_of(info: MigaInfo) -> dict[str, list[str]]:
    """Frame column -> vocabulary of one source."""
    out = {GRIPPER_KEYS[level]: list(info.vocabulary[level]) for level in GRIPPER_LEVELS}
    out[SUBSTEP_KEY] = list(info.substep_vocabulary)
    return out


def merge_infos(
    infos: Sequence[MigaInfo], taxonomy: Taxonomy | None = None
) -> tuple[MigaInfo, list[dict[str, np.ndarray]]]:
    """The merged ``MigaInfo`` and, per source, old -> new index arrays by frame column.

    Sources with one and the same vocabulary keep it (identity maps); otherwise the merged
    vocabulary lists every name, those of the taxonomy in its order first.
    """
    taxonomy = taxonomy or default_taxonomy()
    if not infos:
        raise MigaFormatError("nothing to merge: no source dataset given")
    # hide_gripper: blind-gripper and sighted episodes see different images and state dims
    for attr in (
        "state_layout",
        "action_layout",
        "cameras",
        "depth_cameras",
        "descriptor_fields",
        "hide_gripper",
    ):
        values = {str(getattr(info, attr)) for info in infos}
        if len(values) > 1:
            raise MigaFormatError(f"cannot merge: the sources differ in {attr} ({sorted(values)})")
    vocabs = [_vocab_of(info) for info in infos]
    if all(v == vocabs[0] for v in vocabs):
        vocabulary = dict(infos[0].vocabulary)
        substeps = list(infos[0].substep_vocabulary)
    else:
        vocabulary = {
            level: canonical_order(
                (n for info in infos for n in info.vocabulary[level]), taxonomy.vocabulary()[level]
            )
            for level in GRIPPER_LEVELS
        }
        substeps = canonical_order(
            (n for info in infos for n in info.substep_vocabulary), taxonomy.substep_vocabulary()
        )
    # what the sources themselves say about each name (a user gripper the local taxonomy lacks)
    known = MigaInfo()
    for info in infos:
        for attr in ("gripper_instances", "gripper_types", "platforms"):
            dst = getattr(known, attr)
            for name, entry in getattr(info, attr).items():
                if name in dst and _differs(dst[name], entry):
                    raise MigaFormatError(
                        f"cannot merge: {attr[:-1].replace('_', ' ')} {name!r} is described differently "
                        f"in two sources ({dst[name]} vs {entry})"
                    )
                dst.setdefault(name, entry)
        for name, desc in info.substep_descriptions.items():
            known.substep_descriptions.setdefault(name, desc)
    merged = MigaInfo.for_vocabulary(vocabulary, substeps, taxonomy, known=known)
    first = infos[0]
    merged.cameras, merged.depth_cameras = list(first.cameras), list(first.depth_cameras)
    merged.state_layout, merged.action_layout = first.state_layout, first.action_layout
    merged.hide_gripper = first.hide_gripper
    for info in infos:
        for task, dim in info.environment_state_dims.items():
            if merged.environment_state_dims.get(task, dim) != dim:
                raise MigaFormatError(
                    f"cannot merge: task {task} has environment_state length {dim} in one source and "
                    f"{merged.environment_state_dims[task]} in another"
                )
            merged.environment_state_dims[task] = dim
    target = _vocab_of(merged)
    remaps = [
        {col: np.array([target[col].index(n) for n in v[col]], dtype=np.int64) for col in target}
        for v in vocabs
    ]
    return merged, remaps


def _differs(a: dict, b: dict) -> bool:
    keys = (set(a) | set(b)) - {"description"}
    return any(a.get(k) != b.get(k) for k in keys)


def _without_vocabularies(features: dict[str, dict]) -> dict[str, dict]:
    return {k: ({**ft, "names": None} if k in index_keys() else ft) for k, ft in features.items()}


def check_layouts(sources: Sequence[Source], infos: Sequence[MigaInfo]) -> None:
    """One action / state layout for all ``sources``, or one line naming each source's layout.

    A LeRobot training run reads one dataset, whose ``observation.state`` / ``action`` have one
    meaning per dimension; datasets of the MiGA eef layout, a joint-position layout (of one arm:
    its joint names) or a native one do not mix. Reads ``meta/info.json`` only.
    """
    labels = []
    for (_, root), info in zip(sources, infos, strict=True):
        path = root / "meta" / "info.json"
        feats = json.loads(path.read_text())["features"] if path.is_file() else {}
        parts = []
        for what, key, layout in (
            ("state", STATE_KEY, info.state_layout),
            ("action", ACTION_KEY, info.action_layout),
        ):
            ft = feats.get(key) or {}
            shape = list(ft.get("shape") or [])
            parts.append(f"{what} {describe_layout(layout, ft.get('names'), shape[0] if shape else None)}")
        labels.append((str(root), "; ".join(parts)))
    if len({label for _, label in labels}) > 1:
        listed = ", ".join(f"{root} [{label}]" for root, label in labels)
        raise LayoutMismatchError(
            f"cannot merge datasets of different action / state layouts: {listed}; a training run reads one "
            "dataset of one layout, so train on them separately (lerobot-train once per dataset, or "
            "--policy.init_from=<checkpoint> to carry a trained model over) or convert them to one layout "
            "first (e.g. simulated data of the recording's arm: miga-generate --action_layout=joint_pos "
            "--platforms='[<arm>]')"
        )


#: per-episode statistics that identify an episode's frames: a copy of a dataset keeps them, and so
#: does a copy rewritten by a tool (retagged, merged, pulled), while two recordings or two
#: generated episodes of different seeds never share them all
FINGERPRINT_STATS = tuple(
    f"stats/{key}/{stat}" for key in (STATE_KEY, ACTION_KEY) for stat in ("mean", "min", "max")
)


def episode_fingerprints(root: Path) -> list[tuple]:
    """One fingerprint per episode of ``root`` (length, tasks, state / action statistics), read from
    the episodes table only; empty when the table lacks those statistics (nothing can be told)."""
    out: list[tuple] = []
    for path in episode_files(root):
        names = set(read_parquet_schema(path).names)
        if not {"length", "tasks", *FINGERPRINT_STATS} <= names:
            return []
        for row in read_parquet(path, columns=["length", "tasks", *FINGERPRINT_STATS]).to_pylist():
            # 7 significant digits: the float32 statistics survive a rewrite (e.g. float32 -> float64)
            stats = tuple(tuple(f"{float(v):.7g}" for v in row[c] or ()) for c in FINGERPRINT_STATS)
            out.append((row["length"], tuple(row["tasks"] or ()), *stats))
    return out


def check_distinct_sources(sources: Sequence[Source]) -> None:
    """Refuse a dataset given twice: one folder under two spellings (``A``, ``./A``, a link to it)
    or a copy of it (every episode of one source has the frames of an episode of another).

    A partial overlap (some episodes in common) is only logged: sources may legitimately share a
    few episodes (e.g. a hand-made subset), but a whole dataset twice is always a mistake.
    """
    # each source as "source <n> (<path as given>)": two spellings of one folder may print alike
    label = [f"source {n} ({root})" for n, (_, root) in enumerate(sources, 1)]
    seen: dict[Path, int] = {}
    for n, (_, root) in enumerate(sources):
        real = Path(os.path.realpath(root))
        if real in seen:
            raise MigaFormatError(
                f"--sources names one dataset twice: {label[seen[real]]} and {label[n]} are the same folder "
                f"({real}); the merge would hold each of its episodes twice; give each dataset once"
            )
        seen[real] = n
    prints = [Counter(episode_fingerprints(root)) for _, root in sources]
    for j, fb in enumerate(prints):
        for i, fa in enumerate(prints[:j]):
            if not fa or not fb:
                continue
            shared = sum((fa & fb).values())
            if not shared:
                continue
            a, b, n_a, n_b = label[i], label[j], sum(fa.values()), sum(fb.values())
            if fa == fb:
                what = f"{b} holds the same {n_b} episodes as {a} (the same frames: a copy of it)"
            elif shared == n_b:
                what = f"every episode of {b} ({n_b}) is also in {a} (the same frames)"
            elif shared == n_a:
                what = f"every episode of {a} ({n_a}) is also in {b} (the same frames)"
            else:
                logger.warning(
                    "%s and %s share %d episode(s) with the same frames; the merge holds them twice",
                    a,
                    b,
                    shared,
                )
                continue
            raise MigaFormatError(
                f"--sources names one dataset twice: {what}; the merge would hold those episodes twice; "
                "give each dataset once"
            )


def check_compatible(sources: Sequence[Source]) -> list[dict[str, Any]]:
    """LeRobot's aggregation preconditions, as clear errors naming the offending source.

    The vocabularies in the index features' ``names`` may differ (they are reconciled by name);
    everything else must be what LeRobot's own feature check accepts. Reads ``meta/info.json``
    only (loading LeRobot's full metadata costs about a second each).
    """
    from lerobot.datasets.feature_utils import features_equal_for_merge

    infos = []
    for _, root in sources:
        path = root / "meta" / "info.json"
        if not path.is_file():
            raise MigaFormatError(f"source {root} is not a LeRobotDataset (meta/info.json missing)")
        info = json.loads(path.read_text())
        for ft in info["features"].values():
            ft["shape"] = tuple(ft["shape"])
        infos.append(info)
    first, first_root = infos[0], sources[0][1]
    for info, (_, root) in zip(infos[1:], sources[1:], strict=True):
        if info["fps"] != first["fps"]:
            raise MigaFormatError(
                f"cannot merge {root} (fps {info['fps']}) with {first_root} (fps {first['fps']})"
            )
        if info.get("robot_type") != first.get("robot_type"):
            raise MigaFormatError(
                f"cannot merge {root} (robot_type {info.get('robot_type')!r}) with {first_root} "
                f"(robot_type {first.get('robot_type')!r}): LeRobot's aggregation needs one robot_type"
            )
        fa, fb = _without_vocabularies(first["features"]), _without_vocabularies(info["features"])
        if not features_equal_for_merge(fa, fb):
            diff = sorted(set(fa) ^ set(fb)) or sorted(
                k for k in set(fa) & set(fb) if {**fa[k], "info": None} != {**fb[k], "info": None}
            )
            raise MigaFormatError(
                f"cannot merge {root} with {first_root}: their features differ ({diff or 'feature info'})"
            )
    return infos


def aggregate_miga(
    sources: Sequence[Source | str | os.PathLike],
    repo_id: str,
    root: str | os.PathLike,
    *,
    taxonomy: Taxonomy | None = None,
    provenance: dict[str, Any] | None = None,
    record_sources: bool = True,
    progress: bool = False,
) -> Path:
    """Merge MiGA datasets ``sources`` into a new dataset at ``root`` (which must not exist).

    ``progress``: a progress bar (stderr) over the sources whose ids are remapped to the merged
    vocabulary; LeRobot's ``aggregate_datasets`` shows its own bars for the copy.
    """
    from lerobot.datasets.aggregate import aggregate_datasets
    from tqdm import tqdm

    root = Path(root)
    srcs = _as_sources(sources)
    if root.exists():
        raise MigaFormatError(f"output folder {root} already exists; choose another one")
    clean_stale_staging(root, ("aggregate", "reconcile"))  # what a killed merge left
    infos = [read_miga_info(r) for _, r in srcs]
    check_layouts(srcs, infos)
    check_compatible(srcs)
    check_distinct_sources(srcs)
    merged, remaps = merge_infos(infos, taxonomy)
    ensure_writable_parent(root)
    merged.provenance = dict(provenance or {})
    if record_sources:
        merged.provenance["aggregated_from"] = [{"repo_id": rid, "root": str(r)} for rid, r in srcs]
    staging = staging_path(root, "aggregate")
    staged: list[Path] = []
    try:
        roots = []
        names = {
            k: ft["names"]["vocabulary"]
            for k, ft in identity_features(merged.vocabulary, merged.substep_vocabulary).items()
        }
        todo = [_vocab_of(info) != names for info in infos]
        bar = tqdm(total=sum(todo), desc="miga-merge: remap ids", unit="dataset", disable=not progress)
        for (_, src), maps, remap in zip(srcs, remaps, todo, strict=True):
            if not remap:  # already in the merged vocabulary
                roots.append(src)
                continue
            stage = staging_path(root, "reconcile")
            staged.append(stage)
            stage_source(src, stage)
            remap_indices(stage, maps, names)
            roots.append(stage)
            bar.update()
        bar.close()
        aggregate_datasets(
            repo_ids=[rid for rid, _ in srcs],
            aggr_repo_id=repo_id,
            roots=roots,
            aggr_root=staging,
        )
        refresh_global_stats(staging, BOOKKEEPING_KEYS)
        write_miga_info(staging, merged)
        follow_umask_tree(staging)  # LeRobot's video concatenation leaves 0600 files (temp file + move)
        if root.exists():
            raise MigaFormatError(f"output folder {root} appeared while merging; not overwriting it")
        os.rename(staging, root)
    except BaseException as err:
        shutil.rmtree(staging, ignore_errors=True)
        if is_out_of_space(err):
            # the OSError names the file being copied, i.e. a source file: name what could not be
            # written instead, and what it would take
            need = tree_size([src / sub for _, src in srcs for sub in ("meta", "data", "videos")])
            raise MigaFormatError(
                f"--root {root}: no space left on the device to write the merged dataset (its sources hold "
                f"{human_size(need)}, {free_space(root.absolute().parent)} free in {root.absolute().parent}); "
                f"nothing was written (the partial copy {staging.name} was removed); free some space there "
                "or choose a --root on another disk, and re-run"
            ) from err
        raise
    finally:
        for stage in staged:
            shutil.rmtree(stage, ignore_errors=True)
    return root


def stage_source(src: Path, stage: Path) -> None:
    """A private copy of ``src`` whose ``meta/`` and ``data/`` may be rewritten (videos linked)."""
    stage.mkdir(parents=True)
    shutil.copytree(src / "meta", stage / "meta")
    shutil.copytree(src / "data", stage / "data")
    if (src / "videos").exists():
        try:
            os.symlink((src / "videos").resolve(), stage / "videos", target_is_directory=True)
        except OSError:  # no symbolic links on this file system
            shutil.copytree(src / "videos", stage / "videos")


def remap_indices(
    root: Path, maps: Mapping[str, np.ndarray], vocabularies: Mapping[str, Sequence[str]] | None = None
) -> None:
    """Rewrite index columns of the dataset folder ``root`` in place: value ``j`` of column ``c``
    becomes ``maps[c][j]``; their per-episode and global statistics follow, and with
    ``vocabularies`` the features' ``names`` become the new vocabularies (column -> names).

    ``root`` must be a private copy (see :func:`stage_source`): files are rewritten one by one.
    """
    from lerobot.datasets.compute_stats import DEFAULT_QUANTILES, aggregate_stats, get_feature_stats
    from lerobot.datasets.io_utils import load_stats

    columns = list(maps)
    per_episode: dict[str, dict[int, np.ndarray]] = {c: {} for c in columns}
    for path in data_files(root):
        table = read_parquet(path)
        ep = table.column("episode_index").to_numpy()
        for col in columns:
            lut = np.asarray(maps[col], dtype=np.int64)
            old = np.asarray(table.column(col).to_pylist(), dtype=np.int64).reshape(-1)
            if len(old) and (old.min() < 0 or old.max() >= len(lut)):
                bad = int(old.max()) if old.max() >= len(lut) else int(old.min())
                raise MigaFormatError(
                    f"{path}: {col} holds index {bad} outside its vocabulary (size {len(lut)}); "
                    "run miga-validate on this dataset"
                )
            new = lut[old] if len(old) else old
            idx = table.column_names.index(col)
            field_ = table.schema.field(idx)
            table = table.set_column(idx, field_, pa.array(new, type=field_.type))
            for e in np.unique(ep):
                per_episode[col][int(e)] = new[ep == e]
        atomic_write_table(table, path, one_row_group_per_episode=True)

    ep_stats: list[dict[str, dict[str, np.ndarray]]] = []
    for path in episode_files(root):
        table = read_parquet(path)
        order = table.column("episode_index").to_pylist()
        for col in columns:
            stats_rows = [
                get_feature_stats(per_episode[col][e], axis=0, keepdims=True, quantile_list=DEFAULT_QUANTILES)
                for e in order
                if e in per_episode[col]
            ]
            ep_stats.extend({col: r} for r in stats_rows)
            if len(stats_rows) != len(order):
                raise MigaFormatError(f"{root}: some episodes of {path.name} have no frames in data/")
            for stat in stats_rows[0] if stats_rows else ():
                name = f"stats/{col}/{stat}"
                if name not in table.column_names:
                    continue
                i = table.column_names.index(name)
                typ = table.schema.field(i).type
                cast = int if pa.types.is_integer(getattr(typ, "value_type", typ)) else float
                values = [[cast(v) for v in np.asarray(s[stat]).reshape(-1)] for s in stats_rows]
                table = table.set_column(i, table.schema.field(i), pa.array(values, type=typ))
        atomic_write_table(table, path)
    if ep_stats:
        merged: dict[str, list] = {}
        for row in ep_stats:
            for col, st in row.items():
                merged.setdefault(col, []).append({col: st})
        stats = load_stats(root) or {}
        for rows in merged.values():
            stats.update(aggregate_stats(rows))
        write_sorted_stats(stats, root)
    if vocabularies:
        from miga_taxonomy import vocabulary_feature

        info_path = root / "meta" / "info.json"
        info = json.loads(info_path.read_text())
        for col, names in vocabularies.items():
            if col in info["features"]:
                info["features"][col]["names"] = vocabulary_feature(names)["names"]
        _atomic_write_json(info_path, info)


def write_sorted_stats(stats: dict[str, dict], root: Path) -> None:
    """LeRobot's ``write_stats`` with the features in name order: ``aggregate_stats`` collects them
    in a set, so without this ``meta/stats.json``'s bytes would change with ``PYTHONHASHSEED``
    (same content, another order) and two runs of one seed would not be byte-identical."""
    from lerobot.datasets.io_utils import write_stats

    write_stats({key: stats[key] for key in sorted(stats)}, root)


def _atomic_write_json(path: Path, obj: Any) -> None:
    atomic_write_text(path, json.dumps(obj, indent=4))


def refresh_global_stats(root: Path, keys: Sequence[str]) -> None:
    """Recompute ``meta/stats.json`` entries of scalar / vector ``keys`` from the per-episode stats.

    LeRobot's aggregation shifts the per-episode statistics of ``index`` / ``episode_index`` /
    ``task_index`` but keeps the sources' global ones; this makes both agree again.
    """
    from lerobot.datasets.compute_stats import aggregate_stats
    from lerobot.datasets.io_utils import load_stats

    ep_stats: list[dict[str, dict[str, np.ndarray]]] = []
    for path in episode_files(root):
        names = read_parquet_schema(path).names
        cols = [n for n in names if n.startswith("stats/") and n.split("/")[1] in keys]
        table = read_parquet(path, columns=cols)
        rows = table.to_pylist()
        for row in rows:
            ep: dict[str, dict[str, np.ndarray]] = {}
            for name, value in row.items():
                _, key, stat = name.split("/", 2)
                ep.setdefault(key, {})[stat] = np.asarray(value, dtype=np.float64).reshape(-1)
            ep_stats.append(ep)
    if not ep_stats:
        return
    stats = load_stats(root) or {}
    stats.update(aggregate_stats(ep_stats))
    write_sorted_stats(stats, root)
