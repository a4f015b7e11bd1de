"""Running a ``miga-generate`` plan on datatrove executors: local processes, Slurm, Ray.

Two datatrove pipeline steps carry the work:

* :class:`GenerateShards`: task ``rank`` writes shard ``rank`` of the plan as one independent
  MiGA dataset (:func:`miga_dataset.generate.write_shard`). datatrove records each finished
  task in ``<root>.miga-parts/logs/generate/completions``; a re-run skips those tasks.
* :class:`MergeShards`: one task that merges the shards, in plan order, into ``root`` through
  LeRobot's aggregation, validates the result and removes the work folder
  (:func:`miga_dataset.generate.finish`).

:func:`run_stages` builds the executors from :class:`ExecutorOptions`:

* ``local``: :class:`LocalExecutor` (datatrove's local executor), ``num_workers`` tasks at once
  (``0`` / ``1``: one after the other in this process), then the merge in this process. Its
  worker processes die with the driver, ``kill -9`` included (:func:`die_with_driver`).
* ``slurm``: :class:`datatrove.executor.SlurmPipelineExecutor`, a job array of shard tasks and a
  merge job that starts after the whole array succeeded (``afterok``). Submission needs ``sbatch``
  on ``PATH``; the call returns once the jobs are submitted. Their ids are recorded in the work
  folder: while ``squeue`` still lists them, another run on the same root is refused
  (:func:`live_slurm_jobs`).
* ``ray``: :class:`datatrove.executor.RayPipelineExecutor` on the cluster at ``ray_address``
  (``None``: ``RAY_ADDRESS`` or a new local instance), then the merge on the driver. Needs the
  ``ray`` extra (``pip install 'lerobot_policy_gvla[ray]'``).

Every option is checked by :meth:`ExecutorOptions.check` before any work, with an error that
names the flag and what would be valid. An error a task raises that ``miga-generate`` reports in
one line (a full disk, a :class:`MigaFormatError`) reaches the console as that line only, not as
datatrove's logged traceback (:func:`reported_in_one_line`).
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import json
import logging
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from functools import partial
from pathlib import Path
from typing import Any, TextIO

import multiprocess
from datatrove.executor import LocalPipelineExecutor
from datatrove.pipeline.base import PipelineStep
from datatrove.utils.logging import logger as dt_logger
from datatrove.utils.stats import PipelineStats
from multiprocess.managers import SyncManager

from miga_dataset.executor_options import (  # re-exported: the executors' options live there
    EXECUTORS as EXECUTORS,
)
from miga_dataset.executor_options import MANAGED_SBATCH as MANAGED_SBATCH
from miga_dataset.executor_options import START_METHODS as START_METHODS
from miga_dataset.executor_options import ExecutorOptions as ExecutorOptions
from miga_dataset.generate import (
    ShardJob,
    finish,
    logs_dir,
    progress_path,
    read_progress,
    write_shard,
)
from miga_dataset.schema import MigaFormatError

logger = logging.getLogger(__name__)

NO_SPACE = (errno.ENOSPC, errno.EDQUOT)


def task_log_path(parts_dir: str | os.PathLike, stage: str, rank: int) -> Path:
    """The log file datatrove writes for task ``rank`` of ``stage``."""
    return logs_dir(parts_dir, stage) / "logs" / f"task_{rank:05d}.log"


@contextlib.contextmanager
def reported_in_one_line(log_file: Path) -> Iterator[None]:
    """Keep datatrove's traceback of an error that ``miga-generate`` reports in one line off stderr.

    datatrove logs every exception of a task with loguru (a traceback of some 140 lines, local
    variables included) to stderr and the task's log file, then re-raises it; the driver then
    prints its own one line (:func:`miga_dataset.scripts._common.run`) for a
    :class:`MigaFormatError` or an :class:`OSError`. For those, the task's loguru sinks are
    replaced before the exception reaches datatrove: the traceback goes to the task's log file
    only, or nowhere on a full disk (a failed write to the log file would make loguru print its
    own error on stderr instead). datatrove restores its default sink when the task ends.
    """
    try:
        yield
    except (MigaFormatError, OSError) as err:
        from loguru import logger

        logger.remove()
        if not (isinstance(err, OSError) and err.errno in NO_SPACE):
            with contextlib.suppress(OSError):
                logger.add(
                    log_file,
                    level="DEBUG",
                    format="{time:YYYY-MM-DD HH:mm:ss.SSS} | {level: <8} | {name}:{function}:{line} - {message}",
                )
        raise


class GenerateShards(PipelineStep):
    """Task ``rank`` writes shard ``rank`` of the plan (one MiGA dataset)."""

    name = "MiGA shard writer"
    type = "🤖 - GENERATE"

    def __init__(self, job: ShardJob) -> None:
        super().__init__()
        self.job = job

    def run(self, data: Any = None, rank: int = 0, world_size: int = 1) -> None:
        from miga_dataset.scripts._common import quiet_codecs

        if world_size != self.job.num_shards:
            raise MigaFormatError(
                f"the executor runs {world_size} tasks but the plan has {self.job.num_shards} shards"
            )
        quiet_codecs()
        with reported_in_one_line(task_log_path(self.job.parts_dir, "generate", rank)):
            with self.track_time("shard"):
                result = write_shard(self.job, rank)
            self.stat_update("episodes", value=result["episodes"], unit="shard")
            self.stat_update("frames", value=result["frames"], unit="shard")
            path = results_path(self.job.parts_dir, rank)
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(json.dumps(result))


class MergeShards(PipelineStep):
    """One task: merge the shards into ``root``, validate it, remove the work folder."""

    name = "MiGA shard merge"
    type = "🤖 - AGGREGATE"

    def __init__(
        self, job: ShardJob, root: str, ranks: list[int], digest: str, keep_parts: bool, validate: bool
    ) -> None:
        super().__init__()
        self.job, self.root, self.ranks = job, root, list(ranks)
        self.digest, self.keep_parts, self.validate = digest, keep_parts, validate

    def run(self, data: Any = None, rank: int = 0, world_size: int = 1) -> None:
        from miga_dataset.scripts._common import quiet_codecs

        quiet_codecs()
        with (
            reported_in_one_line(task_log_path(self.job.parts_dir, "aggregate", rank)),
            self.track_time("merge"),
        ):
            finish(
                self.job,
                self.root,
                self.ranks,
                digest=self.digest,
                keep_parts=self.keep_parts,
                validate=self.validate,
            )


#: environment variable: seconds between two progress lines when stderr is not a terminal
PROGRESS_INTERVAL_ENV = "MIGA_PROGRESS_INTERVAL_S"
#: default seconds between progress lines in a log file (a terminal gets one line redrawn instead)
DEFAULT_PROGRESS_INTERVAL_S = 30.0
#: seconds between two redraws of the progress line on a terminal, and between two polls
TTY_REFRESH_S = 1.0


def progress_interval() -> float:
    """Seconds between progress lines off a terminal: ``MIGA_PROGRESS_INTERVAL_S`` or the default."""
    raw = os.environ.get(PROGRESS_INTERVAL_ENV)
    if not raw:
        return DEFAULT_PROGRESS_INTERVAL_S
    try:
        value = float(raw)
    except ValueError:
        value = -1.0
    if not value > 0:
        raise MigaFormatError(f"{PROGRESS_INTERVAL_ENV}={raw!r} must be a positive number of seconds")
    return value


def _clock(seconds: float) -> str:
    s = round(seconds)
    return f"{s // 3600}:{s % 3600 // 60:02d}:{s % 60:02d}"


def format_progress(
    done: int, planned: int, elapsed: float, rate: float | None, *, final: bool = False
) -> str:
    """One progress line: ``done`` of ``planned`` episodes after ``elapsed`` seconds.

    ``rate``: episodes per second of this run (``None`` before its first episode); the ETA is
    the remaining episodes at that rate.
    """
    pct = 100.0 * done / planned if planned else 100.0
    line = f"miga-generate: {done}/{planned} episodes ({pct:.0f} %)"
    if final:
        return f"{line} in {_clock(elapsed)}" + (f", {rate:.2f} episodes/s" if rate else "")
    if not rate:
        return f"{line}, {_clock(elapsed)} elapsed, ETA after the first episode"
    eta = max(planned - done, 0) / rate
    return f"{line}, {rate:.2f} episodes/s, {_clock(elapsed)} elapsed, ETA {_clock(eta)}"


class ProgressMonitor(threading.Thread):
    """Episode progress of the shard tasks, from the files the shards write (``write_progress``).

    Polls ``<parts>/progress/shard-*.json`` of the ranks being run every :data:`TTY_REFRESH_S`,
    so it follows worker processes, this process (``--num_workers=0``) and Ray tasks alike (the
    latter where the work folder is shared). On a terminal one line is redrawn in place; otherwise
    (a log file, a pipe) a new line is printed every :func:`progress_interval` seconds, so logs
    stay readable. :meth:`stop` prints the final line.

    The rate counts this run's episodes only (not those kept from an interrupted run) and, once
    a second episode is in, starts at the first one: worker start-up (imports, simulator) does
    not make the ETA of a long run pessimistic.
    """

    def __init__(
        self,
        parts_dir: str | os.PathLike,
        todo: list[int],
        planned: int,
        kept: int,
        stream: TextIO | None = None,
        interval: float | None = None,
    ) -> None:
        super().__init__(name="miga-progress", daemon=True)
        self.parts_dir, self.todo, self.planned, self.kept = parts_dir, list(todo), planned, kept
        self.stream = stream if stream is not None else sys.stderr
        try:
            self.tty = bool(self.stream.isatty())
        except (AttributeError, ValueError):
            self.tty = False
        self.interval = TTY_REFRESH_S if self.tty else (interval or progress_interval())
        self._halt = threading.Event()
        self._t0 = time.monotonic()
        self._first: tuple[float, int] | None = None  # (time, new episodes) when the first was seen
        self._lock = threading.Lock()

    def done(self) -> int:
        """Episodes written so far: kept from earlier runs plus what the shards reported."""
        return self.kept + sum(read_progress(self.parts_dir, i) for i in self.todo)

    def _rate(self, new: int, now: float) -> float | None:
        if new <= 0:
            return None
        if self._first is None:
            self._first = (now, new)
        t1, n1 = self._first
        if new > n1 and now > t1:
            return (new - n1) / (now - t1)
        return new / (now - self._t0) if now > self._t0 else None

    def _emit(self, line: str, *, last: bool = False) -> None:
        with self._lock:
            try:
                if self.tty:
                    # drawn over the current line, the cursor then back at its start: the next
                    # redraw replaces it, and a log line of the executor (datatrove's are longer)
                    # overwrites it instead of being appended to it; a newline only at the end
                    self.stream.write("\x1b[K" + line + ("\n" if last else "\r"))
                else:
                    self.stream.write(line + "\n")
                self.stream.flush()
            except (OSError, ValueError):  # a closed stream must not fail the generation
                pass

    def _line(self, *, final: bool = False, done: int | None = None) -> str:
        now = time.monotonic()
        done = self.done() if done is None else done
        rate = self._rate(done - self.kept, now)
        if final and done > self.kept:  # the whole run's rate, start-up included
            rate = (done - self.kept) / max(now - self._t0, 1e-9)
        return format_progress(done, self.planned, now - self._t0, rate, final=final)

    def run(self) -> None:
        self._emit(self._line())
        last = time.monotonic()
        while not self._halt.wait(min(TTY_REFRESH_S, self.interval)):
            line = self._line()  # every poll: the rate's start is the first episode seen
            if self.tty or time.monotonic() - last >= self.interval - 1e-3:
                self._emit(line)
                last = time.monotonic()

    def stop(self, done: int | None = None) -> None:
        """Stop polling and print the final line (``done``: the exact count, when known)."""
        self._halt.set()
        if self.is_alive():
            self.join()
        self._emit(self._line(final=True, done=done), last=True)


def results_path(parts_dir: str | os.PathLike, rank: int) -> Path:
    """Per-shard counts and timings (episodes, frames, wall and CPU seconds of the task)."""
    return Path(parts_dir) / "results" / f"shard-{rank:05d}.json"


class _WorkerWatch(threading.Thread):
    """Turns a local worker process that died (killed, out of memory, ``os._exit``) into an error.

    datatrove's local executor hands tasks to a ``multiprocess`` pool, which replaces a dead
    worker but never returns its task: the run would wait forever. A replacement worker is the
    sign; the watch then interrupts the driver (SIGINT to its main thread), which stops the pool.
    """

    def __init__(self, workers: int) -> None:
        super().__init__(name="miga-worker-watch", daemon=True)
        self.workers, self.died = workers, False
        self._halt = threading.Event()

    def run(self) -> None:
        import multiprocess

        names: set[str] = set()
        while not self._halt.wait(0.25):
            names |= {p.name for p in multiprocess.active_children() if "PoolWorker" in p.name}
            if len(names) > self.workers:
                self.died = True
                # To the main thread itself: a process-wide kill() may be delivered to another thread,
                # which leaves the main thread asleep in the pool's wait and the run hung.
                signal.pthread_kill(threading.main_thread().ident, signal.SIGINT)
                return

    def stop(self) -> None:
        self._halt.set()


PR_SET_PDEATHSIG = 1  # <linux/prctl.h>


def _gone(pid: int) -> bool:
    """Whether process ``pid`` has ended (a zombie that its parent has not reaped yet included)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    except PermissionError:
        return False
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] in ("Z", "X")
    except (OSError, IndexError):
        return False


def _watch_driver(driver_pid: int) -> None:
    while not _gone(driver_pid):
        time.sleep(0.5)
    os._exit(1)


def die_with_driver(driver_pid: int) -> None:
    """Initialiser of the local executor's processes: end this process when the driver ends.

    A ``kill -9`` of ``miga-generate`` used to leave its pool workers (blocked on the task queue,
    whose write end each of them holds) and datatrove's manager process running with ppid 1,
    holding the executor's log files open and surviving the re-run. On Linux the kernel sends
    SIGKILL to this process when its parent ends (``PR_SET_PDEATHSIG``; with ``forkserver`` the
    parent is the fork server, which ends with the driver); elsewhere a thread polls the driver.
    SIGKILL: the shard being written is a ``.tmp`` staging that the re-run discards anyway.
    """
    armed = False
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            armed = libc.prctl(PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0) == 0
        except (OSError, AttributeError):
            armed = False
    if not armed:
        threading.Thread(
            target=_watch_driver, args=(driver_pid,), name="miga-driver-watch", daemon=True
        ).start()
    if _gone(driver_pid):  # the driver died before the signal was armed: no signal will come
        os._exit(1)


class LocalExecutor(LocalPipelineExecutor):
    """datatrove's local executor whose worker processes and manager process die with the driver.

    The same run as :meth:`LocalPipelineExecutor.run` (a ``multiprocess`` pool of ``workers``
    processes, datatrove's manager for its free-rank queue and completion counter, the merged
    stats), with :func:`die_with_driver` as the initialiser of every process it starts. One worker
    runs the tasks in this process, as datatrove does: nothing there can be orphaned. (``depends``,
    which miga-generate does not use, is left to datatrove's own run.)
    """

    def run(self) -> PipelineStats | None:
        if self.workers == 1 or self.depends:
            return super().run()
        self._launched = True
        local = range(self.local_rank_offset, self.local_rank_offset + self.local_tasks)
        ranks = self.get_incomplete_ranks(local)
        if not ranks:
            dt_logger.info(f"Not doing anything as all {self.local_tasks} tasks have already been completed.")
            return None
        self.save_executor_as_json()
        driver = os.getpid()
        manager = SyncManager(ctx=multiprocess.get_context())  # what multiprocess.Manager() starts
        manager.start(die_with_driver, (driver,))
        try:
            free_ranks = manager.Queue()
            for i in range(self.workers):
                free_ranks.put(i)
            completed, completed_lock = manager.Value("i", self.local_tasks - len(ranks)), manager.Lock()
            task = partial(
                self._launch_run_for_rank,
                ranks_q=free_ranks,
                completed=completed,
                completed_lock=completed_lock,
            )
            ctx = multiprocess.get_context(self.start_method)
            with ctx.Pool(self.workers, initializer=die_with_driver, initargs=(driver,)) as pool:
                stats = sum(pool.imap_unordered(task, ranks), start=PipelineStats())
            with self.logging_dir.open("stats.json", "wt") as f:
                stats.save_to_disk(f)
            dt_logger.success(stats.get_repr(f"All {self.local_tasks} tasks"))
            return stats
        finally:
            manager.shutdown()


def _run_watched(gen, opts: ExecutorOptions, gen_logs: Path) -> None:
    """``gen.run()``; for a local pool, a worker that dies mid-shard becomes a one-line error."""
    workers = getattr(gen, "workers", 1)
    if opts.executor != "local" or workers <= 1 or threading.current_thread() is not threading.main_thread():
        gen.run()
        return
    # The watch's SIGINT must raise KeyboardInterrupt here whatever the process had before: a handler
    # that only sets a flag (LeRobot's ProcessSignalHandler), or SIGINT ignored (a job a non-interactive
    # shell starts with `&` inherits SIG_IGN). Python's default handler, for the run.
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    watch = _WorkerWatch(workers)
    watch.start()
    try:
        gen.run()
    except KeyboardInterrupt:
        if not watch.died:
            raise
        raise MigaFormatError(
            f"a worker process died while writing a shard (killed, or out of memory; logs in {gen_logs}); "
            f"the finished shards are kept: re-run the same command to resume"
        ) from None
    finally:
        watch.stop()
        signal.signal(signal.SIGINT, previous)


# --- stages -------------------------------------------------------------------------------------------
def _generation_executor(job: ShardJob, ranks: list[int], todo: list[int], opts: ExecutorOptions):
    logging_dir = str(logs_dir(job.parts_dir, "generate"))
    step = GenerateShards(job)
    if opts.executor == "local":
        workers = max(1, min(opts.num_workers or 1, len(todo) or 1))
        return LocalExecutor(
            [step],
            tasks=job.num_shards,
            workers=workers,
            logging_dir=logging_dir,
            start_method=opts.mp_start_method,
            local_tasks=len(ranks),
            local_rank_offset=ranks[0],
        )
    if opts.executor == "ray":
        from datatrove.executor import RayPipelineExecutor

        return RayPipelineExecutor(
            [step],
            tasks=job.num_shards,
            workers=opts.max_tasks(),
            logging_dir=logging_dir,
            cpus_per_task=opts.cpus_per_task,
            mem_per_cpu_gb=opts.mem_per_cpu_gb,
        )
    return _slurm_executor(opts, [step], job.num_shards, logging_dir, job.parts_dir, opts.job_name)


def _slurm_executor(
    opts: ExecutorOptions, pipeline, tasks: int, logging_dir: str, parts_dir: str, name: str, **kw
):
    from datatrove.executor import SlurmPipelineExecutor

    env_command = opts.env_command
    if env_command is None and sys.prefix != sys.base_prefix:  # the virtual environment of this run
        env_command = f"source {Path(sys.prefix) / 'bin' / 'activate'}"
    return SlurmPipelineExecutor(
        pipeline,
        tasks=tasks,
        time=opts.time,
        partition=opts.partition,
        cpus_per_task=opts.cpus_per_task,
        mem_per_cpu_gb=opts.mem_per_cpu(),
        workers=kw.pop("workers", opts.max_tasks()),
        job_name=name,
        qos=opts.qos,
        env_command=env_command,
        sbatch_args={k.lstrip("-"): v for k, v in opts.sbatch_args.items()},
        logging_dir=logging_dir,
        slurm_logs_folder=str(Path(parts_dir) / "slurm_logs" / name),
        requeue=True,
        **kw,
    )


#: in the work folder: the Slurm jobs the last submission made (shard array, merge)
SLURM_JOBS_FILE = "slurm_jobs.json"


def live_slurm_jobs(parts_dir: str | os.PathLike) -> list[str]:
    """Those of the Slurm jobs last submitted into ``parts_dir`` that are still queued or running.

    The root's lock (:mod:`miga_dataset.runlock`) covers a driver while it runs; a Slurm
    submission returns at once and its jobs write the shards later, on other machines. A second
    run on the same root meanwhile would submit (or run) the same unfinished shards again, two
    tasks writing one shard's staging folder. ``squeue`` says whether the recorded jobs are still
    there; where it cannot be asked (not a Slurm login node), a warning says so.
    """
    path = Path(parts_dir) / SLURM_JOBS_FILE
    try:
        ids = [str(i) for i in json.loads(path.read_text())["job_ids"] if i]
    except (OSError, ValueError, KeyError, TypeError):
        return []
    if not ids:
        return []
    squeue = shutil.which("squeue")
    if squeue is None:
        logger.warning(
            "cannot tell whether the Slurm jobs %s of %s still run (no squeue here)", ids, parts_dir
        )
        return []
    try:
        out = subprocess.run(
            [squeue, "--noheader", "--format=%F", f"--jobs={','.join(ids)}"],
            capture_output=True,
            text=True,
            timeout=60,
        )
    except (OSError, subprocess.TimeoutExpired) as err:
        logger.warning("cannot tell whether the Slurm jobs %s still run (squeue: %s)", ids, err)
        return []
    if out.returncode != 0:
        if "invalid job id" not in out.stderr.lower():  # that one: Slurm has forgotten them, long done
            logger.warning(
                "cannot tell whether the Slurm jobs %s still run (squeue: %s)", ids, out.stderr.strip()
            )
        return []
    listed = set(out.stdout.split())
    return [i for i in ids if i in listed]


def run_stages(
    job: ShardJob,
    root: str | os.PathLike,
    ranks: list[int],
    opts: ExecutorOptions,
    *,
    digest: str,
    keep_parts: bool = False,
    validate: bool = True,
    progress: bool = True,
) -> dict[str, Any]:
    """Run the shard tasks ``ranks`` of ``job`` on ``opts.executor`` and then the merge.

    Returns the run's summary: ``status`` (``generated``, or ``submitted`` for Slurm), episodes
    written now and kept from earlier runs, and the tasks' wall and CPU seconds.
    ``progress``: episodes written / planned with a rate and an ETA on stderr while the shard
    tasks run (:class:`ProgressMonitor`; not for Slurm, whose jobs run after this call returns).
    """
    live = live_slurm_jobs(job.parts_dir)
    if live:
        ids = ",".join(live)
        raise MigaFormatError(
            f"the Slurm jobs {ids} of an earlier miga-generate into {root} are still queued or running; wait "
            f"for them (squeue --jobs={ids}) or cancel them (scancel {' '.join(live)}), then re-run"
        )
    gen_logs = logs_dir(job.parts_dir, "generate")
    merge_logs = logs_dir(job.parts_dir, "aggregate")
    merge_step = MergeShards(job, str(root), ranks, digest, keep_parts, validate)
    # datatrove's own completion records say which tasks are left
    todo = LocalPipelineExecutor([], tasks=job.num_shards, logging_dir=str(gen_logs)).get_incomplete_ranks(
        ranks
    )
    episodes = {i: sum(p.stop - p.start for p in job.shard(i)) for i in ranks}
    kept = sum(episodes[i] for i in ranks if i not in todo)
    gen = _generation_executor(job, ranks, todo, opts)
    if opts.executor == "slurm":
        merge = _slurm_executor(
            opts,
            [merge_step],
            1,
            str(merge_logs),
            job.parts_dir,
            f"{opts.job_name}-merge",
            workers=-1,
            depends=gen,
            skip_completed=False,
        )
        merge.run()  # submits the shard array first, then the merge with afterok on it
        from miga_dataset.atomic import atomic_write_text

        atomic_write_text(
            Path(job.parts_dir) / SLURM_JOBS_FILE, json.dumps({"job_ids": [gen.job_id, merge.job_id]})
        )
        return {
            "status": "submitted",
            "executor": "slurm",
            "shards": len(ranks),
            "shards_to_run": len(todo),
            "kept_episodes": kept,
            "job_ids": {"generate": gen.job_id, "merge": merge.job_id},
            "launch_script": str(gen_logs / "launch_script.slurm"),
            "logs": str(gen_logs),
        }
    for i in todo:  # what an interrupted run reported is redone from 0: not counted as done
        progress_path(job.parts_dir, i).unlink(missing_ok=True)
    monitor = ProgressMonitor(job.parts_dir, todo, sum(episodes.values()), kept) if progress else None
    t0 = time.time()
    if monitor is not None:
        monitor.start()
    try:
        _run_watched(gen, opts, gen_logs)
    finally:
        if monitor is not None:
            monitor.stop()
    gen_seconds = time.time() - t0
    left = gen.get_incomplete_ranks(ranks)
    if left:
        raise MigaFormatError(
            f"{len(left)} of {len(ranks)} shard tasks did not complete (first: {left[:5]}; logs in {gen_logs}); "
            f"re-run the same command to resume"
        )
    results = [json.loads(results_path(job.parts_dir, i).read_text()) for i in todo]
    if progress:
        print(f"miga-generate: merging {len(ranks)} shards into {root}", file=sys.stderr, flush=True)
    LocalPipelineExecutor(
        [merge_step], tasks=1, workers=1, logging_dir=str(merge_logs), skip_completed=False
    ).run()
    if not keep_parts:  # the merge removed the shards; its own logs go last
        shutil.rmtree(job.parts_dir, ignore_errors=True)
    return {
        "status": "generated",
        "executor": opts.executor,
        "shards": len(ranks),
        "new_episodes": sum(r["episodes"] for r in results),
        "resumed_episodes": kept,
        "new_frames": sum(r["frames"] for r in results),
        "generation_seconds": gen_seconds,
        # CPU seconds of the shard tasks themselves (worker processes, encoder threads included)
        "generation_cpu_seconds": sum(r["cpu_seconds"] for r in results),
        "total_seconds": time.time() - t0,
    }
