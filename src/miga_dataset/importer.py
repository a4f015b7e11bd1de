"""``miga-import``: the published MiGA layout -> a MiGA dataset.

The published MiGA data follow the LIBERO convention of LeRobot-format datasets (as in
openpi's LIBERO port): per frame ``image`` and ``wrist_image`` (H x W x 3, stored as images in the
parquet files or as videos), ``state`` float32 (8,), ``actions`` float32 (7,), plus an integer
``gripper_id``; the language instruction is the LeRobot task. Both LeRobot layouts are read:

* v3.0: ``data/chunk-*/file-*.parquet``, ``meta/episodes/``, ``meta/tasks.parquet``;
* v2.0 / v2.1: ``data/chunk-*/episode_*.parquet``, ``meta/episodes.jsonl``, ``meta/tasks.jsonl``.

A user-given JSON ``gripper_map`` names each ``gripper_id``:
``{"0": {"platform": "franka_panda", "type": "parallel_jaw", "instance": "franka_hand"}, ...}``, with
an optional ``"description"``: the gripper-specific text stored per episode in
``miga/gripper_description`` (default: the instance's taxonomy description). The LeRobot task
of each episode stays the published instruction.
Everything is checked before any frame is converted (keys, shapes, ids, names), and the output is
written through :class:`~miga_dataset.writer.MigaDatasetWriter`, so an error leaves nothing
behind.
"""

from __future__ import annotations

import io
import json
import logging
import os
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow.compute as pc
import pyarrow.parquet as pq

from miga_dataset.schema import (
    ACTION_DIM,
    STATE_DIM,
    TASK_CATEGORIES,
    UNSEGMENTED,
    MigaFormatError,
)
from miga_taxonomy import Taxonomy, TaxonomyError, default_taxonomy

logger = logging.getLogger(__name__)

PUBLISHED_KEYS = {"image": "front", "wrist_image": "wrist"}
STATE_COL, ACTION_COL, GRIPPER_COL = "state", "actions", "gripper_id"
SUCCESS_COLS = ("is_success", "success")
LAYOUT_HELP = (
    "expected a LeRobot-format dataset (v2.x or v3.0: meta/info.json, data/...parquet) with the "
    "LIBERO-style keys image, wrist_image (H x W x 3), state (8,), actions (7,) and gripper_id (int)"
)


@dataclass
class GripperSpec:
    platform: str
    type: str
    instance: str
    #: the gripper-specific text; None: the taxonomy's description of the instance
    description: str | None = None


def load_gripper_map(
    path_or_dict: str | os.PathLike | dict, taxonomy: Taxonomy | None = None
) -> dict[int, GripperSpec]:
    """Parse and check a gripper map (a JSON file or an already-loaded dict)."""
    taxonomy = taxonomy or default_taxonomy()
    where = "gripper map"
    if isinstance(path_or_dict, dict):
        raw = path_or_dict
    else:
        where = str(path_or_dict)
        p = Path(path_or_dict)
        if p.is_dir():
            raise MigaFormatError(f"--gripper_map {p} is a folder, not a JSON file mapping each gripper_id")
        if not p.is_file():
            raise MigaFormatError(f"--gripper_map {p} does not exist")
        try:
            raw = json.loads(p.read_text())
        except json.JSONDecodeError as err:
            raise MigaFormatError(f"--gripper_map {p} is not valid JSON ({err})") from None
    if not isinstance(raw, dict) or not raw:
        raise MigaFormatError(
            f"{where}: expected a JSON object mapping each gripper_id to "
            '{"platform": ..., "type": ..., "instance": ...}'
        )
    out: dict[int, GripperSpec] = {}
    for key, entry in raw.items():
        try:
            gid = int(key)
        except (TypeError, ValueError):
            raise MigaFormatError(f"{where}: key {key!r} is not an integer gripper_id") from None
        if (
            not isinstance(entry, dict)
            or not {"platform", "type", "instance"} <= set(entry)
            or not set(entry) <= {"platform", "type", "instance", "description"}
        ):
            raise MigaFormatError(
                f"{where}: gripper_id {gid} must map to {{'platform', 'type', 'instance'}} and optionally "
                f"'description', got {entry!r}"
            )
        desc = entry.get("description")
        if desc is not None and (not isinstance(desc, str) or not desc.strip()):
            raise MigaFormatError(
                f"{where}: gripper_id {gid}: description must be a non-empty string, got {desc!r}"
            )
        try:
            taxonomy.platform(entry["platform"])
            taxonomy.gripper_type(entry["type"])
            inst_type = taxonomy.type_of(entry["instance"])
        except TaxonomyError as err:
            raise MigaFormatError(f"{where}: gripper_id {gid}: {err}") from None
        if inst_type != entry["type"]:
            raise MigaFormatError(
                f"{where}: gripper_id {gid}: instance {entry['instance']!r} is of type {inst_type!r}, "
                f"not {entry['type']!r} (instances of {entry['type']!r}: "
                f"{', '.join(taxonomy.instances_of_type(entry['type'])) or 'none'})"
            )
        out[gid] = GripperSpec(entry["platform"], entry["type"], entry["instance"], desc)
    return out


class PublishedDataset:
    """Reader for a LeRobot-format dataset in the published (LIBERO-style) layout."""

    def __init__(self, root: str | os.PathLike) -> None:
        self.root = Path(root)
        info_path = self.root / "meta" / "info.json"
        if self.root.exists() and not self.root.is_dir():
            # a file (e.g. meta/info.json or a parquet file itself): say so, and which folder holds it
            hint = ""
            if self.root.name == "info.json" and self.root.parent.name == "meta":
                hint = f" (this one is the metadata of --src_root={self.root.parent.parent})"
            raise MigaFormatError(
                f"--src_root {self.root} is a file, not a dataset folder; give the folder of the dataset, "
                f"the one holding meta/info.json and data/{hint}"
            )
        if not self.root.is_dir():
            raise MigaFormatError(f"--src_root {self.root} does not exist")
        if not info_path.is_file():
            raise MigaFormatError(f"--src_root {self.root}: meta/info.json not found; {LAYOUT_HELP}")
        self.info = json.loads(info_path.read_text())
        self.version = str(self.info.get("codebase_version", ""))
        if not self.version.startswith(("v2", "v3")):
            raise MigaFormatError(
                f"--src_root {self.root}: codebase_version {self.version!r} is not supported (v2.0, v2.1 or v3.0)"
            )
        self.fps = int(self.info["fps"])
        self.features: dict[str, dict] = self.info.get("features", {})
        self._check_features()
        self.tasks = self._load_tasks()
        self.episodes = self._load_episodes()

    # --- structure ---------------------------------------------------------------------------
    def _check_features(self) -> None:
        f = self.features
        avail = ", ".join(sorted(f))
        for key in (*PUBLISHED_KEYS, STATE_COL, ACTION_COL, GRIPPER_COL):
            if key not in f:
                raise MigaFormatError(
                    f"--src_root {self.root}: missing key {key!r} (keys there: {avail}); {LAYOUT_HELP}"
                )
        for key in PUBLISHED_KEYS:
            ft = f[key]
            shape = list(ft.get("shape", []))
            if ft.get("dtype") not in ("image", "video") or len(shape) != 3 or 3 not in (shape[0], shape[2]):
                raise MigaFormatError(
                    f"--src_root {self.root}: {key!r} must be an RGB image or video (H, W, 3), "
                    f"got {ft.get('dtype')} {tuple(shape)}"
                )
        for key, dim in ((STATE_COL, STATE_DIM), (ACTION_COL, ACTION_DIM)):
            shape = list(f[key].get("shape", []))
            if shape != [dim]:
                raise MigaFormatError(
                    f"--src_root {self.root}: {key!r} has shape {tuple(shape)}, expected ({dim},)"
                )
        g = f[GRIPPER_COL]
        if "int" not in str(g.get("dtype")) or list(g.get("shape", [1])) not in ([1], []):
            raise MigaFormatError(
                f"--src_root {self.root}: 'gripper_id' must be an integer of shape (1,), "
                f"got {g.get('dtype')} {tuple(g.get('shape', []))}"
            )

    def image_size(self) -> tuple[int, int]:
        shape = self.features["image"]["shape"]
        h, w = (shape[0], shape[1]) if shape[2] == 3 else (shape[1], shape[2])
        ws = self.features["wrist_image"]["shape"]
        wh, ww = (ws[0], ws[1]) if ws[2] == 3 else (ws[1], ws[2])
        if (h, w) != (wh, ww):
            raise MigaFormatError(
                f"--src_root {self.root}: image is {h}x{w} but wrist_image is {wh}x{ww}; MiGA cameras share one size"
            )
        return int(h), int(w)

    def _load_tasks(self) -> dict[int, str]:
        if self.version.startswith("v3"):
            import pandas as pd

            df = pd.read_parquet(self.root / "meta" / "tasks.parquet")
            return {int(i): str(t) for t, i in zip(df.index, df["task_index"], strict=True)}
        out = {}
        for line in (self.root / "meta" / "tasks.jsonl").read_text().splitlines():
            if line.strip():
                d = json.loads(line)
                out[int(d["task_index"])] = str(d["task"])
        return out

    def _load_episodes(self) -> list[dict[str, Any]]:
        if self.version.startswith("v3"):
            rows = []
            for p in sorted((self.root / "meta" / "episodes").glob("*/*.parquet")):
                names = [n for n in pq.read_schema(p).names if not n.startswith("stats/")]
                rows += pq.read_table(p, columns=names).to_pylist()
        else:
            rows = [
                json.loads(line)
                for line in (self.root / "meta" / "episodes.jsonl").read_text().splitlines()
                if line.strip()
            ]
        rows.sort(key=lambda r: r["episode_index"])
        if not rows:
            raise MigaFormatError(f"--src_root {self.root}: the dataset has no episodes")
        return rows

    def data_files(self) -> list[Path]:
        files = sorted(self.root.glob("data/*/*.parquet"))
        if not files:
            raise MigaFormatError(f"--src_root {self.root}: no data parquet files under data/; {LAYOUT_HELP}")
        return files

    def gripper_ids(self) -> dict[int, int]:
        """``episode_index -> gripper_id`` (reads two columns only); an id must not change in an episode."""
        out: dict[int, int] = {}
        for path in self.data_files():
            t = pq.read_table(path, columns=["episode_index", GRIPPER_COL])
            ep = t.column("episode_index").to_numpy()
            gid = _flat_ints(t.column(GRIPPER_COL))
            for e in np.unique(ep):
                ids = np.unique(gid[ep == e])
                if len(ids) != 1:
                    raise MigaFormatError(
                        f"--src_root {self.root}: episode {int(e)} has several gripper_id values {ids.tolist()}; "
                        "a MiGA episode uses one gripper"
                    )
                out[int(e)] = int(ids[0])
        return out

    # --- frames ------------------------------------------------------------------------------
    def iter_episodes(self) -> Iterator[tuple[dict[str, Any], Iterator[dict[str, Any]]]]:
        """``(episode row, frames)`` in episode order; frames are dicts with the published keys."""
        by_index = {r["episode_index"]: r for r in self.episodes}
        success_col = next((c for c in SUCCESS_COLS if c in self.features), None)
        for path in self.data_files():
            table = pq.read_table(path)
            ep_col = table.column("episode_index").to_numpy()
            for e in np.unique(ep_col):
                sub = table.filter(pc.equal(table.column("episode_index"), int(e)))
                if "frame_index" in sub.column_names:
                    sub = sub.sort_by("frame_index")
                row = dict(by_index.get(int(e), {"episode_index": int(e)}))
                if success_col:
                    row["_success"] = bool(np.asarray(sub.column(success_col).to_pylist()[-1]).reshape(-1)[0])
                yield row, self._frames(sub, row)

    def _frames(self, table, row: dict[str, Any]) -> Iterator[dict[str, Any]]:
        n = table.num_rows
        state = _flat_floats(table.column(STATE_COL), STATE_DIM)
        actions = _flat_floats(table.column(ACTION_COL), ACTION_DIM)
        tasks = table.column("task_index").to_pylist() if "task_index" in table.column_names else [None] * n
        images: dict[str, Any] = {}
        for key in PUBLISHED_KEYS:
            if self.features[key]["dtype"] == "image":
                images[key] = table.column(key).to_pylist()
            else:
                images[key] = self._decode_video(key, row, n)
        for i in range(n):
            frame = {"state": state[i], "actions": actions[i], "task": self.tasks.get(tasks[i], None)}
            for key in PUBLISHED_KEYS:
                v = images[key][i]
                frame[key] = v if isinstance(v, np.ndarray) else _decode_image(v, self.root)
            yield frame

    def _decode_video(self, key: str, row: dict[str, Any], n: int) -> list[np.ndarray]:
        import av

        if self.version.startswith("v3"):
            rel = self.info["video_path"].format(
                video_key=key,
                chunk_index=row[f"videos/{key}/chunk_index"],
                file_index=row[f"videos/{key}/file_index"],
            )
            start = float(row.get(f"videos/{key}/from_timestamp", 0.0))
        else:
            chunk = row["episode_index"] // int(self.info.get("chunks_size", 1000))
            rel = self.info["video_path"].format(
                video_key=key, episode_chunk=chunk, episode_index=row["episode_index"]
            )
            start = 0.0
        frames: list[np.ndarray] = []
        with av.open(str(self.root / rel)) as container:
            stream = container.streams.video[0]
            container.seek(
                max(int(start / stream.time_base) - 1, 0), backward=True, any_frame=False, stream=stream
            )
            for fr in container.decode(stream):
                if fr.pts is None or float(fr.pts * stream.time_base) < start - 0.5 / self.fps:
                    continue
                frames.append(fr.to_ndarray(format="rgb24"))
                if len(frames) == n:
                    break
        if len(frames) != n:
            raise MigaFormatError(
                f"--src_root {self.root}: {rel} holds {len(frames)} frames of episode "
                f"{row['episode_index']}, expected {n}"
            )
        return frames


def _flat_ints(col) -> np.ndarray:
    vals = col.to_pylist()
    return np.asarray([int(np.asarray(v).reshape(-1)[0]) for v in vals], dtype=np.int64)


def _flat_floats(col, dim: int) -> np.ndarray:
    arr = col.combine_chunks()
    if hasattr(arr, "flatten"):
        return arr.flatten().to_numpy(zero_copy_only=False).astype(np.float32).reshape(len(arr), dim)
    return np.asarray(col.to_pylist(), dtype=np.float32).reshape(-1, dim)


def _decode_image(value: Any, root: Path) -> np.ndarray:
    from PIL import Image

    if isinstance(value, dict):
        data, path = value.get("bytes"), value.get("path")
        img = (
            Image.open(io.BytesIO(data))
            if data
            else Image.open(root / path if not os.path.isabs(path) else path)
        )
    elif isinstance(value, bytes | bytearray):
        img = Image.open(io.BytesIO(value))
    else:
        raise MigaFormatError(f"cannot decode an image cell of type {type(value).__name__}")
    arr = np.asarray(img.convert("RGB"))
    return arr


def import_published(
    src_root: str | os.PathLike,
    gripper_map: str | os.PathLike | dict,
    repo_id: str,
    root: str | os.PathLike,
    *,
    category: str = "other",
    strategy: str = "demonstration",
    taxonomy: Taxonomy | None = None,
    vcodec: str | None = None,
    progress: bool = True,
) -> Path:
    """Convert the published layout at ``src_root`` into a MiGA dataset at ``root``."""
    from tqdm import tqdm

    from miga_dataset.writer import MigaDatasetWriter, ensure_writable_parent, resolve_vcodec

    root = Path(root)
    taxonomy = taxonomy or default_taxonomy()
    if category not in TASK_CATEGORIES:
        raise MigaFormatError(f"--category {category!r} is not one of {', '.join(TASK_CATEGORIES)}")
    if root.exists():
        raise MigaFormatError(f"output folder {root} already exists; choose another --root or remove it")
    resolve_vcodec(vcodec)  # an unknown codec name fails here, before any work
    ensure_writable_parent(root)
    gmap = load_gripper_map(gripper_map, taxonomy)
    src = PublishedDataset(src_root)
    ids = src.gripper_ids()
    unknown = sorted(set(ids.values()) - set(gmap))
    if unknown:
        raise MigaFormatError(
            f"gripper_id(s) {unknown} of {src.root} are not in the gripper map "
            f"(it maps {sorted(gmap)}); add an entry for each"
        )
    size = src.image_size()
    writer = MigaDatasetWriter(
        repo_id,
        root,
        fps=src.fps,
        image_size=size,
        cameras=tuple(PUBLISHED_KEYS.values()),
        depth_cameras=(),
        env_state_dim=None,
        origin="imported",
        taxonomy=taxonomy,
        vcodec=vcodec,
    )
    try:
        bar = tqdm(total=len(ids), desc="import", unit="ep", disable=not progress)
        for row, frames in src.iter_episodes():
            spec = gmap[ids[row["episode_index"]]]
            first = True
            for fr in frames:
                if first:
                    task = fr["task"] or (row.get("tasks") or [""])[0]
                    writer.begin_episode(
                        platform=spec.platform,
                        instance=spec.instance,
                        task=task,
                        task_name=task,
                        category=category,
                        strategy=strategy,
                        gripper_description=spec.description,
                    )
                    first = False
                writer.add_frame(
                    state=fr["state"],
                    action=fr["actions"],
                    substep=UNSEGMENTED,
                    images={cam: fr[key] for key, cam in PUBLISHED_KEYS.items()},
                )
            if not first:
                writer.end_episode(success=row.get("_success", True))
            bar.update(1)
        bar.close()
        return writer.commit(
            provenance={
                "imported_from": {
                    "src_root": str(src.root),
                    "codebase_version": src.version,
                    "gripper_map": {str(k): vars(v) for k, v in gmap.items()},
                }
            }
        )
    except BaseException:
        writer.abort()
        raise
