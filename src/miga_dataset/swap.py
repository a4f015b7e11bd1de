"""Atomic in-place updates of a dataset folder: stage, mark READY, swap with renames, recover.

An in-place tool (``miga-tag``, ``miga-repair``) builds the new ``meta/`` (and ``data/``) in a
hidden staging folder inside the dataset, writes a ``READY`` marker once the staging folder is
complete, then swaps each folder in with two renames (the old one is parked in a backup folder)
and removes both helpers. A process killed at any point leaves one of these states, and
:func:`recover` brings each back to a whole dataset:

* staging without ``READY``: the swap never started; the staging folder is removed (*rolled back*,
  the dataset is exactly as it was);
* ``READY`` present: every folder still in staging is swapped in, the old ones parked and then
  removed (*completed*, the dataset is exactly as the tool would have left it);
* only a backup folder (killed while cleaning up): the swap was complete; the backup is removed.

Both helper folders carry an ``OWNER`` file (process id and host): recovery never touches the
folders of a process that is still running on this host, and refuses to guess about another host.
Every tool that opens a dataset folder runs :func:`recover_all` first.
"""

from __future__ import annotations

import json
import logging
import os
import shutil
import socket
from collections.abc import Iterator
from pathlib import Path

from miga_dataset.schema import MigaFormatError

logger = logging.getLogger(__name__)

READY = "READY"
OWNER = "OWNER"
SWAPPED = ("meta", "data")
#: (staging, backup, tool) of every in-place tool; :func:`recover_all` checks each
IN_PLACE_UPDATES = (
    (".miga-tag-staging", ".miga-tag-backup", "miga-tag"),
    (".miga-repair-staging", ".miga-repair-backup", "miga-repair"),
)


def pid_alive(pid: int) -> bool:
    """Whether a process with this id runs on this host."""
    if pid <= 0:
        return False
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # it exists, owned by someone else
        return True
    return True


def write_owner(folder: Path) -> None:
    """Record this process as the owner of a helper folder (see :func:`owner_running`)."""
    (folder / OWNER).write_text(json.dumps({"pid": os.getpid(), "host": socket.gethostname()}))


def owner_running(folder: Path) -> str | None:
    """A description of the live process that owns ``folder`` (``None``: no owner, or a dead one).

    A folder without a readable ``OWNER`` file belongs to a process killed before writing it.
    """
    try:
        owner = json.loads((folder / OWNER).read_text())
        pid, host = int(owner["pid"]), str(owner["host"])
    except (OSError, ValueError, KeyError, TypeError):
        return None
    if host != socket.gethostname():
        return f"process {pid} on host {host}"
    return f"process {pid}" if pid != os.getpid() and pid_alive(pid) else None


def start_staging(staging: Path) -> None:
    """A fresh, empty staging folder owned by this process."""
    shutil.rmtree(staging, ignore_errors=True)
    staging.mkdir()
    write_owner(staging)


def mark_ready(staging: Path) -> None:
    """Mark ``staging`` complete: from now on a recovery completes the swap instead of undoing it."""
    (staging / READY).write_text("complete\n")


def swap_steps(root: Path, staging: Path, backup: Path, names: tuple[str, ...] = SWAPPED) -> Iterator[str]:
    """The swap of a READY ``staging`` into ``root``, one file-system step per item.

    Yields the name of each step once it is done: ``backup ready``, ``parked <name>`` and
    ``swapped <name>`` for each name, then ``staging removed``; the backup is removed last.
    Stopping the iteration between two steps leaves the state a kill would leave there.
    """
    shutil.rmtree(backup, ignore_errors=True)
    backup.mkdir()
    write_owner(backup)
    yield "backup ready"
    for name in names:
        os.rename(root / name, backup / name)
        yield f"parked {name}"
        os.rename(staging / name, root / name)
        yield f"swapped {name}"
    shutil.rmtree(staging, ignore_errors=True)
    yield "staging removed"
    shutil.rmtree(backup, ignore_errors=True)


def _roll_back(root: Path, staging: Path, backup: Path, names: tuple[str, ...]) -> None:
    for name in names:
        if (backup / name).exists():
            if (root / name).exists():
                shutil.rmtree(root / name)
            os.rename(backup / name, root / name)
    shutil.rmtree(staging, ignore_errors=True)
    shutil.rmtree(backup, ignore_errors=True)


def swap_in(root: Path, staging: Path, backup: Path, names: tuple[str, ...] = SWAPPED) -> None:
    """Replace ``root/<name>`` by ``staging/<name>`` for each name, rolling back on an error.

    ``staging`` must carry the READY marker (:func:`mark_ready`): :func:`recover` then finishes a
    swap that a kill interrupted.
    """
    steps = swap_steps(root, staging, backup, names)
    try:
        for step in steps:
            if step == "staging removed":
                break
    except BaseException:
        _roll_back(root, staging, backup, names)
        raise
    for _ in steps:  # cleanup; the swap itself is complete
        pass


def recover(
    root: str | os.PathLike,
    staging_name: str = ".miga-tag-staging",
    backup_name: str = ".miga-tag-backup",
    tool: str = "miga-tag",
) -> str | None:
    """Finish or undo an update of ``root`` interrupted by a kill; returns what was done (or ``None``).

    Raises :class:`MigaFormatError` if the update belongs to a process that is still running.
    """
    root = Path(root)
    staging, backup = root / staging_name, root / backup_name
    if not staging.exists() and not backup.exists():
        return None
    for folder in (staging, backup):
        running = owner_running(folder) if folder.exists() else None
        if running:
            raise MigaFormatError(
                f"{root}: {tool} ({running}) is updating this dataset ({folder.name}); wait for it to "
                f"finish (if it is gone, delete {folder})"
            )
    if (staging / READY).exists():
        backup.mkdir(exist_ok=True)
        for name in SWAPPED:
            if (staging / name).exists():
                if (root / name).exists() and not (backup / name).exists():
                    os.rename(root / name, backup / name)
                elif (root / name).exists():
                    shutil.rmtree(root / name)
                os.rename(staging / name, root / name)
        action = "completed"
    elif staging.exists():
        action = "rolled back"
        for name in SWAPPED:
            if (backup / name).exists() and not (root / name).exists():
                os.rename(backup / name, root / name)
    else:  # only the backup: killed while cleaning up after a complete swap
        action = "completed"
    shutil.rmtree(staging, ignore_errors=True)
    shutil.rmtree(backup, ignore_errors=True)
    logger.warning("%s: an interrupted %s was %s", root, tool, action)
    return action


def recover_all(root: str | os.PathLike) -> list[str]:
    """Recover every interrupted in-place update of ``root``; one line per recovery done."""
    root = Path(root)
    done = []
    if not root.is_dir():
        return done
    for staging, backup, tool in IN_PLACE_UPDATES:
        action = recover(root, staging, backup, tool)
        if action is not None:
            done.append(f"{root}: an interrupted {tool} was {action}")
    return done
