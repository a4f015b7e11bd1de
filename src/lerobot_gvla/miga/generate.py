"""``miga-generate``: experts x tasks x grippers x platforms into a MiGA dataset, resumably.

Work is cut into *parts*: a part is a run of consecutive episodes of one cell (task, platform,
gripper), written by one worker process as a small, independent MiGA dataset in
``<root>.miga-parts/<part id>`` (written under ``<part id>.tmp`` and renamed when complete). When
every part of the shard exists, the parts are merged in plan order into ``<root>`` through LeRobot's
aggregation (:func:`lerobot_gvla.miga.aggregate.aggregate_miga`) and the parts folder is removed.

* Interrupted, a re-run with the same flags keeps every complete part, discards the unfinished
  ones and writes the rest: no episode is lost once its part is complete, none is duplicated.
* ``num_shards`` / ``shard_index`` select every ``num_shards``-th part, so each shard (a SLURM
  array task, a job of any scheduler) produces an independent dataset; merge the shards with
  ``python -m lerobot_gvla.miga.scripts.merge`` (docs/multi_machine_generation.md).
* Seeds derive from (seed, cell, episode number), so the data do not depend on the number of
  workers, shards or parts.
"""

from __future__ import annotations

import concurrent.futures as cf
import hashlib
import json
import logging
import multiprocessing as mp
import os
import queue as queue_mod
import shutil
import time
import zlib
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from lerobot_gvla.miga.metadata import MigaInfo, read_miga_info
from lerobot_gvla.miga.schema import MigaFormatError
from lerobot_gvla.miga.sources import (
    Cell,
    EpisodeSpec,
    SourceLayout,
    episode_seed,
    make_source,
)
from miga_taxonomy import TaxonomyError, default_taxonomy

logger = logging.getLogger(__name__)

PLAN_FILE = "plan.json"


@dataclass
class GenerationPlan:
    """Everything that determines the episodes of a generated dataset (hashed for resume)."""

    repo_id: str
    tasks: list[str]
    platforms: list[str]
    grippers: list[str]
    episodes_per_cell: int = 10
    failure_rate: float = 0.05
    seed: int = 0
    episodes_per_part: int = 10
    num_shards: int = 1
    shard_index: int = 0
    source: str = "expert"
    source_options: dict[str, Any] = field(default_factory=dict)
    max_retries: int = 2
    #: RGB codec (``h264``, ``libsvtav1``; ``None``: the writer's default, h264)
    vcodec: str | None = "h264"
    #: encode videos while the episodes are played (no image staging); part of the digest since
    #: it changes how the image statistics are computed
    streaming_encoding: bool = True
    #: names of cells that were skipped because the source cannot run them, with the reason
    skipped: dict[str, str] = field(default_factory=dict)

    def digest(self) -> str:
        raw = json.dumps(asdict(self), sort_keys=True, default=str)
        return hashlib.sha256(raw.encode()).hexdigest()[:16]


@dataclass(frozen=True)
class Part:
    number: int  # position in the whole plan (all shards)
    cell: Cell
    start: int
    stop: int

    @property
    def id(self) -> str:
        return f"part-{self.number:06d}"


def check_plan(plan: GenerationPlan) -> None:
    """Flag errors before any heavy work (DESIGN section 9)."""
    tax = default_taxonomy()
    for kind, names, lookup in (
        ("platform", plan.platforms, tax.platform),
        ("gripper instance", plan.grippers, tax.instance),
    ):
        if not names:
            raise MigaFormatError(f"no {kind} given")
        for n in names:
            try:
                lookup(n)
            except TaxonomyError as err:
                raise MigaFormatError(str(err)) from None
    if not plan.tasks:
        raise MigaFormatError("no task given (--tasks)")
    if plan.episodes_per_cell <= 0:
        raise MigaFormatError(f"--episodes_per_cell must be positive, got {plan.episodes_per_cell}")
    if plan.episodes_per_part <= 0:
        raise MigaFormatError(f"--episodes_per_part must be positive, got {plan.episodes_per_part}")
    if not 0.0 <= plan.failure_rate < 1.0:
        raise MigaFormatError(f"--failure_rate must be in [0, 1), got {plan.failure_rate}")
    if plan.num_shards <= 0 or not 0 <= plan.shard_index < plan.num_shards:
        raise MigaFormatError(
            f"--shard_index must be in [0, --num_shards) = [0, {plan.num_shards}), got {plan.shard_index}"
        )
    from lerobot_gvla.miga.writer import resolve_vcodec

    opts = plan.source_options or {}
    rendered = opts.get("render", True) and opts.get("image_size") is not None
    resolve_vcodec(plan.vcodec, opts.get("image_size") if rendered else None)  # unknown codecs fail here


def resolve_cells(plan: GenerationPlan, source) -> list[Cell]:
    plan.tasks = source.expand_tasks(list(plan.tasks))
    cells, skipped = [], {}
    for task in plan.tasks:
        for platform in plan.platforms:
            for gripper in plan.grippers:
                cell = Cell(task, platform, gripper)
                reason = source.supports(cell)
                if reason is None:
                    cells.append(cell)
                else:
                    skipped[cell.key] = reason
    unknown_tasks = [k for k, r in skipped.items() if r.startswith("unknown")]
    if unknown_tasks:
        raise MigaFormatError(skipped[unknown_tasks[0]])
    if not cells:
        raise MigaFormatError(
            "no (task, platform, gripper) combination can be generated: " + "; ".join(skipped.values())
        )
    plan.skipped = skipped
    return cells


def make_parts(plan: GenerationPlan, cells: list[Cell]) -> list[Part]:
    parts, n = [], 0
    for cell in cells:
        for start in range(0, plan.episodes_per_cell, plan.episodes_per_part):
            parts.append(Part(n, cell, start, min(start + plan.episodes_per_part, plan.episodes_per_cell)))
            n += 1
    return parts


def shard_parts(plan: GenerationPlan, parts: list[Part]) -> list[Part]:
    return [p for p in parts if p.number % plan.num_shards == plan.shard_index]


def _rank(*parts: object) -> int:
    return zlib.crc32(":".join(map(str, parts)).encode())


def failure_flags(plan: GenerationPlan, cells: list[Cell]) -> dict[tuple[str, int], bool]:
    """Which episodes are drawn as failure demonstrations.

    Exactly ``round(total * failure_rate)`` over the whole plan, spread evenly over the cells
    (each gets ``floor`` or ``ceil`` of ``episodes_per_cell * failure_rate``), the cells and the
    episodes inside a cell picked by a hash of the seed: deterministic, independent of sharding,
    and free of the aliasing an evenly spaced draw has with the cell structure.
    """
    n, r = plan.episodes_per_cell, plan.failure_rate
    total = int(len(cells) * n * r + 0.5)
    base = min(int(n * r), n)
    extra = max(total - base * len(cells), 0)
    lucky = set(sorted((c.key for c in cells), key=lambda k: _rank(plan.seed, k))[:extra])
    flags: dict[tuple[str, int], bool] = {}
    for cell in cells:
        count = min(base + (cell.key in lucky), n)
        chosen = set(sorted(range(n), key=lambda k: _rank(plan.seed, cell.key, k))[:count])
        for k in range(n):
            flags[(cell.key, k)] = k in chosen
    return flags


def parts_dir_for(root: Path) -> Path:
    return root.parent / f"{root.name}.miga-parts"


# --- worker side ----------------------------------------------------------------------------------
_WORKER: dict[str, Any] = {}


def _init_worker(progress_queue, plan_dict: dict[str, Any], quiet: bool = False) -> None:
    if quiet:
        from lerobot_gvla.miga.scripts._common import quiet_codecs

        quiet_codecs()
    _WORKER["queue"] = progress_queue
    _WORKER["plan"] = GenerationPlan(**plan_dict)
    _WORKER["source"] = None
    if os.environ.get("MIGA_GENERATE_TEST_DELAY_S"):  # used by the kill-and-resume test
        _WORKER["delay"] = float(os.environ["MIGA_GENERATE_TEST_DELAY_S"])


def _report(kind: str, value: int = 1) -> None:
    q = _WORKER.get("queue")
    if q is not None:
        q.put((kind, value))


def plan_layout(source, cells: list[Cell]) -> tuple[SourceLayout, dict[str, int]]:
    """One feature layout for the whole plan (LeRobot's aggregation needs identical features).

    Cameras, image size and fps must agree across tasks; ``environment_state`` (object poses) has a
    length per task, so it is zero-padded to the longest one and the valid length of each task is
    recorded in ``meta/miga.json`` (``environment_state_dims``).
    """
    per_task: dict[str, SourceLayout] = {}
    for cell in cells:  # the layout depends on the task (its objects), one cell per task is enough
        if cell.task not in per_task:
            per_task[cell.task] = source.layout(cell)
    first_task, first = next(iter(per_task.items()))
    for task, lay in per_task.items():
        for attr in ("fps", "image_size", "cameras", "depth_cameras"):
            if getattr(lay, attr) != getattr(first, attr):
                raise MigaFormatError(
                    f"tasks {first_task} and {task} differ in {attr} ({getattr(first, attr)} vs "
                    f"{getattr(lay, attr)}); generate them into separate datasets"
                )
    dims = {t: int(lay.env_state_dim or 0) for t, lay in per_task.items()}
    width = max(dims.values()) or None
    return SourceLayout(first.fps, first.image_size, first.cameras, first.depth_cameras, width), dims


def _pad(values, width: int | None):
    if values is None or width is None:
        return values
    v = np.asarray(values, dtype=np.float32).reshape(-1)
    if v.size > width:
        raise MigaFormatError(f"environment_state has {v.size} values, more than the plan's {width}")
    return np.pad(v, (0, width - v.size)) if v.size < width else v


def run_part(
    part: Part,
    parts_dir: str,
    failures: dict[int, bool],
    vocabulary: dict[str, list[str]],
    layout: SourceLayout,
    env_dims: dict[str, int],
    substep_vocabulary: list[str] | None = None,
) -> dict:
    """Write one part as an independent MiGA dataset (in a worker process or inline)."""
    from lerobot_gvla.miga.writer import MigaDatasetWriter

    plan: GenerationPlan = _WORKER["plan"]
    if _WORKER.get("source") is None:
        _WORKER["source"] = make_source(plan.source, **plan.source_options)
    source = _WORKER["source"]
    final = Path(parts_dir) / part.id
    tmp = Path(parts_dir) / f"{part.id}.tmp"
    shutil.rmtree(tmp, ignore_errors=True)
    # every part uses the whole taxonomy's vocabularies: parts (and shards) have identical features
    info = MigaInfo.for_vocabulary(vocabulary, substep_vocabulary)
    if layout.env_state_dim:
        info.environment_state_dims = dict(env_dims)
    writer = MigaDatasetWriter(
        plan.repo_id,
        final,
        fps=layout.fps,
        image_size=layout.image_size,
        cameras=layout.cameras,
        depth_cameras=layout.depth_cameras,
        env_state_dim=layout.env_state_dim,
        info=info,
        origin="generated",
        vcodec=plan.vcodec,
        streaming_encoding=plan.streaming_encoding,
        encoder_threads=1,
        staging=tmp,
    )
    t0, frames, n_fail = time.time(), 0, 0
    try:
        source.open(part.cell)
        for k in range(part.start, part.stop):
            inject = failures[k]
            for attempt in range(plan.max_retries + 1):
                spec = EpisodeSpec(
                    part.cell, k, episode_seed(plan.seed, part.cell, k, attempt), inject, attempt
                )
                ep = source.episode(spec)
                h = ep.header
                for name, desc in h.substep_descriptions.items():  # an unknown label fails here
                    writer.info.add_substep(name, desc)
                writer.begin_episode(
                    platform=part.cell.platform,
                    instance=part.cell.gripper,
                    task=h.instruction,
                    task_name=h.task_name,
                    category=h.category if h.category in _categories() else "other",
                    strategy=h.strategy,
                    seed=spec.seed,
                    gripper_description=h.gripper_description,
                )
                n = 0
                for fr in ep.frames():
                    writer.add_frame(
                        state=fr.state,
                        action=fr.action,
                        substep=fr.substep,
                        images=fr.images,
                        depth=fr.depth,
                        environment_state=_pad(fr.environment_state, layout.env_state_dim),
                    )
                    n += 1
                    if _WORKER.get("delay"):
                        time.sleep(_WORKER["delay"])
                unintended = not ep.success and not inject
                if unintended and attempt < plan.max_retries:
                    writer.abort_episode()  # retry with the next derived seed
                    continue
                writer.end_episode(success=ep.success, failure_mode=ep.failure_mode if not ep.success else "")
                frames += n
                n_fail += int(not ep.success)
                _report("episode")
                break
        writer.commit(provenance={"part": asdict(part) | {"cell": asdict(part.cell)}})
    except BaseException:
        writer.abort()
        raise
    return {
        "part": part.id,
        "episodes": part.stop - part.start,
        "frames": frames,
        "failures": n_fail,
        "seconds": time.time() - t0,
    }


def _categories():
    from lerobot_gvla.miga.schema import TASK_CATEGORIES

    return TASK_CATEGORIES


# --- driver ------------------------------------------------------------------------------------
def _completed_parts(parts_dir: Path) -> set[str]:
    done = set()
    if parts_dir.is_dir():
        for p in parts_dir.iterdir():
            complete = (p / "meta" / "miga.json").is_file()
            if p.is_dir() and p.name.startswith("part-") and not p.name.endswith(".tmp") and complete:
                done.add(p.name)
    return done


def _clean_stale(root: Path, parts_dir: Path) -> None:
    from lerobot_gvla.miga.writer import clean_stale_staging

    clean_stale_staging(root, ("aggregate", "reconcile"))
    if parts_dir.is_dir():
        for p in parts_dir.glob("*.tmp"):
            shutil.rmtree(p, ignore_errors=True)


def generate(
    plan: GenerationPlan,
    root: str | os.PathLike,
    *,
    num_workers: int = 1,
    keep_parts: bool = False,
    mp_start_method: str = "spawn",
    progress: bool = True,
) -> dict[str, Any]:
    """Run (or resume) a generation plan into ``root``. Returns a summary."""
    from tqdm import tqdm

    root = Path(root)
    check_plan(plan)
    source = make_source(plan.source, **plan.source_options)
    cells = resolve_cells(plan, source)
    parts = make_parts(plan, cells)
    mine = shard_parts(plan, parts)
    if not mine:
        raise MigaFormatError(
            f"shard {plan.shard_index} of {plan.num_shards} has no work: the plan has only {len(parts)} "
            f"parts (lower --num_shards or --episodes_per_part)"
        )
    for cell_key, reason in plan.skipped.items():
        logger.warning("skipping %s: %s", cell_key, reason)
    digest = plan.digest()
    parts_dir = parts_dir_for(root)

    empty_root = root.is_dir() and not any(root.iterdir())
    if root.exists() and not empty_root:
        try:
            done_digest = read_miga_info(root).provenance.get("generation", {}).get("digest")
        except MigaFormatError:
            done_digest = None
        if done_digest != digest:
            raise MigaFormatError(
                f"{root} already exists and was not generated by this plan; choose another --root, or "
                f"re-run with the flags that generated it to resume"
            )
        shutil.rmtree(parts_dir, ignore_errors=True)
        logger.info("%s is already complete (plan %s): nothing to do", root, digest)
        return {"root": str(root), "status": "complete", "new_episodes": 0}

    from lerobot_gvla.miga.writer import ensure_writable_parent

    ensure_writable_parent(root)
    try:
        layout, env_dims = plan_layout(source, cells)  # env errors surface here, before any work
    finally:
        source.close()
    parts_dir.mkdir(parents=True, exist_ok=True)
    plan_path = parts_dir / PLAN_FILE
    if plan_path.exists():
        old = json.loads(plan_path.read_text())
        if old.get("digest") != digest:
            changed = sorted(k for k, v in asdict(plan).items() if old.get("plan", {}).get(k) != v)
            raise MigaFormatError(
                f"{parts_dir} holds the parts of another generation plan (changed: {', '.join(changed)}); "
                f"re-run with the original flags to resume, or delete {parts_dir} to start over"
            )
    else:
        plan_path.write_text(json.dumps({"digest": digest, "plan": asdict(plan)}, indent=2, default=str))
    _clean_stale(root, parts_dir)

    done = _completed_parts(parts_dir)
    todo = [p for p in mine if p.id not in done]
    flags = failure_flags(plan, cells)
    tax = default_taxonomy()
    vocabulary, substep_vocabulary = tax.vocabulary(), tax.substep_vocabulary()
    total_eps = sum(p.stop - p.start for p in mine)
    resumed_eps = total_eps - sum(p.stop - p.start for p in todo)
    logger.info(
        "plan %s: %d cells, %d parts in shard %d/%d, %d already complete",
        digest,
        len(cells),
        len(mine),
        plan.shard_index,
        plan.num_shards,
        len(mine) - len(todo),
    )
    t0, c0 = time.time(), time.process_time()
    results: list[dict] = []
    bar = tqdm(total=total_eps, initial=resumed_eps, desc="episodes", unit="ep", disable=not progress)
    args = [
        (
            p,
            str(parts_dir),
            {k: flags[(p.cell.key, k)] for k in range(p.start, p.stop)},
            vocabulary,
            layout,
            env_dims,
            substep_vocabulary,
        )
        for p in todo
    ]
    try:
        if num_workers <= 0:
            q: queue_mod.Queue = queue_mod.Queue()
            _init_worker(q, asdict(plan))
            for a in args:
                results.append(run_part(*a))
                while not q.empty():
                    q.get()
                    bar.update(1)
        elif args:
            ctx = mp.get_context(mp_start_method)
            q = ctx.Queue()
            with cf.ProcessPoolExecutor(
                max_workers=min(num_workers, len(args)),
                mp_context=ctx,
                initializer=_init_worker,
                initargs=(q, asdict(plan), True),
            ) as pool:
                futures = [pool.submit(run_part, *a) for a in args]
                pending = set(futures)
                try:
                    while pending:
                        finished, pending = cf.wait(pending, timeout=0.2, return_when=cf.FIRST_COMPLETED)
                        while True:
                            try:
                                q.get_nowait()
                                bar.update(1)
                            except queue_mod.Empty:
                                break
                        for f in finished:
                            results.append(f.result())  # re-raises a worker's error
                except BaseException:
                    # an error or Ctrl-C: start nothing new; complete parts stay for the re-run
                    pool.shutdown(wait=False, cancel_futures=True)
                    raise
    finally:
        bar.close()
    gen_seconds, gen_cpu = time.time() - t0, time.process_time() - c0

    from lerobot_gvla.miga.aggregate import aggregate_miga

    done = _completed_parts(parts_dir)
    missing = [p.id for p in mine if p.id not in done]
    if missing:
        raise MigaFormatError(f"parts {missing[:5]} are missing after generation; re-run to resume")
    prov = {
        "generation": {"digest": digest, "plan": asdict(plan), "parts": len(mine)},
    }
    if empty_root and root.is_dir() and not any(root.iterdir()):
        root.rmdir()  # the merge renames the finished dataset into place
    aggregate_miga(
        [(plan.repo_id, parts_dir / p.id) for p in mine],
        plan.repo_id,
        root,
        provenance=prov,
        record_sources=False,
    )
    if not keep_parts:
        shutil.rmtree(parts_dir, ignore_errors=True)
    new_frames = sum(r["frames"] for r in results)
    return {
        "root": str(root),
        "status": "generated",
        "new_episodes": sum(r["episodes"] for r in results),
        "resumed_episodes": resumed_eps,
        "new_frames": new_frames,
        "generation_seconds": gen_seconds,
        # CPU time of this process (all its threads); the workers' own CPU time is not included
        "generation_cpu_seconds": gen_cpu,
        "total_seconds": time.time() - t0,
    }
