"""``miga-generate``: experts x tasks x grippers x platforms into a MiGA dataset, resumably.

The plan (tasks x platforms x grippers x episodes) is cut into *parts*, runs of consecutive
episodes of one cell (task, platform, gripper), and the parts into *shards*: contiguous runs of
parts, each one task of a datatrove executor (:mod:`miga_dataset.executors`: local worker
processes, a Slurm job array or a Ray cluster). A shard task writes its episodes as one
independent MiGA dataset in ``<root>.miga-parts/shards/shard-NNNNN`` (staged in ``...tmp`` and
renamed when complete); datatrove records the task as complete in ``<root>.miga-parts/logs``.
A final stage merges the shards in plan order into ``<root>`` through LeRobot's aggregation
(:func:`miga_dataset.aggregate.aggregate_miga`), validates the result and removes the
work folder.

* Interrupted, a re-run with the same flags skips every shard datatrove recorded as complete,
  redoes the others and merges: no episode is lost or duplicated.
* Every flag is checked (:func:`check_plan`) before anything is written: a refused command leaves
  nothing behind that would refuse the corrected one.
* One run at a time per ``root``: the driver holds a lock on ``<root>.miga-parts.lock``
  (:mod:`miga_dataset.runlock`) while it runs; a second run is refused, naming the first.
* ``shard_index`` restricts a run to one shard, written as an independent dataset into
  ``root`` (the manual recipe for schedulers datatrove does not drive); merge such shards with
  ``miga-merge``.
* Seeds derive from (seed, cell, episode number) and the failure demonstrations are drawn over
  the whole plan, and shards are contiguous: the merged dataset does not depend on the number of
  shards, workers or the executor, episode for episode and frame for frame.
"""

from __future__ import annotations

import errno
import hashlib
import json
import logging
import math
import os
import shutil
import time
import zlib
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from miga_dataset.metadata import MigaInfo, read_miga_info
from miga_dataset.schema import MigaFormatError
from miga_dataset.sources import (
    Cell,
    EpisodeSpec,
    SourceLayout,
    episode_seed,
    make_source,
)
from miga_taxonomy import TaxonomyError, default_taxonomy

if TYPE_CHECKING:
    from miga_dataset.executors import ExecutorOptions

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
    #: number of shards (executor tasks); 0: one shard per part
    num_shards: int = 0
    #: run only this shard, as an independent dataset (``None``: every shard, merged)
    shard_index: int | None = None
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


#: image sizes the simulator renders (``miga_envs.MigaEnv``); the synthetic source keeps to them too
IMAGE_SIZES = (16, 2048)


def _is_int(value: object) -> bool:
    return isinstance(value, int | np.integer) and not isinstance(value, bool)


def _is_number(value: object) -> bool:
    return isinstance(value, int | float | np.integer | np.floating) and not isinstance(value, bool)


def failure_modes() -> tuple[str, ...]:
    """The failure modes the miga_envs experts can inject (``--failure_modes``)."""
    try:
        from miga_envs.experts import FAILURE_MODES
    except ImportError as err:  # pragma: no cover - depends on the install
        raise MigaFormatError(f"--source=expert needs the miga_envs package ({err})") from None
    return tuple(FAILURE_MODES)


def check_source_option(name: str, value: Any) -> None:
    """Refuse an unusable value of source option ``name`` (the ``--<name>`` flag), naming the valid ones.

    Each of these used to reach the shard tasks unchecked and fail there (a traceback, and a
    ``plan.json`` left behind that then refused the corrected command) or, worse, be taken silently
    (``--max_steps=0``: no cap; an unknown failure mode: the injected drop instead).
    """
    if name == "image_size":
        lo, hi = IMAGE_SIZES
        if value is not None and not (_is_int(value) and lo <= value <= hi):
            raise MigaFormatError(
                f"--image_size must be a whole number of pixels in [{lo}, {hi}], got {value!r}"
            )
    elif name == "noise":
        if not (_is_number(value) and math.isfinite(value) and value >= 0):
            raise MigaFormatError(
                f"--noise must be a finite number >= 0 (0: the nominal demonstrations, 1: about 3 mm of "
                f"action noise per step), got {value!r}"
            )
    elif name == "max_steps":
        # 0 used to mean "no cap" by accident (a falsy cap fell back to the time limit): refused
        if value is not None and not (_is_int(value) and value >= 1):
            raise MigaFormatError(
                f"--max_steps must be a whole number of control steps >= 1 (leave it out for the task's "
                f"own time limit), got {value!r}"
            )
    elif name == "hide_gripper":
        if not isinstance(value, bool):
            raise MigaFormatError(f"--hide_gripper must be true or false, got {value!r}")
    elif name == "failure_modes":
        valid = failure_modes()
        names = [value] if isinstance(value, str) else list(value or [])
        bad = [m for m in names if m not in valid]
        if bad:
            raise MigaFormatError(
                f"unknown --failure_modes {', '.join(map(repr, bad))}; valid: {', '.join(valid)} "
                f"(none given: failure demonstrations force the gripper open instead)"
            )
    elif name in ("fps", "steps_after_success"):
        least = 1 if name == "fps" else 0
        if not (_is_int(value) and value >= least):
            raise MigaFormatError(f"{name} must be a whole number >= {least}, got {value!r}")
    elif name == "episode_length":
        pair = list(value) if isinstance(value, list | tuple) else []
        if not (len(pair) == 2 and all(map(_is_int, pair)) and 1 <= pair[0] <= pair[1]):
            raise MigaFormatError(
                f"episode_length must be [shortest, longest] with 1 <= shortest <= longest, got {value!r}"
            )


def check_source_options(source: str, options: dict[str, Any]) -> None:
    """Refuse options ``source`` does not take and unusable values, before anything is written."""
    import inspect

    from miga_dataset.sources import SOURCES, check_source

    check_source(source)
    params = inspect.signature(SOURCES[source].__init__).parameters
    valid = [p for p in params if p != "self"]
    for name, value in options.items():
        if name not in valid:
            raise MigaFormatError(f"--source={source} takes no option {name!r}; valid: {', '.join(valid)}")
        check_source_option(name, value)


def check_plan(plan: GenerationPlan) -> None:
    """Flag errors before any heavy work (DESIGN section 9): nothing is written before this passes."""
    if not (_is_int(plan.seed) and plan.seed >= 0):
        raise MigaFormatError(f"--seed must be a whole number >= 0, got {plan.seed!r}")
    if not (_is_int(plan.max_retries) and plan.max_retries >= 0):
        raise MigaFormatError(f"--max_retries must be 0 (no retry) or more, got {plan.max_retries!r}")
    check_source_options(plan.source, plan.source_options or {})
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
    if plan.num_shards < 0:
        raise MigaFormatError(
            f"--num_shards must be 0 (one shard per part) or positive, got {plan.num_shards}"
        )
    if plan.shard_index is not None and not 0 <= plan.shard_index < plan.num_shards:
        raise MigaFormatError(
            f"--shard_index must be in [0, --num_shards) = [0, {plan.num_shards}), got {plan.shard_index}"
            + (" (give --num_shards with --shard_index)" if plan.num_shards == 0 else "")
        )
    from miga_dataset.writer import resolve_vcodec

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


def shard_bounds(num_parts: int, num_shards: int) -> list[tuple[int, int]]:
    """``[start, stop)`` part ranges of each shard: contiguous, sizes differing by at most one."""
    if not 0 < num_shards <= num_parts:
        raise MigaFormatError(
            f"--num_shards={num_shards} needs between 1 and the plan's {num_parts} parts "
            f"(lower --num_shards or --episodes_per_part, or give --num_shards=0 for one shard per part)"
        )
    return [(i * num_parts // num_shards, (i + 1) * num_parts // num_shards) for i in range(num_shards)]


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
    """The work folder of a generation into ``root``: plan, executor logs, shard datasets."""
    return root.parent / f"{root.name}.miga-parts"


def shard_dir(parts_dir: str | os.PathLike, index: int) -> Path:
    return Path(parts_dir) / "shards" / f"shard-{index:05d}"


def logs_dir(parts_dir: str | os.PathLike, stage: str) -> Path:
    """datatrove's logging folder of ``stage`` (``generate``, ``aggregate``): completions, logs, stats."""
    return Path(parts_dir) / "logs" / stage


def _shard_complete(path: Path) -> bool:
    return (path / "meta" / "miga.json").is_file()


def progress_path(parts_dir: str | os.PathLike, index: int) -> Path:
    """Where shard ``index`` reports the episodes it has written so far (``{"done", "planned"}``)."""
    return Path(parts_dir) / "progress" / f"shard-{index:05d}.json"


def write_progress(parts_dir: str | os.PathLike, index: int, done: int, planned: int) -> None:
    """Record that shard ``index`` has written ``done`` of its ``planned`` episodes.

    A file per shard, replaced atomically: the driver (:mod:`miga_dataset.executors`) sums
    them for its progress lines, whichever process or machine runs the shard (on a shared folder).
    """
    from miga_dataset.atomic import atomic_write_text

    path = progress_path(parts_dir, index)
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(path, json.dumps({"done": int(done), "planned": int(planned)}))


def read_progress(parts_dir: str | os.PathLike, index: int) -> int:
    """Episodes shard ``index`` reported as written (0 when it has not reported yet)."""
    try:
        return int(json.loads(progress_path(parts_dir, index).read_text())["done"])
    except (OSError, ValueError, KeyError, TypeError):
        return 0


# --- shard side (an executor task) ---------------------------------------------------------------
#: per-process cache: one episode source (and its simulator) serves every shard a worker runs
_SOURCES: dict[str, Any] = {}


def _source_for(plan: GenerationPlan):
    key = json.dumps([plan.source, plan.source_options], sort_keys=True, default=str)
    if key not in _SOURCES:
        _SOURCES.clear()
        _SOURCES[key] = make_source(plan.source, **plan.source_options)
    return _SOURCES[key]


def plan_layout(source, cells: list[Cell]) -> tuple[SourceLayout, dict[str, int]]:
    """One feature layout for the whole plan (LeRobot's aggregation needs identical features).

    Cameras, image size, fps and the state / action names must agree across tasks (and platforms:
    the joint-position layout names an arm's joints); ``environment_state`` (object poses) has a
    length per task, so it is zero-padded to the longest one and the valid length of each task is
    recorded in ``meta/miga.json`` (``environment_state_dims``).
    """
    per_platform = source.action_layout == "joint_pos"
    probes: dict[str, SourceLayout] = {}
    tasks: dict[str, str] = {}
    for cell in cells:  # the layout depends on the task (its objects), one cell per task is enough
        key = f"{cell.task} on {cell.platform}" if per_platform else cell.task
        if key not in probes:
            probes[key] = source.layout(cell)
            tasks[key] = cell.task
    first_key, first = next(iter(probes.items()))
    for key, lay in probes.items():
        for attr in ("fps", "image_size", "cameras", "depth_cameras", "state_names", "action_names"):
            if getattr(lay, attr) != getattr(first, attr):
                what = "platforms" if attr.endswith("_names") else "tasks"
                raise MigaFormatError(
                    f"{first_key} and {key} differ in {attr} ({getattr(first, attr)} vs "
                    f"{getattr(lay, attr)}); generate them into separate datasets (one dataset has one "
                    f"layout: give fewer {what})"
                )
    dims = {tasks[k]: int(lay.env_state_dim or 0) for k, lay in probes.items()}
    width = max(dims.values()) or None
    return (
        SourceLayout(
            first.fps,
            first.image_size,
            first.cameras,
            first.depth_cameras,
            width,
            first.state_names,
            first.action_names,
        ),
        dims,
    )


def _pad(values, width: int | None):
    if values is None or width is None:
        return values
    v = np.asarray(values, dtype=np.float32).reshape(-1)
    if v.size > width:
        raise MigaFormatError(f"environment_state has {v.size} values, more than the plan's {width}")
    return np.pad(v, (0, width - v.size)) if v.size < width else v


@dataclass
class ShardJob:
    """Everything a shard task needs, computed once by the driver (picklable, no source object)."""

    plan: dict[str, Any]
    parts_dir: str
    parts: list[Part]
    bounds: list[tuple[int, int]]
    layout: SourceLayout
    env_dims: dict[str, int]
    vocabulary: dict[str, list[str]]
    substep_vocabulary: list[str]
    #: failure-demonstration flags of every planned episode: ``{cell key: [bool per episode]}``
    failures: dict[str, list[bool]]

    @property
    def num_shards(self) -> int:
        return len(self.bounds)

    def shard(self, index: int) -> list[Part]:
        start, stop = self.bounds[index]
        return self.parts[start:stop]


def write_shard(job: ShardJob, index: int) -> dict[str, Any]:
    """Write shard ``index`` of ``job`` as one MiGA dataset in ``shards/shard-NNNNN``.

    Idempotent: a shard folder that is already complete (a task killed after writing it but before
    its completion was recorded) is kept as it is; an unfinished ``.tmp`` staging is discarded.
    """
    from miga_dataset.writer import MigaDatasetWriter

    plan = GenerationPlan(**job.plan)
    parts = job.shard(index)
    final = shard_dir(job.parts_dir, index)
    tmp = final.with_name(f"{final.name}.tmp")
    planned = sum(p.stop - p.start for p in parts)
    if _shard_complete(final):
        logger.info("%s is already complete: kept", final)
        write_progress(job.parts_dir, index, planned, planned)
        return {"shard": index, "episodes": 0, "frames": 0, "seconds": 0.0, "cpu_seconds": 0.0}
    write_progress(job.parts_dir, index, 0, planned)  # a redone shard starts again from 0
    shutil.rmtree(final, ignore_errors=True)
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.parent.mkdir(parents=True, exist_ok=True)
    source = _source_for(plan)
    layout = job.layout
    # every shard uses the whole taxonomy's vocabularies: shards have identical features
    info = MigaInfo.for_vocabulary(job.vocabulary, job.substep_vocabulary)
    info.hide_gripper = bool(getattr(source, "hide_gripper", False))  # the blind-gripper mode
    if layout.env_state_dim:
        info.environment_state_dims = dict(job.env_dims)
    delay = float(os.environ.get("MIGA_GENERATE_TEST_DELAY_S") or 0)  # the kill-and-resume test
    t0, c0 = time.time(), time.process_time()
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
        state_names=layout.state_names,
        action_names=layout.action_names,
    )
    frames = episodes = n_fail = 0
    opened: Cell | None = None
    try:
        for part in parts:
            if part.cell != opened:
                source.open(part.cell)
                opened = part.cell
            flags = job.failures[part.cell.key]
            for k in range(part.start, part.stop):
                n = _write_episode(writer, source, plan, part.cell, k, flags[k], layout, delay)
                frames += n[0]
                n_fail += n[1]
                episodes += 1
                write_progress(job.parts_dir, index, episodes, planned)
        writer.commit(provenance={"shard": {"index": index, "parts": [p.id for p in parts]}})
    except BaseException:
        writer.abort()
        raise
    return {
        "shard": index,
        "episodes": episodes,
        "frames": frames,
        "failures": n_fail,
        "seconds": time.time() - t0,
        "cpu_seconds": time.process_time() - c0,
    }


def _write_episode(writer, source, plan: GenerationPlan, cell: Cell, k: int, inject: bool, layout, delay):
    """Episode ``k`` of ``cell`` (retried with derived seeds when it fails unasked): (frames, failed)."""
    for attempt in range(plan.max_retries + 1):
        spec = EpisodeSpec(cell, k, episode_seed(plan.seed, cell, k, attempt), inject, attempt)
        ep = source.episode(spec)
        h = ep.header
        for name, desc in h.substep_descriptions.items():  # an unknown label fails here
            writer.info.add_substep(name, desc)
        writer.begin_episode(
            platform=cell.platform,
            instance=cell.gripper,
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
            if delay:
                time.sleep(delay)
        if not ep.success and not inject and attempt < plan.max_retries:
            writer.abort_episode()  # retry with the next derived seed
            continue
        writer.end_episode(success=ep.success, failure_mode=ep.failure_mode if not ep.success else "")
        return n, int(not ep.success)
    raise AssertionError("unreachable")  # pragma: no cover


def _categories():
    from miga_dataset.schema import TASK_CATEGORIES

    return TASK_CATEGORIES


# --- final stage ----------------------------------------------------------------------------------
def _root_digest(root: Path) -> str | None:
    try:
        return read_miga_info(root).provenance.get("generation", {}).get("digest")
    except MigaFormatError:
        return None


def finish(
    job: ShardJob,
    root: str | os.PathLike,
    ranks: list[int],
    *,
    digest: str,
    keep_parts: bool = False,
    validate: bool = True,
) -> Path:
    """Merge shards ``ranks`` (in this order) into ``root`` and validate it.

    Unless ``keep_parts``, the shards, their results and completion records and the plan file are
    removed afterwards (only the executors' logs are left in the work folder).
    """
    from miga_dataset.aggregate import aggregate_miga
    from miga_dataset.validate import validate_dataset

    root, parts_dir = Path(root), Path(job.parts_dir)
    if root.exists() and any(root.iterdir()):
        if _root_digest(root) != digest:
            raise MigaFormatError(
                f"{root} appeared during generation and is not this plan's; not touching it"
            )
        logger.info("%s is already merged", root)
    else:
        missing = [i for i in ranks if not _shard_complete(shard_dir(parts_dir, i))]
        if missing:
            raise MigaFormatError(
                f"shards {missing[:5]} are missing after generation (logs: {logs_dir(parts_dir, 'generate')}); "
                f"re-run the same command to resume"
            )
        if root.is_dir():
            root.rmdir()  # the merge renames the finished dataset into place
        n_parts = sum(len(job.shard(i)) for i in ranks)
        prov = {"generation": {"digest": digest, "plan": job.plan, "parts": n_parts, "shards": len(ranks)}}
        aggregate_miga(
            [(job.plan["repo_id"], shard_dir(parts_dir, i)) for i in ranks],
            job.plan["repo_id"],
            root,
            provenance=prov,
            record_sources=False,
        )
    if validate:
        problems = validate_dataset(root)
        if problems:
            shown = "; ".join(map(str, problems[:3]))
            raise MigaFormatError(
                f"{root} was merged but does not validate ({len(problems)} problems: {shown}); "
                f"the shards are kept in {parts_dir}"
            )
    if not keep_parts:
        # the data and the completion records go; the executors' logs stay for the driver to remove
        # (a Slurm merge job is still writing its own log there)
        for name in ("shards", "results", "progress", "logs/generate", PLAN_FILE):
            path = parts_dir / name
            if path.is_dir():
                shutil.rmtree(path, ignore_errors=True)
            elif path.exists():
                path.unlink()
    return root


# --- driver ---------------------------------------------------------------------------------------
def generate(
    plan: GenerationPlan,
    root: str | os.PathLike,
    *,
    num_workers: int = 1,
    keep_parts: bool = False,
    mp_start_method: str = "spawn",
    progress: bool = True,
    executor: ExecutorOptions | None = None,
    validate: bool = True,
) -> dict[str, Any]:
    """Run (or resume) a generation plan into ``root`` on ``executor``. Returns a summary.

    ``executor`` defaults to the local one with ``num_workers`` processes (``0`` or ``1``: in this
    process) and ``mp_start_method``. With Slurm the shard tasks and the final merge are submitted
    as jobs and the summary says so (``status: submitted``); the other executors return when
    ``root`` is merged (and, with ``validate``, validated). ``progress``: episode progress on
    stderr while the shards run (episodes written / planned, rate, ETA; see
    :class:`miga_dataset.executors.ProgressMonitor`).

    Every option is checked before anything is written. While another run on the same ``root`` is
    going (its lock, :mod:`miga_dataset.runlock`) this one is refused with a
    :class:`MigaFormatError` that names that run's process.
    """
    from miga_dataset.executors import ExecutorOptions, progress_interval
    from miga_dataset.runlock import generation_lock
    from miga_dataset.writer import ensure_writable_parent

    root = Path(root)
    opts = executor or ExecutorOptions(num_workers=num_workers, mp_start_method=mp_start_method)
    if progress:
        progress_interval()  # a bad MIGA_PROGRESS_INTERVAL_S fails here, before any work
    check_plan(plan)
    opts.check(shard_index=plan.shard_index)
    source = make_source(plan.source, **plan.source_options)
    try:
        cells = resolve_cells(plan, source)
        parts = make_parts(plan, cells)
        plan.num_shards = plan.num_shards or len(parts)
        bounds = shard_bounds(len(parts), plan.num_shards)
        ensure_writable_parent(root)  # the lock file lives beside root
    except BaseException:
        source.close()
        raise
    # From here on this run owns root and its work folder: a second run on the same root is refused
    # before it looks at either (the lock is the kernel's, so a killed run leaves no stale one).
    with generation_lock(root):
        return _generate_locked(
            plan,
            root,
            source,
            cells,
            parts,
            bounds,
            opts,
            keep_parts=keep_parts,
            validate=validate,
            progress=progress,
        )


def _generate_locked(
    plan: GenerationPlan,
    root: Path,
    source,
    cells: list[Cell],
    parts: list[Part],
    bounds: list[tuple[int, int]],
    opts: ExecutorOptions,
    *,
    keep_parts: bool,
    validate: bool,
    progress: bool,
) -> dict[str, Any]:
    """:func:`generate` once the plan is checked and the root's lock is held."""
    from miga_dataset.executors import run_stages

    try:
        for cell_key, reason in plan.skipped.items():
            logger.warning("skipping %s: %s", cell_key, reason)
        digest = plan.digest()
        parts_dir = parts_dir_for(root)

        empty_root = root.is_dir() and not any(root.iterdir())
        if root.exists() and not empty_root:
            if _root_digest(root) != digest:
                raise MigaFormatError(
                    f"{root} already exists and was not generated by this plan; choose another --root, or "
                    f"re-run with the flags that generated it to resume"
                )
            shutil.rmtree(parts_dir, ignore_errors=True)
            logger.info("%s is already complete (plan %s): nothing to do", root, digest)
            return {"root": str(root), "status": "complete", "new_episodes": 0}

        from miga_dataset.writer import clean_stale_staging

        layout, env_dims = plan_layout(source, cells)  # env errors surface here, before any work
    finally:
        source.close()
    opts.prepare()  # e.g. connects to the Ray cluster: an unreachable address fails before any work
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
    clean_stale_staging(root, ("aggregate", "reconcile"))

    flags = failure_flags(plan, cells)
    tax = default_taxonomy()
    job = ShardJob(
        plan=asdict(plan),
        parts_dir=str(parts_dir),
        parts=parts,
        bounds=bounds,
        layout=layout,
        env_dims=env_dims,
        vocabulary=tax.vocabulary(),
        substep_vocabulary=tax.substep_vocabulary(),
        failures={c.key: [flags[(c.key, k)] for k in range(plan.episodes_per_cell)] for c in cells},
    )
    ranks = list(range(plan.num_shards)) if plan.shard_index is None else [plan.shard_index]
    logger.info(
        "plan %s: %d cells, %d parts in %d shards, running %d on %s",
        digest,
        len(cells),
        len(parts),
        plan.num_shards,
        len(ranks),
        opts.executor,
    )
    try:
        summary = run_stages(
            job, root, ranks, opts, digest=digest, keep_parts=keep_parts, validate=validate, progress=progress
        )
    except OSError as err:
        if err.errno in (errno.ENOSPC, errno.EDQUOT) and not err.filename:
            # pyarrow / the encoders name no file: name the folder that filled up, not "the output"
            raise OSError(err.errno, os.strerror(err.errno), str(parts_dir)) from err
        raise
    return {"root": str(root), **summary}
