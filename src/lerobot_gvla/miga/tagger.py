"""``miga-tag``: make any LeRobotDataset v3.0 a MiGA dataset, in place and atomically.

Tagging adds the identity frame columns (``observation.gripper.platform`` / ``.type`` /
``.instance``, and ``substep_index`` set to the sub-step ``unsegmented``), their statistics, the
per-episode ``miga/...`` columns (the LeRobot task stays the episode's instruction; the
gripper-specific text goes to ``miga/gripper_description``) and ``meta/miga.json``. The features
store the whole taxonomy's vocabularies in their ``names``, so two datasets tagged with different
grippers have identical features and LeRobot's own ``aggregate_datasets`` merges them with every
frame keeping its gripper. Videos are untouched.

Atomicity: the new ``meta/`` and ``data/`` are built in ``<root>/.miga-tag-staging`` and swapped in
with four renames (old folders parked in ``<root>/.miga-tag-backup``). An error before the swap
leaves the dataset exactly as it was; an error during the swap rolls it back. Killed at any point,
the next ``miga-tag`` (or any other ``miga-*`` tool opening the folder) completes or undoes the
update first (the staging folder carries a READY marker once complete; see
:mod:`lerobot_gvla.miga.swap`). Re-running the same command on a dataset it already tagged with exactly these values is a no-op.
"""

from __future__ import annotations

import json
import logging
import os
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
from tqdm import tqdm

from lerobot_gvla.miga.episodes import (
    atomic_write_table,
    hf_features_metadata_add,
    read_episode_table,
    read_parquet,
    write_episode_columns,
)
from lerobot_gvla.miga.metadata import MigaInfo, read_miga_info, write_miga_info
from lerobot_gvla.miga.schema import (
    DEPTH_SUFFIX,
    EPISODE_COLUMNS,
    GRIPPER_KEYS,
    IMAGE_KEY_PREFIX,
    MIGA_INFO_PATH,
    REPAIR_COMMAND,
    SUBSTEP_KEY,
    TASK_CATEGORIES,
    UNSEGMENTED,
    MigaFormatError,
    features_layouts,
    identity_features,
)
from lerobot_gvla.miga.swap import (  # READY, SWAPPED: re-exported for callers of this module
    READY,  # noqa: F401
    SWAPPED,  # noqa: F401
    mark_ready,
    recover_all,
    start_staging,
    swap_in,
)
from lerobot_gvla.miga.swap import recover as _recover
from miga_taxonomy import Taxonomy, TaxonomyError, default_taxonomy

logger = logging.getLogger(__name__)

STAGING = ".miga-tag-staging"
BACKUP = ".miga-tag-backup"


def recover(root: str | os.PathLike, staging_name: str = STAGING, backup_name: str = BACKUP) -> str | None:
    """Finish or undo a ``miga-tag`` swap interrupted by a kill (see :func:`lerobot_gvla.miga.swap.recover`)."""
    return _recover(root, staging_name, backup_name, "miga-tag")


def _already_tagged_so(root: Path, wanted: dict[str, Any]) -> bool:
    """Whether every episode of the MiGA dataset at ``root`` already has the ``wanted`` fields."""
    try:
        rows = read_episode_table(root)
    except MigaFormatError:
        return False
    cols = {f: EPISODE_COLUMNS[f] for f in wanted}
    return bool(rows) and all(r.get(cols[f]) == v for r in rows for f, v in wanted.items())


def _stats_for(values_per_episode: list[np.ndarray]) -> list[dict[str, np.ndarray]]:
    from lerobot.datasets.compute_stats import DEFAULT_QUANTILES, get_feature_stats

    return [
        get_feature_stats(v, axis=0, keepdims=True, quantile_list=DEFAULT_QUANTILES)
        for v in values_per_episode
    ]


def layout_from_features(features: dict[str, dict]) -> tuple[list[str], list[str], str, str]:
    """``(cameras, depth cameras, state layout, action layout)`` read from LeRobot features."""
    cams = [
        k[len(IMAGE_KEY_PREFIX) :]
        for k, ft in features.items()
        if k.startswith(IMAGE_KEY_PREFIX) and ft["dtype"] in ("video", "image")
    ]
    rgb = [c for c in cams if not ((features[IMAGE_KEY_PREFIX + c].get("info") or {}).get("is_depth_map"))]
    depth = [c[: -len(DEPTH_SUFFIX)] if c.endswith(DEPTH_SUFFIX) else c for c in cams if c not in rgb]
    depth = [c for c in depth if IMAGE_KEY_PREFIX + c + DEPTH_SUFFIX in features]

    # the MiGA eef layouts (their names, or unnamed with their dims), LeRobot's joint-position
    # layout (`<joint>.pos` names, e.g. an SO-101 recording), else native
    state, action = features_layouts(features)
    return rgb, depth, state, action


def tag_dataset(
    root: str | os.PathLike,
    *,
    platform: str,
    gripper: str,
    category: str = "other",
    strategy: str = "demonstration",
    task_name: str | None = None,
    success: bool = True,
    retag: bool = False,
    taxonomy: Taxonomy | None = None,
    gripper_description: str | None = None,
    progress: bool = False,
) -> Path:
    """Tag every episode of the LeRobotDataset at ``root`` with one platform and gripper instance.

    ``gripper_description`` is the gripper-specific text stored per episode (default: the
    instance's taxonomy description); the LeRobot task of each episode is left as it is.
    ``progress``: a progress bar (stderr) over the data files rewritten.
    """
    root = Path(root)
    taxonomy = taxonomy or default_taxonomy()
    # --- checks, before any work ------------------------------------------------------------------
    info_path = root / "meta" / "info.json"
    recovered = recover_all(root)  # before the root check: a kill may have parked meta/
    if not info_path.is_file():
        raise MigaFormatError(f"--root {root}: not a LeRobotDataset (meta/info.json missing)")
    try:
        taxonomy.platform(platform)
        gtype = taxonomy.type_of(gripper)
    except TaxonomyError as err:
        raise MigaFormatError(str(err)) from None
    if category not in TASK_CATEGORIES:
        raise MigaFormatError(f"--category {category!r} is not one of {', '.join(TASK_CATEGORIES)}")
    if not strategy:
        raise MigaFormatError("--strategy must be a non-empty string")
    if gripper_description is not None and not str(gripper_description).strip():
        raise MigaFormatError("--gripper_description must be a non-empty string (or left out)")
    description = gripper_description or taxonomy.instance(gripper).description or gripper.replace("_", " ")
    info = json.loads(info_path.read_text())
    if info.get("codebase_version") != "v3.0":
        raise MigaFormatError(
            f"--root {root}: codebase_version {info.get('codebase_version')!r}; miga-tag needs a v3.0 dataset "
            "(convert with lerobot's convert_dataset_v21_to_v30 first)"
        )
    features: dict[str, dict] = info["features"]
    already = (root / MIGA_INFO_PATH).is_file()
    present = [k for k in (*GRIPPER_KEYS.values(), SUBSTEP_KEY) if k in features]
    wanted = {
        "platform": platform,
        "instance": gripper,
        "type": gtype,
        "category": category,
        "strategy": strategy,
        "success": success,
        "gripper_description": description,
        **({"task_name": task_name} if task_name else {}),
    }
    if already and not retag and _already_tagged_so(root, wanted):  # e.g. a re-run after a kill
        logger.warning(
            "%s: already tagged with platform %s, gripper %s%s; nothing to do",
            root,
            platform,
            gripper,
            " (the interrupted run was completed)" if recovered else "",
        )
        return root
    if already and not retag:
        raise MigaFormatError(
            f"{root} is already a MiGA dataset; pass --retag=true to replace its gripper identity"
        )
    if present and not already:
        raise MigaFormatError(
            f"{root} already has column(s) {present} but no meta/miga.json (a LeRobot tool may have dropped "
            f"it); rebuild it with `{REPAIR_COMMAND}` instead, or retag after the repair"
        )

    # --- the new metadata -------------------------------------------------------------------------
    old_info = read_miga_info(root) if already else None
    old_substeps = old_info.substep_vocabulary if old_info is not None else None
    new = MigaInfo.for_vocabulary(taxonomy=taxonomy, known=old_info)
    if old_info is not None:
        new.provenance = dict(old_info.provenance)
        new.environment_state_dims = dict(old_info.environment_state_dims)
    # a retagged dataset keeps its sub-step labels, by name
    substep_map = None
    if old_substeps is not None and SUBSTEP_KEY in features:
        substep_map = np.array([new.substep_index(n) for n in old_substeps], dtype=np.int64)
    unsegmented = new.substep_index(UNSEGMENTED)
    new.cameras, new.depth_cameras, new.state_layout, new.action_layout = layout_from_features(features)
    history = list(new.provenance.get("tagged", []))
    history.append({"platform": platform, "instance": gripper, "type": gtype})
    new.provenance["tagged"] = history
    values = {
        GRIPPER_KEYS["platform"]: new.index("platform", platform),
        GRIPPER_KEYS["type"]: new.index("type", gtype),
        GRIPPER_KEYS["instance"]: new.index("instance", gripper),
    }

    staging, backup = root / STAGING, root / BACKUP
    try:
        start_staging(staging)
        shutil.copytree(root / "meta", staging / "meta")
        per_episode: dict[str, dict[int, np.ndarray]] = {k: {} for k in (*values, SUBSTEP_KEY)}
        # data files
        data_paths = sorted((root / "data").glob("*/*.parquet"))
        for path in tqdm(data_paths, desc="miga-tag: data files", unit="file", disable=not progress):
            rel = path.relative_to(root)
            table = read_parquet(path)
            ep = table.column("episode_index").to_numpy()
            n = table.num_rows
            new_cols: dict[str, np.ndarray] = {k: np.full(n, v, dtype=np.int64) for k, v in values.items()}
            if SUBSTEP_KEY in table.column_names and substep_map is not None:
                old = table.column(SUBSTEP_KEY).to_numpy().astype(np.int64)
                if n and (old.min() < 0 or old.max() >= len(substep_map)):
                    raise MigaFormatError(
                        f"{path}: {SUBSTEP_KEY} holds indices outside the sub-step vocabulary"
                    )
                new_cols[SUBSTEP_KEY] = substep_map[old]
            else:
                new_cols[SUBSTEP_KEY] = np.full(n, unsegmented, dtype=np.int64)
            for col, arr in new_cols.items():
                a = pa.array(arr, type=pa.int64())
                if col in table.column_names:
                    table = table.set_column(table.column_names.index(col), col, a)
                else:
                    table = table.append_column(col, a)
                for e in np.unique(ep):
                    per_episode[col][int(e)] = arr[ep == e]
            table = hf_features_metadata_add(table, {c: "int64" for c in new_cols})
            out = staging / rel
            out.parent.mkdir(parents=True, exist_ok=True)
            atomic_write_table(table, out, one_row_group_per_episode=True)
        # per-episode statistics and MiGA columns
        ep_stats: list[dict[str, dict]] = []
        episode_meta: dict[int, dict[str, Any]] = {}
        for path in sorted((staging / "meta" / "episodes").glob("*/*.parquet")):
            table = read_parquet(path)
            order = table.column("episode_index").to_pylist()
            tasks = table.column("tasks").to_pylist()
            for col in per_episode:
                missing = [e for e in order if e not in per_episode[col]]
                if missing:
                    raise MigaFormatError(f"{root}: episode(s) {missing[:5]} have no frames in data/")
                rows = _stats_for([per_episode[col][e] for e in order])
                ep_stats.extend({col: r} for r in rows)
                for stat in rows[0]:
                    name = f"stats/{col}/{stat}"
                    typ = pa.list_(pa.int64() if stat == "count" else pa.float64())
                    cast = int if stat == "count" else float
                    arr = pa.array(
                        [[cast(v) for v in np.asarray(r[stat]).reshape(-1)] for r in rows], type=typ
                    )
                    if name in table.column_names:
                        table = table.set_column(table.column_names.index(name), name, arr)
                    else:
                        table = table.append_column(name, arr)
            atomic_write_table(table, path)
            for e, t in zip(order, tasks, strict=True):
                episode_meta[e] = {
                    "platform": platform,
                    "type": gtype,
                    "instance": gripper,
                    "task_name": task_name or (t[0] if t else "unknown"),
                    "category": category,
                    "strategy": strategy,
                    "success": success,
                    "failure_mode": "" if success else "natural",
                    "origin": "tagged",
                    "seed": -1,
                    "gripper_description": description,
                }
        write_episode_columns(staging, episode_meta)
        # info.json and stats.json
        info["features"] = {**features, **identity_features(new.vocabulary, new.substep_vocabulary)}
        for _k, ft in info["features"].items():
            if isinstance(ft.get("shape"), tuple):
                ft["shape"] = list(ft["shape"])
        (staging / "meta" / "info.json").write_text(json.dumps(info, indent=4))
        from lerobot.datasets.compute_stats import aggregate_stats
        from lerobot.datasets.io_utils import load_stats, write_stats

        stats = load_stats(staging) or {}
        stats.update(aggregate_stats(ep_stats))
        write_stats(stats, staging)
        write_miga_info(staging, new)
        mark_ready(staging)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise

    # --- swap ----------------------------------------------------------------------------------
    swap_in(root, staging, backup)
    return root
