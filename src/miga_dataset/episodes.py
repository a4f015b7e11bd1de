"""Low-level parquet access: MiGA columns of LeRobot's episodes table and frame columns.

Per-episode MiGA metadata are extra ``miga/<field>`` columns of ``meta/episodes/*/*.parquet`` (the
table LeRobot itself reads into ``LeRobotDatasetMetadata.episodes``). LeRobot's writer does not take
extra episode columns, so they are attached after ``finalize()`` and before a dataset is committed
(renamed into place); every file is rewritten atomically (temporary file + ``os.replace``).
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq

from miga_dataset.atomic import atomic_output
from miga_dataset.schema import EPISODE_COLUMNS, EPISODE_FIELD_TYPES, MigaFormatError

EPISODES_GLOB = "meta/episodes/*/*.parquet"
DATA_GLOB = "data/*/*.parquet"

_ARROW_TYPES = {str: pa.string(), bool: pa.bool_(), int: pa.int64()}


def read_parquet(path: str | os.PathLike, columns: Sequence[str] | None = None) -> pa.Table:
    """``pyarrow.parquet.read_table``, with an unreadable file named in a :class:`MigaFormatError`."""
    try:
        return pq.read_table(path, columns=None if columns is None else list(columns))
    except (pa.ArrowException, OSError) as err:
        raise MigaFormatError(f"{path}: unreadable parquet file ({' '.join(str(err).split())})") from None


def read_parquet_schema(path: str | os.PathLike) -> pa.Schema:
    """``pyarrow.parquet.read_schema``, with an unreadable file named in a :class:`MigaFormatError`."""
    try:
        return pq.read_schema(path)
    except (pa.ArrowException, OSError) as err:
        raise MigaFormatError(f"{path}: unreadable parquet file ({' '.join(str(err).split())})") from None


def episode_files(root: str | os.PathLike) -> list[Path]:
    return sorted(Path(root).glob(EPISODES_GLOB))


def data_files(root: str | os.PathLike) -> list[Path]:
    return sorted(Path(root).glob(DATA_GLOB))


def atomic_write_table(table: pa.Table, path: Path, *, one_row_group_per_episode: bool = False) -> None:
    """Write ``table`` to ``path`` through a temporary file in the same folder (mode from the umask)."""
    with atomic_output(path, suffix=".parquet.tmp") as tmp:
        if one_row_group_per_episode and "episode_index" in table.column_names and table.num_rows:
            from lerobot.datasets.io_utils import write_table_one_row_group_per_episode

            write_table_one_row_group_per_episode(table, tmp)
        else:
            pq.write_table(table, tmp, compression="snappy")


def _drop_stale_schema_metadata(table: pa.Table) -> pa.Table:
    meta = dict(table.schema.metadata or {})
    for key in (b"pandas", b"huggingface"):
        meta.pop(key, None)
    return table.replace_schema_metadata(meta or None)


def read_episode_table(root: str | os.PathLike, with_stats: bool = False) -> list[dict[str, Any]]:
    """All rows of the episodes table, sorted by ``episode_index``, with MiGA fields by column name.

    Missing MiGA columns read as ``None`` (the validator reports them).
    """
    files = episode_files(root)
    if not files:
        raise MigaFormatError(f"{Path(root) / 'meta/episodes'}: no episodes parquet file")
    rows: list[dict[str, Any]] = []
    for path in files:
        schema = read_parquet_schema(path)
        cols = [
            c
            for c in schema.names
            if c in ("episode_index", "tasks", "length", "dataset_from_index", "dataset_to_index")
            or c.startswith("miga/")
            or c.startswith("videos/")
            or c.startswith("data/")
            or (with_stats and c.startswith("stats/"))
        ]
        table = read_parquet(path, columns=cols)
        for row in table.to_pylist():
            row["_file"] = str(path.relative_to(root))
            rows.append(row)
    rows.sort(key=lambda r: r["episode_index"])
    for row in rows:
        for col in EPISODE_COLUMNS.values():
            row.setdefault(col, None)
    return rows


def write_episode_columns(
    root: str | os.PathLike,
    values: Mapping[int, Mapping[str, Any]],
    fields: Iterable[str] | None = None,
) -> None:
    """Set the MiGA columns of the episodes table: ``values[episode_index][field] = value``.

    Every episode of the dataset must be given every field of ``fields`` (default: all of
    :data:`~miga_dataset.schema.EPISODE_COLUMNS`); other columns are left as they are.
    """
    wanted = list(EPISODE_COLUMNS) if fields is None else list(fields)
    unknown = [f for f in wanted if f not in EPISODE_COLUMNS]
    if unknown:
        raise MigaFormatError(f"unknown episode field(s) {unknown}; valid: {list(EPISODE_COLUMNS)}")
    files = episode_files(root)
    seen: set[int] = set()
    for path in files:
        table = read_parquet(path)
        order = table.column("episode_index").to_pylist()
        missing = [e for e in order if e not in values]
        if missing:
            raise MigaFormatError(f"no MiGA metadata given for episode(s) {missing[:10]} of {path}")
        seen.update(order)
        for field in wanted:
            col = EPISODE_COLUMNS[field]
            typ = EPISODE_FIELD_TYPES[field]
            try:
                data = [typ(values[e][field]) for e in order]
            except KeyError:
                raise MigaFormatError(f"episode metadata is missing field {field!r}") from None
            arr = pa.array(data, type=_ARROW_TYPES[typ])
            if col in table.column_names:
                table = table.set_column(table.column_names.index(col), col, arr)
            else:
                table = table.append_column(col, arr)
        atomic_write_table(_drop_stale_schema_metadata(table), path)
    extra = set(values) - seen
    if extra:
        raise MigaFormatError(f"MiGA metadata given for episode(s) not in the dataset: {sorted(extra)[:10]}")


def read_frame_columns(
    root: str | os.PathLike,
    columns: Sequence[str],
    episodes: Iterable[int] | None = None,
    files: Sequence[Path] | None = None,
) -> dict[str, np.ndarray]:
    """Frame columns (plus ``episode_index`` and ``frame_index``) of the data parquet files."""
    wanted = list(dict.fromkeys(["episode_index", "frame_index", *columns]))
    files = list(files) if files is not None else data_files(root)
    ep_filter = None if episodes is None else pa.array(sorted(set(int(e) for e in episodes)), pa.int64())
    parts: dict[str, list[np.ndarray]] = {c: [] for c in wanted}
    for path in files:
        names = read_parquet_schema(path).names
        missing = [c for c in wanted if c not in names]
        if missing:
            raise MigaFormatError(f"{path}: missing column(s) {missing}")
        table = read_parquet(path, columns=wanted)
        if ep_filter is not None:
            table = table.filter(pc.is_in(table.column("episode_index"), value_set=ep_filter))
        for c in wanted:
            col = table.column(c)
            if pa.types.is_list(col.type) or pa.types.is_fixed_size_list(col.type):
                parts[c].append(np.asarray(col.to_pylist()))
            else:
                parts[c].append(col.to_numpy())
    return {c: (np.concatenate(v) if v else np.zeros(0)) for c, v in parts.items()}


def hf_features_metadata_add(table: pa.Table, new_columns: Mapping[str, str]) -> pa.Table:
    """Add ``Value`` entries for new columns to the HF ``datasets`` features in the schema metadata.

    ``datasets.Dataset.from_parquet`` (used by LeRobot's aggregation for image datasets) takes its
    features from that metadata, so it must describe every column.
    """
    meta = dict(table.schema.metadata or {})
    raw = meta.get(b"huggingface")
    if raw is None:
        return table
    hf = json.loads(raw)
    feats = hf.setdefault("info", {}).setdefault("features", {})
    for col, dtype in new_columns.items():
        feats[col] = {"dtype": dtype, "_type": "Value"}
    meta[b"huggingface"] = json.dumps(hf).encode()
    return table.replace_schema_metadata(meta)
