"""Push and pull MiGA datasets: a Hugging Face Hub dataset repo or a local folder, alike.

``push_dataset(root, target)``: ``target`` is a hub id (``user/name``) or a local folder path
(absolute, ``./...``, ``~/...`` or ``file://...``); ``pull_dataset(source, root)`` the reverse. Hub
transfers go through ``huggingface_hub`` (``upload_folder`` / ``snapshot_download``) with the
LeRobot conventions (dataset repo, codebase-version tag, staging ``images/`` left out), and
``meta/miga.json`` travels with everything else.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

from lerobot_gvla.miga.schema import MigaFormatError
from lerobot_gvla.miga.swap import IN_PLACE_UPDATES, recover_all
from lerobot_gvla.miga.writer import clean_stale_staging, ensure_writable_parent, staging_path

_IGNORE = ("images", *(name for update in IN_PLACE_UPDATES for name in update[:2]))


def is_local_target(target: str | os.PathLike) -> bool:
    s = str(target)
    return (
        isinstance(target, Path)
        or s.startswith(("/", "./", "../", "~", "file://"))
        or os.path.isdir(os.path.expanduser(s))
    )


def _local_path(target: str | os.PathLike) -> Path:
    s = str(target)
    if s.startswith("file://"):
        s = s[len("file://") :]
    return Path(os.path.expanduser(s))


def _copy_dataset(src: Path, dst: Path) -> Path:
    if dst.exists():
        raise MigaFormatError(f"{dst} already exists; not overwriting it")
    if not (src / "meta" / "info.json").is_file():
        raise MigaFormatError(f"{src} is not a LeRobotDataset (meta/info.json missing)")
    ensure_writable_parent(dst, "the target")
    clean_stale_staging(dst, ("copy",))
    tmp = staging_path(dst, "copy")
    try:
        shutil.copytree(src, tmp, ignore=shutil.ignore_patterns(*_IGNORE))
        os.rename(tmp, dst)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return dst


class InvalidDatasetError(MigaFormatError):
    """A push refused because the dataset does not pass :func:`validate_dataset`."""

    def __init__(self, root: Path, problems: list) -> None:
        self.root, self.problems = root, list(problems)
        first = "; ".join(str(p) for p in self.problems[:3])
        super().__init__(
            f"refusing to push {root}: miga-validate found {len(self.problems)} problem(s) ({first}); fix them "
            "(see miga-validate) or pass --force=true to push it anyway"
        )


def push_dataset(
    root: str | os.PathLike,
    target: str | os.PathLike,
    *,
    private: bool | None = None,
    branch: str | None = None,
    token: str | None = None,
    force: bool = False,
) -> str:
    """Upload (hub id) or copy (local folder) the dataset at ``root``; returns where it went.

    The dataset is validated first (every check of ``miga-validate``, videos decoded) and an
    invalid one is refused with :class:`InvalidDatasetError` before anything is written or sent;
    ``force=True`` pushes it anyway.
    """
    root = Path(root)
    if not (root / "meta" / "info.json").is_file():
        raise MigaFormatError(f"--root {root} is not a LeRobotDataset (meta/info.json missing)")
    if not force:
        from lerobot_gvla.miga.validate import validate_dataset

        problems = validate_dataset(root)
        if problems:
            raise InvalidDatasetError(root, problems)
    if is_local_target(target):
        return str(_copy_dataset(root, _local_path(target)))
    from huggingface_hub import HfApi
    from lerobot.datasets.dataset_metadata import CODEBASE_VERSION

    repo_id = str(target)
    api = HfApi(token=token)
    api.create_repo(repo_id=repo_id, repo_type="dataset", private=private, exist_ok=True)
    if branch:
        api.create_branch(repo_id=repo_id, branch=branch, repo_type="dataset", exist_ok=True)
    api.upload_folder(
        repo_id=repo_id,
        folder_path=str(root),
        repo_type="dataset",
        revision=branch,
        ignore_patterns=[f"{p}/*" for p in _IGNORE],
    )
    try:
        api.create_tag(repo_id, tag=CODEBASE_VERSION, revision=branch, repo_type="dataset", exist_ok=True)
    except TypeError:  # older huggingface_hub without exist_ok
        api.create_tag(repo_id, tag=CODEBASE_VERSION, revision=branch, repo_type="dataset")
    return f"hf://datasets/{repo_id}"


def pull_dataset(
    source: str | os.PathLike,
    root: str | os.PathLike,
    *,
    revision: str | None = None,
    token: str | None = None,
) -> Path:
    """Download (hub id) or copy (local folder) a dataset into ``root`` (which must not exist)."""
    root = Path(root)
    if root.exists():
        raise MigaFormatError(f"--root {root} already exists; pull into a new folder")
    if is_local_target(source):
        return _copy_dataset(_local_path(source), root)
    from huggingface_hub import snapshot_download

    ensure_writable_parent(root)
    clean_stale_staging(root, ("pull",))
    tmp = staging_path(root, "pull")
    try:
        try:
            snapshot_download(
                repo_id=str(source), repo_type="dataset", revision=revision, local_dir=str(tmp), token=token
            )
        except Exception as err:
            raise MigaFormatError(
                f"{source!r} is neither a local dataset folder nor a downloadable hub dataset ({type(err).__name__}: {err})"
            ) from None
        if not (tmp / "meta" / "info.json").is_file():
            raise MigaFormatError(f"hub dataset {source} is not a LeRobotDataset (meta/info.json missing)")
        shutil.rmtree(tmp / ".cache", ignore_errors=True)
        os.rename(tmp, root)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return root


def resolve_root(repo_id: str, root: str | os.PathLike | None, *, pull: bool = True) -> Path:
    """The local folder of a dataset named by ``--repo_id`` / ``--root`` (LeRobot's rules).

    ``root`` given and present: it. ``root`` absent: ``$HF_LEROBOT_HOME/<repo_id>``. If that folder
    does not exist and ``pull``, the dataset is pulled there from ``repo_id`` (a hub id or a folder).
    An in-place update of the folder that a kill interrupted (``miga-tag``, ``miga-repair``) is
    completed or undone first, so a dataset whose ``meta/`` was parked mid-swap is found.
    """
    if root is not None:
        path = Path(root)
    else:
        from lerobot.utils.constants import HF_LEROBOT_HOME

        path = Path(HF_LEROBOT_HOME) / repo_id
    recover_all(path)
    if (path / "meta" / "info.json").is_file():
        return path
    if pull and repo_id and not path.exists():
        try:
            return pull_dataset(repo_id, path)
        except MigaFormatError as err:
            raise MigaFormatError(f"no dataset at {path}, and {err}") from None
    raise MigaFormatError(f"no dataset at {path} (meta/info.json missing)")
