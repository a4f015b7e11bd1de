"""One ``miga-generate`` driver at a time per output folder.

A run holds an exclusive ``flock`` on ``<root>.miga-parts.lock`` (beside ``<root>`` and its work
folder ``<root>.miga-parts``) from its first look at ``<root>`` until it returns. A second run on
the same ``--root`` is refused in one line that names the first one's process id and host, before
it reads or writes anything there, so neither can break the other.

flock rather than a PID file: the kernel drops the lock when its holder dies, however it dies
(``kill -9`` included), so a stale lock file never blocks the re-run, and a process id that was
reused by an unrelated process cannot be mistaken for a live run. The file only says who holds the
lock; it is removed when the run ends (a killed run leaves it behind, unlocked and harmless).

File systems that do not implement ``flock`` (some NFS or Lustre mounts) give a warning and the run
goes on unlocked, as before this lock existed.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import json
import logging
import os
import socket
import time
from collections.abc import Iterator
from pathlib import Path

from miga_dataset.schema import MigaFormatError

logger = logging.getLogger(__name__)

LOCK_SUFFIX = ".miga-parts.lock"

#: lock file descriptors this process holds
_HELD: set[int] = set()


def _forget_in_child() -> None:
    # A forked child (datatrove's manager process, fork-started workers) shares the lock with this
    # process: it would keep it held after this process dies, until the child ends too, and a re-run
    # right after a kill -9 would be refused. Closing the child's copy leaves this process's lock
    # as it is (flock is released only when every copy is closed, or by an explicit unlock).
    for fd in list(_HELD):
        with contextlib.suppress(OSError):
            os.close(fd)
    _HELD.clear()


os.register_at_fork(after_in_child=_forget_in_child)


def lock_path_for(root: str | os.PathLike) -> Path:
    """The lock file of a generation into ``root``."""
    root = Path(root)
    return root.parent / f"{root.name}{LOCK_SUFFIX}"


def _holder(fd: int) -> dict:
    """What the holder wrote into the lock file (it writes right after locking: retry briefly)."""
    for _ in range(20):
        try:
            raw = os.pread(fd, 4096, 0)
            info = json.loads(raw.decode())
            if isinstance(info, dict) and "pid" in info:
                return info
        except (OSError, ValueError):
            pass
        time.sleep(0.05)
    return {}


def _acquire(path: Path, root: Path) -> int | None:
    while True:
        # O_CLOEXEC: programs this run executes must not hold the lock (nor forked children:
        # _forget_in_child), or it would outlive this process
        fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            info = _holder(fd)
            os.close(fd)
            who = (
                f"process {info['pid']} on {info.get('host', '?')}, started {info.get('started', '?')}"
                if info
                else "a process that has not said which yet"
            )
            raise MigaFormatError(
                f"another miga-generate ({who}) is generating into {root}; wait for it to finish or "
                f"stop it, then re-run (lock file: {path})"
            ) from None
        except OSError as err:
            os.close(fd)
            if err.errno in (errno.ENOLCK, errno.EOPNOTSUPP, errno.ENOSYS):
                logger.warning(
                    "cannot lock %s (%s): running without the guard against a second miga-generate on %s",
                    path,
                    err.strerror,
                    root,
                )
                return None
            raise
        # The previous holder removes the file when it ends: if it did so between our open and our
        # flock, we hold a lock on a file nobody else can find. Lock the file that is there instead.
        try:
            same = os.stat(path).st_ino == os.fstat(fd).st_ino
        except FileNotFoundError:
            same = False
        if not same:
            os.close(fd)
            continue
        info = {
            "pid": os.getpid(),
            "host": socket.gethostname(),
            "started": time.strftime("%Y-%m-%d %H:%M:%S"),
        }
        with contextlib.suppress(OSError):  # a full disk: the lock holds all the same, unnamed
            os.ftruncate(fd, 0)
            os.pwrite(fd, json.dumps(info).encode(), 0)
        _HELD.add(fd)
        return fd


def _release(path: Path, fd: int | None) -> None:
    if fd is None:
        return
    try:
        # removed while still locked, so no other run can lock this file after we let go of it
        if os.stat(path).st_ino == os.fstat(fd).st_ino:
            path.unlink()
    except OSError:
        pass
    finally:
        _HELD.discard(fd)
        os.close(fd)


@contextlib.contextmanager
def generation_lock(root: str | os.PathLike) -> Iterator[Path]:
    """Hold the lock of ``root`` for the block; :class:`MigaFormatError` when another run holds it.

    The parent folder of ``root`` must exist. Yields the lock file's path.
    """
    root = Path(root)
    path = lock_path_for(root)
    fd = _acquire(path, root)
    try:
        yield path
    finally:
        _release(path, fd)
