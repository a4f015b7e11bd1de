"""``miga-repair``: rebuild what LeRobot's own tools drop from a MiGA dataset, and upgrade 1.x data.

LeRobot's ``aggregate_datasets`` and ``lerobot-edit-dataset`` (merge, delete_episodes, split,
remove_feature) keep the features (and so the vocabularies in their ``names``), the data and the
videos, but drop ``meta/miga.json``; delete_episodes and split also rebuild the episodes table
without the ``miga/*`` columns. :func:`repair_dataset` puts back what can be put back:

* ``meta/miga.json`` from the features (vocabularies), the taxonomy (descriptors, sub-step
  descriptions) and any surviving copy of the file;
* the ``miga/platform|type|instance`` columns from the frames' ids, read through the features'
  vocabularies (the ids survive in ``data/``), and ``miga/gripper_description`` from the taxonomy;
* every other ``miga/*`` column (success, failure_mode, strategy, ...) from a ``reference`` dataset
  the edited one came from (episodes matched by their frames), or else reported as lost.

A dataset in the 1.x layout (vocabularies only in ``meta/miga.json``) is upgraded: its indices are
remapped by name into the whole taxonomy's vocabularies, which the features then store.

Atomic: the new ``meta/`` (and ``data/`` for an upgrade) are built in ``<root>/.miga-repair-staging``
and swapped in; a failure leaves the dataset as it was.
"""

from __future__ import annotations

import hashlib
import json
import logging
import os
import shutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from miga_dataset.episodes import (
    episode_files,
    read_episode_table,
    read_frame_columns,
    read_parquet_schema,
    write_episode_columns,
)
from miga_dataset.metadata import (
    MigaInfo,
    canonical_order,
    dataset_vocabularies,
    read_features,
    write_miga_info,
)
from miga_dataset.schema import (
    ACTION_KEY,
    ENV_STATE_KEY,
    EPISODE_COLUMNS,
    FORMAT_VERSION,
    GRIPPER_KEYS,
    GRIPPER_LEVELS,
    MIGA_INFO_PATH,
    STATE_KEY,
    SUBSTEP_KEY,
    SUPPORTED_FORMAT_MAJOR,
    MigaFormatError,
    identity_features,
)
from miga_dataset.validate import RESTORABLE_FIELDS
from miga_taxonomy import Taxonomy, default_taxonomy

logger = logging.getLogger(__name__)

STAGING = ".miga-repair-staging"
BACKUP = ".miga-repair-backup"


@dataclass
class RepairReport:
    """What :func:`repair_dataset` did, and what it could not do."""

    root: str
    #: what was rebuilt, in words (e.g. ``meta/miga.json``, ``miga/instance from the frames``)
    restored: list[str] = field(default_factory=list)
    #: per-episode fields that could not be restored (their columns stay absent)
    lost: list[str] = field(default_factory=list)
    #: other remarks (approximations, the upgrade)
    notes: list[str] = field(default_factory=list)
    changed: bool = False

    def summary(self) -> str:
        if not self.changed:
            return f"{self.root}: nothing to repair"
        lines = [f"{self.root}: repaired"]
        lines += [f"  restored: {r}" for r in self.restored]
        lines += [f"  note: {n}" for n in self.notes]
        if self.lost:
            lines.append(
                f"  NOT restored (no copy survives; pass --reference=<the dataset it came from>): "
                f"{', '.join(EPISODE_COLUMNS[f] for f in self.lost)}"
            )
        return "\n".join(lines)


def _raw_miga(root: Path) -> dict[str, Any] | None:
    path = root / MIGA_INFO_PATH
    if not path.is_file():
        return None
    try:
        raw = json.loads(path.read_text())
    except json.JSONDecodeError as err:
        raise MigaFormatError(
            f"{path}: not valid JSON ({err}); remove it and run miga-repair again"
        ) from None
    return raw if isinstance(raw, dict) else None


def _known_info(raw: dict[str, Any] | None) -> MigaInfo | None:
    """The surviving record as a ``MigaInfo`` (any format version), for its descriptors."""
    if raw is None:
        return None
    fields_ = set(MigaInfo.__dataclass_fields__)
    kwargs = {k: v for k, v in raw.items() if k in fields_ and k != "format_version"}
    try:
        return MigaInfo(**kwargs)
    except TypeError:
        return None


def _major(raw: dict[str, Any] | None) -> int | None:
    try:
        return int(str(raw.get("format_version")).split(".")[0]) if raw else None
    except ValueError:
        return None


def _episode_hashes(root: Path, keys: list[str]) -> dict[int, str]:
    cols = read_frame_columns(root, keys)
    order = np.lexsort((cols["frame_index"], cols["episode_index"]))
    ep = cols["episode_index"][order]
    out: dict[int, str] = {}
    for e in np.unique(ep):
        m = ep == e
        h = hashlib.sha1()
        for k in keys:
            h.update(np.ascontiguousarray(np.asarray(cols[k][order][m], dtype=np.float32)).tobytes())
        out[int(e)] = h.hexdigest()
    return out


def _match_reference(root: Path, reference: Path, features: dict) -> dict[int, dict[str, Any]]:
    """``episode_index -> reference episode row`` by identical frames (state and action)."""
    keys = [k for k in (ACTION_KEY, STATE_KEY) if k in features]
    if not keys:
        raise MigaFormatError(f"{root}: no action / state feature to match episodes with --reference")
    if set(keys) - set(read_features(reference)):
        raise MigaFormatError(
            f"--reference {reference} lacks feature(s) {keys}: not the dataset {root} came from"
        )
    ref_rows = {r["episode_index"]: r for r in read_episode_table(reference)}
    missing = [c for c in EPISODE_COLUMNS.values() if c not in next(iter(ref_rows.values()))]
    if missing:
        raise MigaFormatError(f"--reference {reference} lacks the per-episode column(s) {missing} itself")
    by_hash: dict[str, list[int]] = {}
    for e, h in _episode_hashes(reference, keys).items():
        by_hash.setdefault(h, []).append(e)
    out: dict[int, dict[str, Any]] = {}
    unmatched = []
    for e, h in _episode_hashes(root, keys).items():
        cands = by_hash.get(h, [])
        if len(cands) == 1:
            out[e] = ref_rows[cands[0]]
        elif not cands:
            unmatched.append(e)
        else:  # identical episodes: the same metadata only when every candidate agrees
            rows = [{c: ref_rows[x].get(c) for c in EPISODE_COLUMNS.values()} for x in cands]
            if all(r == rows[0] for r in rows):
                out[e] = ref_rows[cands[0]]
            else:
                unmatched.append(e)
    if unmatched:
        raise MigaFormatError(
            f"--reference {reference}: episode(s) {unmatched[:10]} of {root} match no single episode of it "
            "(same frames); give the dataset this one was edited from"
        )
    return out


def repair_dataset(
    root: str | os.PathLike,
    *,
    reference: str | os.PathLike | None = None,
    taxonomy: Taxonomy | None = None,
) -> RepairReport:
    """Rebuild ``meta/miga.json`` and the ``miga/*`` episode columns of the dataset at ``root``."""
    from miga_dataset.aggregate import remap_indices
    from miga_dataset.swap import mark_ready, recover_all, start_staging, swap_in
    from miga_dataset.tagger import layout_from_features

    root = Path(root)
    taxonomy = taxonomy or default_taxonomy()
    report = RepairReport(str(root))
    # --- checks, before any work ------------------------------------------------------------------
    info_path = root / "meta" / "info.json"
    recover_all(root)  # before the root check: a kill may have parked meta/
    if not info_path.is_file():
        raise MigaFormatError(f"--root {root}: not a LeRobotDataset (meta/info.json missing)")
    lr_info = json.loads(info_path.read_text())
    if lr_info.get("codebase_version") != "v3.0":
        raise MigaFormatError(
            f"--root {root}: codebase_version {lr_info.get('codebase_version')!r}; miga-repair needs v3.0"
        )
    features: dict[str, dict] = lr_info["features"]
    absent = [GRIPPER_KEYS[lv] for lv in GRIPPER_LEVELS if GRIPPER_KEYS[lv] not in features]
    if SUBSTEP_KEY not in features:
        absent.append(SUBSTEP_KEY)
    if absent:
        raise MigaFormatError(
            f"--root {root}: feature(s) {absent} are missing, so there is no gripper identity to repair "
            "(a plain LeRobotDataset is made a MiGA dataset with miga-tag)"
        )
    ref_root = Path(reference) if reference is not None else None
    if ref_root is not None and not (ref_root / "meta" / "info.json").is_file():
        raise MigaFormatError(f"--reference {ref_root}: not a LeRobotDataset (meta/info.json missing)")
    raw = _raw_miga(root)
    known = _known_info(raw)
    ref_raw = _raw_miga(ref_root) if ref_root is not None else None
    ref_known = _known_info(ref_raw) if _major(ref_raw) == SUPPORTED_FORMAT_MAJOR else None
    if known is None:
        known = ref_known  # the record of the dataset this one came from
    upgrade: dict[str, np.ndarray] | None = None
    try:
        vocab, subs = dataset_vocabularies(features)
    except MigaFormatError as err:  # indices without a vocabulary in the features: a 1.x dataset?
        major = _major(raw)
        known = _known_info(raw)
        if known is None or major is None or major >= SUPPORTED_FORMAT_MAJOR:
            raise MigaFormatError(
                f"--root {root}: {err}; and no meta/miga.json of an older format names the indices, so the "
                "grippers cannot be recovered (tag the dataset again with miga-tag --retag)"
            ) from None
        old = {GRIPPER_KEYS[lv]: list(known.vocabulary.get(lv, [])) for lv in GRIPPER_LEVELS}
        old[SUBSTEP_KEY] = list(known.substep_vocabulary)
        full = taxonomy.vocabulary()
        vocab = {lv: canonical_order([*full[lv], *old[GRIPPER_KEYS[lv]]], full[lv]) for lv in GRIPPER_LEVELS}
        subs = canonical_order(
            [*taxonomy.substep_vocabulary(), *old[SUBSTEP_KEY]], taxonomy.substep_vocabulary()
        )
        target = {GRIPPER_KEYS[lv]: vocab[lv] for lv in GRIPPER_LEVELS}
        target[SUBSTEP_KEY] = subs
        upgrade = {c: np.array([target[c].index(n) for n in old[c]], dtype=np.int64) for c in target}
        report.notes.append(
            f"upgraded format {raw.get('format_version')} to {FORMAT_VERSION}: indices remapped by name into "
            "the taxonomy's vocabularies, which the features' names now store"
        )

    # --- the frames' identity, per episode -------------------------------------------------------
    cols = read_frame_columns(root, [*GRIPPER_KEYS.values(), SUBSTEP_KEY])
    if upgrade is not None:
        for c, lut in upgrade.items():
            vals = cols[c].astype(np.int64).reshape(-1)
            if len(vals) and (vals.min() < 0 or vals.max() >= len(lut)):
                raise MigaFormatError(
                    f"--root {root}: {c} holds indices outside the vocabulary of meta/miga.json"
                )
            cols[c] = lut[vals]
    ep = cols["episode_index"]
    frame_ids: dict[int, dict[str, str]] = {}
    for e in np.unique(ep):
        m = ep == e
        names: dict[str, str] = {}
        for level in GRIPPER_LEVELS:
            u = np.unique(cols[GRIPPER_KEYS[level]][m])
            if len(u) != 1 or not 0 <= int(u[0]) < len(vocab[level]):
                raise MigaFormatError(
                    f"--root {root}: episode {int(e)} has {GRIPPER_KEYS[level]} values {u.tolist()} (one index "
                    f"into {len(vocab[level])} names expected); the frames cannot say its gripper"
                )
            names[level] = vocab[level][int(u[0])]
        frame_ids[int(e)] = names
    sub_vals = cols[SUBSTEP_KEY].astype(np.int64)
    if len(sub_vals) and (sub_vals.min() < 0 or sub_vals.max() >= len(subs)):
        raise MigaFormatError(f"--root {root}: {SUBSTEP_KEY} holds indices outside its vocabulary {subs}")

    # --- per-episode columns -----------------------------------------------------------------------
    rows = read_episode_table(root)
    present = set(read_parquet_schema(episode_files(root)[0]).names)
    missing = [f for f, c in EPISODE_COLUMNS.items() if c not in present]
    # the dataset it came from is authoritative for every per-episode field it has
    ref_rows = _match_reference(root, ref_root, features) if ref_root is not None else {}
    refill = list(EPISODE_COLUMNS) if ref_rows else missing
    values: dict[int, dict[str, Any]] = {}
    conflicts = []
    for r in rows:
        e = int(r["episode_index"])
        if e not in frame_ids:
            raise MigaFormatError(f"--root {root}: episode {e} has no frames in data/")
        v: dict[str, Any] = {}
        for f, c in EPISODE_COLUMNS.items():
            if e in ref_rows:
                v[f] = ref_rows[e].get(c)
            elif f not in missing:
                v[f] = r.get(c)
        for level in GRIPPER_LEVELS:
            if level in missing and e not in ref_rows:
                v[level] = frame_ids[e][level]
            elif v.get(level) != frame_ids[e][level]:
                conflicts.append((e, level, v.get(level), frame_ids[e][level]))
        if "gripper_description" in missing and e not in ref_rows:
            inst = frame_ids[e]["instance"]
            v["gripper_description"] = (
                (known.gripper_instances.get(inst, {}).get("description") if known else None)
                or (
                    taxonomy.gripper_instances[inst].description
                    if inst in taxonomy.gripper_instances
                    else None
                )
                or inst.replace("_", " ")
            )
        values[e] = v
    if conflicts:
        e, level, said, frames = conflicts[0]
        raise MigaFormatError(
            f"--root {root}: episode {e}'s {EPISODE_COLUMNS[level]} says {said!r} but its frames say {frames!r} "
            f"({len(conflicts)} such conflict(s)); run miga-validate, and fix the frames or the column"
        )
    writable = [f for f in refill if all(f in values[e] and values[e][f] is not None for e in values)]
    if ref_rows:  # only what differs is news
        writable = [
            f
            for f in writable
            if f in missing
            or any(
                values[e][f] != r.get(EPISODE_COLUMNS[f])
                for e, r in ((int(r["episode_index"]), r) for r in rows)
            )
        ]
    lost = [f for f in missing if f not in writable]
    for f in writable:
        if ref_rows:
            report.restored.append(f"{EPISODE_COLUMNS[f]} from --reference {ref_root}")
        elif f in GRIPPER_LEVELS:
            report.restored.append(f"{EPISODE_COLUMNS[f]} from the frames' ids (features' vocabulary)")
        elif f in RESTORABLE_FIELDS:
            report.restored.append(f"{EPISODE_COLUMNS[f]} set to the taxonomy's description of each instance")
            report.notes.append(
                "the original gripper descriptions are lost; the taxonomy's stand in for them"
            )
    report.lost = lost

    # --- meta/miga.json ----------------------------------------------------------------------------
    new = MigaInfo.for_vocabulary(vocab, subs, taxonomy, known=known)
    new.cameras, new.depth_cameras, new.state_layout, new.action_layout = layout_from_features(features)
    if known is not None:
        new.provenance = dict(known.provenance or (ref_known.provenance if ref_known else {}))
        new.environment_state_dims = dict(
            known.environment_state_dims or (ref_known.environment_state_dims if ref_known else {})
        )
    if known is not None and ENV_STATE_KEY in features and not new.environment_state_dims:
        report.notes.append(
            f"{MIGA_INFO_PATH} environment_state_dims (valid length of {ENV_STATE_KEY} per task) "
            "are not restored: no copy survives (--reference restores them)"
        )
    elif known is None and ENV_STATE_KEY in features:
        report.notes.append(
            f"{MIGA_INFO_PATH} environment_state_dims (valid length of {ENV_STATE_KEY} per task) and provenance "
            "are not restored: no copy survives (--reference restores them)"
        )
    elif raw is None:
        report.notes.append(f"{MIGA_INFO_PATH} provenance is not restored: no copy survives")
    stale = raw is None or _major(raw) != SUPPORTED_FORMAT_MAJOR
    if not stale:
        stale = new.to_dict() | {"created_by": None, "provenance": None} != dict(raw) | {
            "created_by": None,
            "provenance": None,
        }
    if not stale and not writable and upgrade is None:
        report.lost = lost
        return report
    new.provenance.setdefault("repaired", []).append(
        {
            "restored": list(report.restored),
            "lost": [EPISODE_COLUMNS[f] for f in lost],
            "upgraded_from": raw.get("format_version") if upgrade is not None and raw else None,
        }
    )
    report.restored.insert(0, f"{MIGA_INFO_PATH} from the features and the taxonomy")

    # --- stage, then swap --------------------------------------------------------------------------
    staging, backup = root / STAGING, root / BACKUP
    names = ("meta", "data") if upgrade is not None else ("meta",)
    try:
        start_staging(staging)
        for name in names:
            shutil.copytree(root / name, staging / name)
        if upgrade is not None:
            vocabularies = {k: ft["names"]["vocabulary"] for k, ft in identity_features(vocab, subs).items()}
            remap_indices(staging, upgrade, vocabularies)
        if writable:
            write_episode_columns(staging, values, fields=writable)
        write_miga_info(staging, new)
        mark_ready(staging)
    except BaseException:
        shutil.rmtree(staging, ignore_errors=True)
        raise
    swap_in(root, staging, backup, names)
    report.changed = True
    return report
