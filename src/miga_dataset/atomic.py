"""Atomic file writes whose result follows the process umask, like any file ``open()`` creates.

``tempfile.mkstemp`` creates its file with mode 0600 whatever the umask, and ``os.replace`` keeps
that mode: a dataset or checkpoint written through a temporary file would be unreadable to the
rest of a group that shares the folder. Every atomic write of the project goes through
:func:`atomic_output` (or :func:`atomic_write_text`), which gives the finished file the mode a
plain ``open(path, "w")`` would (``0o666 & ~umask``) before renaming it into place.

:func:`follow_umask` does the same for files that third-party code wrote through a temporary file
(LeRobot's video concatenation and safetensors' own atomic save both leave 0600 files).
"""

from __future__ import annotations

import contextlib
import os
import stat
import tempfile
import threading
from collections.abc import Iterable, Iterator
from pathlib import Path

_UMASK_LOCK = threading.Lock()


def current_umask() -> int:
    """The process umask, read without changing it where the platform allows."""
    # /proc/self/status has the umask since Linux 4.7; reading it leaves the umask alone, whereas
    # the portable way (set a value, then restore) briefly changes it for every thread
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    with _UMASK_LOCK:
        mask = os.umask(0o022)
        os.umask(mask)
    return mask


def default_file_mode() -> int:
    """The permission bits a new regular file gets from ``open()``: ``0o666 & ~umask``."""
    return 0o666 & ~current_umask()


def follow_umask(paths: Iterable[str | os.PathLike]) -> int:
    """Give each regular file in ``paths`` the mode :func:`default_file_mode` says.

    Symbolic links and missing paths are skipped. Returns the number of files whose mode changed.
    """
    mode = default_file_mode()
    changed = 0
    for p in paths:
        try:
            st = os.lstat(p)
        except FileNotFoundError:
            continue
        if not stat.S_ISREG(st.st_mode) or (st.st_mode & 0o7777) == mode:
            continue
        os.chmod(p, mode)
        changed += 1
    return changed


def follow_umask_tree(root: str | os.PathLike) -> int:
    """:func:`follow_umask` over every file under ``root``.

    Symbolic links to folders are not followed: files of another dataset linked in (a staged
    source's videos) are never touched.
    """
    return follow_umask(
        os.path.join(folder, name) for folder, _, names in os.walk(root, followlinks=False) for name in names
    )


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike, *, suffix: str = ".tmp") -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success it becomes ``path`` atomically.

    The caller writes the temporary file (by name: pyarrow, json, ...). When the block ends without
    an error the file gets the umask's mode and replaces ``path`` (``os.replace``: readers see
    the old or the new file, never a partial one); on an error it is removed and ``path`` is left
    as it was.
    """
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=suffix)
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, default_file_mode())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` to ``path`` atomically (see :func:`atomic_output`); returns ``path``."""
    with atomic_output(path) as tmp:
        tmp.write_text(text)
    return Path(path)
