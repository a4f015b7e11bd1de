"""Push and pull MiGA datasets: a Hugging Face Hub dataset repo or a local folder, alike.

``push_dataset(root, target)``: ``target`` is a hub id (``user/name``) or a local folder path
(absolute, ``./...``, ``~/...`` or ``file://...``); ``pull_dataset(source, root)`` the reverse. A
push to the hub is LeRobot's ``LeRobotDataset.push_to_hub`` (dataset repo, LeRobot dataset card,
codebase-version tag, staging ``images/`` left out) with the MiGA composition on the card; a pull
is ``huggingface_hub.snapshot_download``. ``meta/miga.json`` travels with everything else.
"""

from __future__ import annotations

import os
import re
import shutil
from pathlib import Path
from typing import Any

from miga_dataset.info import composition, gripper_task_rows
from miga_dataset.schema import MigaFormatError
from miga_dataset.swap import IN_PLACE_UPDATES, recover_all
from miga_dataset.writer import clean_stale_staging, ensure_writable_parent, staging_path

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


def _md_table(header: list[str], rows: list[list[Any]]) -> str:
    def cell(v: Any) -> str:
        return str(v).replace("|", "\\|")

    lines = ["| " + " | ".join(cell(h) for h in header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(cell(v) for v in r) + " |" for r in rows]
    return "\n".join(lines)


#: the distribution that brings the gvla policy and the MiGA tools (pyproject's name) and its plugin module
PLUGIN = "lerobot_policy_gvla"


def composition_markdown(c: dict[str, Any], repo_id: str | None = None) -> str:
    """The composition of a MiGA dataset (``miga.info.composition``) as Markdown for a dataset card.

    ``repo_id``: the dataset's hub id, used in the commands the card shows (a placeholder when None).
    """
    fails = 100 * c["failures"] / max(c["episodes"], 1)
    tasks = c["tasks"]
    header, rows = gripper_task_rows(c, total_label="**total**")
    repo = repo_id or "<this dataset's repo id>"
    parts = [
        "A multi-gripper (MiGA) dataset: every episode names its gripper (platform, type, instance) in "
        "`observation.gripper.*` and in `meta/miga.json`. It loads as a plain LeRobotDataset "
        f'(`LeRobotDataset("{repo}")`, no extra package); to train the gripper-aware `gvla` policy on it, '
        f"install the LeRobot plugin `{PLUGIN}`:",
        "",
        "```bash",
        f"pip install {PLUGIN}",
        f"lerobot-train --policy.type=gvla --dataset.repo_id={repo}",
        "```",
        "",
        f"LeRobot's commands find the plugin by themselves; from Python, `import {PLUGIN}` first (it "
        "registers the `gvla` policy and the `miga` env with LeRobot).",
        "",
        f"**{c['episodes']} episodes**, {c['frames']} frames at {c['fps']} fps "
        f"({c['duration_s'] / 60:.1f} min), **{len(c['per_gripper'])} grippers x {len(tasks)} tasks**; "
        f"failures {c['failures']} ({fails:.1f} %). MiGA format {c['format_version']}.",
        "",
        f"Cameras: {', '.join(c['cameras']) or '-'}; depth: {', '.join(c['depth_cameras']) or '-'}.",
        "",
        "### Episodes per gripper x task",
        "",
        _md_table(header, rows),
    ]
    if c["substeps"]:
        parts += [
            "",
            "### Sub-steps",
            "",
            _md_table(
                ["sub-step", "segments", "frames"],
                [[k, v["segments"], v["frames"]] for k, v in c["substeps"].items()],
            ),
        ]
    return "\n".join(parts)


def _tag(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "-", text).strip("-")


def card_tags(c: dict[str, Any], extra: list[str] | None = None) -> list[str]:
    """Dataset-card tags: ``extra``, then ``MiGA``, ``multi-gripper`` and the types, platforms, tasks."""
    found = ["MiGA", "multi-gripper"]
    found += sorted({_tag(str(g.get("type"))) for g in c["per_gripper"].values() if g.get("type")})
    found += sorted({_tag(p) for g in c["per_gripper"].values() for p in g["platforms"] if p != "?"})
    found += sorted({_tag(t) for t in c["tasks"] if t != "?"})
    out: list[str] = []
    for t in [*(extra or []), *found]:
        if t and t not in out:
            out.append(t)
    return out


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
    tags: list[str] | None = None,
    license: str | None = "apache-2.0",
    push_videos: bool = True,
    upload_large_folder: bool = False,
    **card_kwargs: Any,
) -> str:
    """Upload (hub id) or copy (local folder) the dataset at ``root``; returns where it went.

    The dataset is validated first (every check of ``miga-validate``, videos decoded) and an
    invalid one is refused with :class:`InvalidDatasetError` before anything is written or sent;
    ``force=True`` pushes it anyway.

    A hub id goes through LeRobot's own ``LeRobotDataset.push_to_hub`` (repository creation,
    ``branch``, ``upload_large_folder``, ``push_videos``, the LeRobot dataset card, the
    codebase-version tag); the card's description is the MiGA composition (grippers x tasks,
    episodes, failures, sub-steps: what ``miga-info`` prints) and its tags add ``MiGA`` and the
    gripper types, platforms and tasks to ``tags``. ``card_kwargs`` (``url``, ``paper``,
    ``citation_bibtex``, ...) fill LeRobot's card template. The login is huggingface_hub's
    (``huggingface-cli login`` or ``HF_TOKEN``).
    """
    root = Path(root)
    if not (root / "meta" / "info.json").is_file():
        raise MigaFormatError(f"--root {root} is not a LeRobotDataset (meta/info.json missing)")
    if not force:
        from miga_dataset.validate import validate_dataset

        problems = validate_dataset(root)
        if problems:
            raise InvalidDatasetError(root, problems)
    if is_local_target(target):
        return str(_copy_dataset(root, _local_path(target)))
    recover_all(root)
    busy = [name for update in IN_PLACE_UPDATES for name in update[:2] if (root / name).exists()]
    if busy:
        raise MigaFormatError(
            f"refusing to push {root}: an in-place update is still running there ({', '.join(busy)}); "
            "push once it has finished"
        )
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    repo_id = str(target)
    dataset = LeRobotDataset(repo_id, root=root, download_videos=False)
    c = composition(root)
    previous = os.environ.get("HF_TOKEN")
    if token is not None:  # LeRobot's push_to_hub logs in as huggingface_hub does: HF_TOKEN or the login
        os.environ["HF_TOKEN"] = token
    try:
        dataset.push_to_hub(
            branch=branch,
            tags=card_tags(c, tags),
            license=license,
            push_videos=push_videos,
            private=private,
            upload_large_folder=upload_large_folder,
            dataset_description=composition_markdown(c, repo_id),
            **card_kwargs,
        )
    finally:
        if token is not None:
            if previous is None:
                os.environ.pop("HF_TOKEN", None)
            else:
                os.environ["HF_TOKEN"] = previous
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
