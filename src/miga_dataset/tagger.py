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
:mod:`miga_dataset.swap`). Re-running the same command on a dataset it already tagged with exactly these values is a no-op.
A full disk while staging is one line naming the dataset; the staging folder is removed.

Retagging (``retag=True``, e.g. to change the gripper of a generated dataset) replaces the identity
only: platform, gripper type and instance, their frame ids and the gripper-specific text. Every
other per-episode column (success, failure mode, task name, category, strategy, origin, seed) keeps
its value; a flag that would overwrite one of them is refused unless
``overwrite_episode_fields=True``, since no copy of the old values is kept.

Layouts: a ``observation.state`` / ``action`` without ``names`` whose size fits a MiGA eef layout
(8-D / 7-D) may as well be another robot's own vector, so it is refused until the layout is declared
(``state_layout`` / ``action_layout``), which also writes names into ``meta/info.json`` so every
later tool reads the same layout.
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

from miga_dataset.episodes import (
    atomic_write_table,
    hf_features_metadata_add,
    read_episode_table,
    read_parquet,
    write_episode_columns,
)
from miga_dataset.metadata import MigaInfo, read_miga_info, write_miga_info
from miga_dataset.schema import (
    ACTION_KEY,
    ACTION_LAYOUT,
    ACTION_LAYOUTS,
    DEPTH_SUFFIX,
    EPISODE_COLUMNS,
    GRIPPER_KEYS,
    GRIPPER_POS_NAME,
    IMAGE_KEY_PREFIX,
    JOINT_POS_LAYOUT,
    MIGA_INFO_PATH,
    NATIVE_LAYOUT,
    REPAIR_COMMAND,
    STATE_KEY,
    STATE_LAYOUT,
    STATE_LAYOUTS,
    SUBSTEP_KEY,
    TASK_CATEGORIES,
    UNSEGMENTED,
    MigaFormatError,
    feature_layout,
    features_layouts,
    identity_features,
    layout_names,
)
from miga_dataset.swap import (  # READY, SWAPPED: re-exported for callers of this module
    READY,  # noqa: F401
    SWAPPED,  # noqa: F401
    mark_ready,
    recover_all,
    start_staging,
    swap_in,
)
from miga_dataset.swap import recover as _recover
from miga_taxonomy import Taxonomy, TaxonomyError, default_taxonomy

logger = logging.getLogger(__name__)

STAGING = ".miga-tag-staging"
BACKUP = ".miga-tag-backup"
#: per-episode values of a first tag when no flag gives them
DEFAULT_CATEGORY = "other"
DEFAULT_STRATEGY = "demonstration"
#: the per-episode fields a retag replaces (the gripper identity); every other one is kept
IDENTITY_FIELDS = ("platform", "type", "instance", "gripper_description")
#: flag -> episode fields it sets (``--success`` also decides the failure mode)
FLAG_FIELDS = {
    "category": ("category",),
    "strategy": ("strategy",),
    "task_name": ("task_name",),
    "success": ("success", "failure_mode"),
}
#: the layout flags of miga-tag, by feature
LAYOUT_FLAGS = {STATE_KEY: "--state_layout", ACTION_KEY: "--action_layout"}


def recover(root: str | os.PathLike, staging_name: str = STAGING, backup_name: str = BACKUP) -> str | None:
    """Finish or undo a ``miga-tag`` swap interrupted by a kill (see :func:`miga_dataset.swap.recover`)."""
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


def _flag_text(value: object) -> str:
    return str(value).lower() if isinstance(value, bool) else str(value)


def resolve_layouts(
    root: Path,
    features: dict[str, dict],
    declared: dict[str, str | None],
    old: MigaInfo | None = None,
) -> tuple[dict[str, str], dict[str, list[str]]]:
    """The layout of ``observation.state`` and ``action`` (key -> layout) and the names to write into
    their features (key -> names, for the unnamed ones whose layout was declared).

    Names decide a layout; without names only a size that fits no MiGA layout is unambiguous
    (``native``). An unnamed 8-D state / 7-D action may be the MiGA eef layout or any other robot's
    vector of that size: it needs ``declared`` (``--state_layout`` / ``--action_layout``), or on a
    retag the layout the first tag recorded (``old``).
    """
    layouts: dict[str, str] = {}
    names_out: dict[str, list[str]] = {}
    unknown: list[str] = []
    for key, allowed, eef, short in (
        (STATE_KEY, STATE_LAYOUTS, STATE_LAYOUT, "state"),
        (ACTION_KEY, ACTION_LAYOUTS, ACTION_LAYOUT, "action"),
    ):
        flag, want = LAYOUT_FLAGS[key], declared.get(key)
        ft = features.get(key)
        guessed = feature_layout(key, ft)
        names = (ft or {}).get("names")
        shape = list((ft or {}).get("shape") or [])
        vector = ft is not None and "float" in str(ft.get("dtype")) and len(shape) == 1
        if want is None:
            if old is not None:  # a retag keeps the layout the dataset already declares
                layouts[key] = old.state_layout if key == STATE_KEY else old.action_layout
            elif names is None and guessed == eef:
                unknown.append(key)
            else:
                layouts[key] = guessed
            continue
        if want not in allowed:
            raise MigaFormatError(f"{flag} {want!r} is not one of {', '.join(allowed)}")
        if ft is None:
            raise MigaFormatError(f"{flag}={want}: --root {root} has no {key!r} feature")
        if names is not None:  # the names already say it: a flag may only agree
            if want != guessed:
                raise MigaFormatError(
                    f"{flag}={want}: {key!r} of --root {root} is named {list(names)[:8]}, which is the "
                    f"{guessed} layout; leave {flag} out (it is for unnamed features)"
                )
        elif want == eef:
            if not vector or shape[0] != len(layout_names(key)):
                raise MigaFormatError(
                    f"{flag}={want}: {eef} is a {len(layout_names(key))}-D float vector, {key!r} of "
                    f"--root {root} is {(ft or {}).get('dtype')} {tuple(shape)}; declare {NATIVE_LAYOUT!r}"
                )
            names_out[key] = layout_names(key)
        elif want == JOINT_POS_LAYOUT:
            raise MigaFormatError(
                f"{flag}={want}: {key!r} of --root {root} has no names; a joint-position layout is known by "
                f"its names ('<joint>.pos' per joint, {GRIPPER_POS_NAME!r} last): write them into the "
                f"feature's names in meta/info.json and leave {flag} out"
            )
        elif vector:  # native, 1-D: names that no tool reads as a MiGA or joint layout
            names_out[key] = [f"{short}_{i}" for i in range(int(shape[0]))]
        layouts[key] = want
    if unknown:
        several = len(unknown) > 1
        dims = " and ".join(f"{k} ({next(iter(features[k]['shape']))}-D)" for k in unknown)
        eef_flags = " ".join(
            f"{LAYOUT_FLAGS[k]}={STATE_LAYOUT if k == STATE_KEY else ACTION_LAYOUT}" for k in unknown
        )
        native_flags = " ".join(f"{LAYOUT_FLAGS[k]}={NATIVE_LAYOUT}" for k in unknown)
        raise MigaFormatError(
            f"--root {root}: {dims} {'have' if several else 'has'} no names in meta/info.json, so "
            f"{'their' if several else 'its'} layout cannot be known: the MiGA eef "
            f"{'layouts have these sizes' if several else 'layout has this size'}, and so may any other "
            f"robot's own values; declare it: {eef_flags} (MiGA's eef pose: position, axis-angle, gripper) or "
            f"{native_flags} (the robot's own values), or name the "
            f"{'features' if several else 'feature'} in meta/info.json "
            f"('<joint>.pos' names ending with {GRIPPER_POS_NAME!r} for joint positions)"
        )
    return layouts, names_out


def _retag_overwrites(
    rows: list[dict[str, Any]], given: dict[str, Any], fields_now: dict[int, dict[str, Any]]
) -> list[str]:
    """What the flags in ``given`` (flag -> value) would overwrite on a retag, one phrase per flag."""
    out = []
    for flag, value in given.items():
        field = FLAG_FIELDS[flag][0]
        differ = [r for r in rows if fields_now[r["episode_index"]].get(field) not in (None, value)]
        if not differ:
            continue
        olds = sorted({_flag_text(fields_now[r["episode_index"]][field]) for r in differ})
        cols = " and ".join(EPISODE_COLUMNS[f] for f in FLAG_FIELDS[flag])
        shown = ", ".join(olds[:3]) + (", ..." if len(olds) > 3 else "")
        out.append(
            f"--{flag}={_flag_text(value)} {cols} of {len(differ)} of {len(rows)} episodes (now {shown})"
        )
    return out


def _stage_error(root: Path, err: BaseException, during: str) -> MigaFormatError | None:
    """One line for a file-system failure while staging or swapping (``None``: not one of those)."""
    from miga_dataset.aggregate import free_space, human_size, is_out_of_space, tree_size

    if is_out_of_space(err):
        need = human_size(tree_size([root / "meta", root / "data"]))
        return MigaFormatError(
            f"--root {root}: no space left on the device {during} (the new meta/ and data/ take about "
            f"{need}, {free_space(root)} free); the dataset is unchanged ({STAGING} was removed); free some "
            "space and re-run"
        )
    if isinstance(err, shutil.Error) and err.args and isinstance(err.args[0], list) and err.args[0]:
        # copytree's list of (src, dst, why) for every file that failed: its first entry, and a count
        first = err.args[0][0]
        src, why = (first[0], first[2]) if isinstance(first, tuple) and len(first) == 3 else (first, "")
        return MigaFormatError(
            f"--root {root}: could not copy {len(err.args[0])} file(s) {during} (first: {src}: {why}); the "
            f"dataset is unchanged ({STAGING} was removed)"
        )
    return None


def tag_dataset(
    root: str | os.PathLike,
    *,
    platform: str,
    gripper: str,
    category: str | None = None,
    strategy: str | None = None,
    task_name: str | None = None,
    success: bool | None = None,
    retag: bool = False,
    taxonomy: Taxonomy | None = None,
    gripper_description: str | None = None,
    progress: bool = False,
    state_layout: str | None = None,
    action_layout: str | None = None,
    overwrite_episode_fields: bool = False,
) -> Path:
    """Tag every episode of the LeRobotDataset at ``root`` with one platform and gripper instance.

    ``gripper_description`` is the gripper-specific text stored per episode (default: the
    instance's taxonomy description); the LeRobot task of each episode is left as it is.
    ``category`` / ``strategy`` / ``task_name`` / ``success``: ``None`` is, on a first tag,
    ``"other"`` / ``"demonstration"`` / each episode's LeRobot task / ``True``, and on a retag each
    episode's own value; a value that differs from an episode's own needs
    ``overwrite_episode_fields`` on a retag. ``state_layout`` / ``action_layout``: the layout of an
    unnamed ``observation.state`` / ``action`` (see :func:`resolve_layouts`).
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
    if category is not None and category not in TASK_CATEGORIES:
        raise MigaFormatError(f"--category {category!r} is not one of {', '.join(TASK_CATEGORIES)}")
    if strategy is not None and not strategy:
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
    # the flags given (None: not given), by flag name
    given = {
        k: v
        for k, v in (
            ("category", category),
            ("strategy", strategy),
            ("task_name", task_name),
            ("success", success),
        )
        if v is not None and v != ""
    }
    wanted = {"platform": platform, "instance": gripper, "type": gtype, "gripper_description": description}
    wanted.update({FLAG_FIELDS[k][0]: v for k, v in given.items()})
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
    old_info = read_miga_info(root) if already else None
    layouts, layout_names_out = resolve_layouts(
        root, features, {STATE_KEY: state_layout, ACTION_KEY: action_layout}, old_info
    )

    # --- the per-episode fields a retag keeps --------------------------------------------------------
    kept: dict[int, dict[str, Any]] = {}
    if already:
        rows = read_episode_table(root)
        kept = {
            r["episode_index"]: {
                f: r.get(col) for f, col in EPISODE_COLUMNS.items() if f not in IDENTITY_FIELDS
            }
            for r in rows
        }
        overwrites = _retag_overwrites(rows, given, kept)
        if overwrites and not overwrite_episode_fields:
            raise MigaFormatError(
                f"--root {root}: --retag=true replaces the gripper identity only (platform, gripper type and "
                "instance, their frame ids, miga/gripper_description); "
                + "; ".join(overwrites)
                + "; no copy of the old values is kept: pass --overwrite_episode_fields=true to overwrite "
                "them, or leave those flags out to keep each episode's own"
            )

    # --- the new metadata -------------------------------------------------------------------------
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
    new.cameras, new.depth_cameras, _, _ = layout_from_features(features)
    new.state_layout, new.action_layout = layouts[STATE_KEY], layouts[ACTION_KEY]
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
                rows_ = _stats_for([per_episode[col][e] for e in order])
                ep_stats.extend({col: r} for r in rows_)
                for stat in rows_[0]:
                    name = f"stats/{col}/{stat}"
                    typ = pa.list_(pa.int64() if stat == "count" else pa.float64())
                    cast = int if stat == "count" else float
                    arr = pa.array(
                        [[cast(v) for v in np.asarray(r[stat]).reshape(-1)] for r in rows_], type=typ
                    )
                    if name in table.column_names:
                        table = table.set_column(table.column_names.index(name), name, arr)
                    else:
                        table = table.append_column(name, arr)
            atomic_write_table(table, path)
            for e, t in zip(order, tasks, strict=True):
                episode_meta[e] = _episode_fields(
                    kept.get(e, {}),
                    given if (not already or overwrite_episode_fields) else {},
                    task=t[0] if t else "unknown",
                )
                episode_meta[e].update(
                    platform=platform, type=gtype, instance=gripper, gripper_description=description
                )
        write_episode_columns(staging, episode_meta)
        # info.json and stats.json
        info["features"] = {**features, **identity_features(new.vocabulary, new.substep_vocabulary)}
        for key, names in layout_names_out.items():  # a declared layout, written where every tool reads it
            info["features"][key] = {**info["features"][key], "names": list(names)}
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
    except BaseException as err:
        shutil.rmtree(staging, ignore_errors=True)
        line = _stage_error(root, err, "while staging the tagged meta/ and data/")
        if line is not None:
            raise line from err
        raise

    # --- swap ----------------------------------------------------------------------------------
    try:
        swap_in(root, staging, backup)
    except OSError as err:  # swap_in rolled the dataset back before raising
        line = _stage_error(root, err, "while swapping the tagged meta/ and data/ in")
        if line is not None:
            raise line from err
        raise
    return root


def _episode_fields(kept: dict[str, Any], given: dict[str, Any], task: str) -> dict[str, Any]:
    """The non-identity fields of one episode: the flags ``given`` (flag -> value), else the
    episode's own values ``kept`` (a retag), else a first tag's defaults."""

    def pick(field: str, default: Any) -> Any:
        if field in given:
            return given[field]
        return kept[field] if kept.get(field) is not None else default

    success = bool(pick("success", True))
    if "success" in given:  # a success has no failure mode; a failure keeps its own, if it had one
        failure_mode = "" if success else (kept.get("failure_mode") or "natural")
    else:
        failure_mode = (
            kept["failure_mode"] if kept.get("failure_mode") is not None else ("" if success else "natural")
        )
    return {
        "task_name": pick("task_name", task),
        "category": pick("category", DEFAULT_CATEGORY),
        "strategy": pick("strategy", DEFAULT_STRATEGY),
        "success": success,
        "failure_mode": failure_mode,
        "origin": kept["origin"] if kept.get("origin") is not None else "tagged",
        "seed": kept["seed"] if kept.get("seed") is not None else -1,
    }
