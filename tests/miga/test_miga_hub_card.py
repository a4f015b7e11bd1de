"""``miga-hub push`` to a hub id through LeRobot's own ``push_to_hub``, against a local stand-in;
``miga-info --plot`` and the progress bars of the tools.

There is no network here: the stand-in replaces the few ``huggingface_hub.HfApi`` endpoints that
LeRobot's ``LeRobotDataset.push_to_hub`` and ``DatasetCard.push_to_hub`` call (create_repo,
create_branch, upload_folder / upload_large_folder, upload_file, delete_tag, create_tag, and the
card's YAML check) by a
recorder that writes the uploaded files into a local folder, and ``snapshot_download`` by a copy
out of it. Everything above those calls (LeRobot's dataset loading, ignore patterns, its dataset
card template, our composition) is the real code.
"""

from __future__ import annotations

import fnmatch
import shutil
from pathlib import Path

import httpx
import huggingface_hub
import pytest
import yaml
from huggingface_hub import HfApi
from huggingface_hub.errors import RevisionNotFoundError
from miga_testlib import make_plain_dataset

from miga_dataset.hub import pull_dataset
from miga_dataset.scripts.hub import main as hub_main
from miga_dataset.scripts.info import main as info_main
from miga_dataset.tagger import tag_dataset
from miga_dataset.validate import validate_dataset

REPO = "someone/miga_synth"


class LocalHub:
    """Records hub calls; a dataset repo is the folder ``<base>/<repo_id>``."""

    def __init__(self, base: Path) -> None:
        self.base, self.calls, self.tags = base, [], {}

    def repo(self, repo_id: str) -> Path:
        return self.base / repo_id

    def install(self, monkeypatch) -> None:
        hub = self

        def create_repo(self, repo_id, *, private=None, repo_type=None, exist_ok=False, **kw):
            hub.calls.append(("create_repo", repo_id, repo_type, private))
            hub.repo(repo_id).mkdir(parents=True, exist_ok=True)
            return huggingface_hub.RepoUrl(f"https://huggingface.co/datasets/{repo_id}")

        def create_branch(self, repo_id, *, branch, repo_type=None, exist_ok=False, **kw):
            hub.calls.append(("create_branch", repo_id, branch))

        def _upload(name):
            def upload(self, *, repo_id, folder_path, repo_type=None, revision=None, **kw):
                hub.calls.append((name, repo_id, repo_type, revision, kw.get("ignore_patterns")))
                ignore = [p.rstrip("/") for p in kw.get("ignore_patterns") or []]
                src = Path(folder_path)
                for f in src.rglob("*"):
                    rel = f.relative_to(src)
                    if f.is_dir() or any(fnmatch.fnmatch(rel.parts[0], p) for p in ignore):
                        continue
                    (hub.repo(repo_id) / rel).parent.mkdir(parents=True, exist_ok=True)
                    shutil.copy2(f, hub.repo(repo_id) / rel)

            return upload

        def upload_file(self, *, path_or_fileobj, path_in_repo, repo_id, repo_type=None, revision=None, **kw):
            hub.calls.append(("upload_file", repo_id, path_in_repo, revision))
            data = (
                path_or_fileobj if isinstance(path_or_fileobj, bytes) else Path(path_or_fileobj).read_bytes()
            )
            (hub.repo(repo_id) / path_in_repo).write_bytes(data)

        def delete_tag(self, repo_id, *, tag, repo_type=None, **kw):
            hub.calls.append(("delete_tag", repo_id, tag))
            if tag not in hub.tags:
                raise RevisionNotFoundError(
                    f"no tag {tag}",
                    response=httpx.Response(404, request=httpx.Request("GET", "http://hub.local")),
                )
            del hub.tags[tag]

        def create_tag(self, repo_id, *, tag, revision=None, repo_type=None, **kw):
            hub.calls.append(("create_tag", repo_id, tag, revision))
            hub.tags[tag] = revision

        def snapshot_download(*, repo_id, repo_type=None, revision=None, local_dir=None, **kw):
            hub.calls.append(("snapshot_download", repo_id, revision))
            if not hub.repo(repo_id).is_dir():
                raise huggingface_hub.errors.RepositoryNotFoundError(
                    f"{repo_id} not found",
                    response=httpx.Response(404, request=httpx.Request("GET", "http://hub.local")),
                )
            shutil.copytree(hub.repo(repo_id), local_dir)
            return str(local_dir)

        def validate(card, repo_type=None):  # the hub's /api/validate-yaml: the front matter parses
            hub.calls.append(("validate_card", repo_type))
            assert isinstance(yaml.safe_load(str(card).split("---")[1]), dict)

        monkeypatch.setattr(huggingface_hub.repocard.RepoCard, "validate", validate)
        # the card module holds huggingface_hub's module-level upload_file (a bound HfApi method)
        monkeypatch.setattr(huggingface_hub.repocard, "upload_file", lambda **kw: upload_file(None, **kw))
        for name, fn in {
            "create_repo": create_repo,
            "create_branch": create_branch,
            "upload_folder": _upload("upload_folder"),
            "upload_large_folder": _upload("upload_large_folder"),
            "upload_file": upload_file,
            "delete_tag": delete_tag,
            "create_tag": create_tag,
        }.items():
            monkeypatch.setattr(HfApi, name, fn)
        monkeypatch.setattr(huggingface_hub, "snapshot_download", snapshot_download)


@pytest.fixture
def local_hub(tmp_path, monkeypatch) -> LocalHub:
    hub = LocalHub(tmp_path / "hub")
    hub.install(monkeypatch)
    return hub


def _frontmatter_tags(card: str) -> list[str]:
    head = card.split("---")[1]
    lines = head.splitlines()
    start = lines.index("tags:")
    out = []
    for line in lines[start + 1 :]:
        if not line.startswith("- "):
            break
        out.append(line[2:].strip())
    return out


def test_push_to_hub_card_and_pull_back(synth_copy, local_hub, tmp_path, capsys):
    root = synth_copy
    (root / "images").mkdir()  # LeRobot's staging folder never travels
    (root / "images" / "frame.png").write_bytes(b"x")
    argv = ["--action", "push", "--repo_id", REPO, "--root", str(root), "--tags", "[sim,demo]"]
    assert hub_main(argv) == 0
    assert f"hf://datasets/{REPO}" in capsys.readouterr().out

    names = [c[0] for c in local_hub.calls]
    assert names[:2] == ["create_repo", "upload_folder"] and "upload_file" in names
    assert names[-1] == "create_tag"
    upload = next(c for c in local_hub.calls if c[0] == "upload_folder")
    assert upload[2] == "dataset" and "images/" in upload[4]
    from lerobot.datasets.dataset_metadata import CODEBASE_VERSION

    assert CODEBASE_VERSION in local_hub.tags

    remote = local_hub.repo(REPO)
    assert (remote / "meta" / "miga.json").is_file() and not (remote / "images").exists()
    card = (remote / "README.md").read_text()
    # LeRobot's card: its template, the info.json structure, the LeRobot tag and ours
    assert "This dataset was created using [LeRobot]" in card and '"codebase_version"' in card
    tags = _frontmatter_tags(card)
    assert {"LeRobot", "sim", "demo", "MiGA", "multi-gripper", "suction", "parallel_jaw"} <= set(tags)
    # the MiGA composition: grippers x tasks, episodes, failures, sub-steps
    assert "**6 episodes**" in card and "2 grippers x 1 tasks" in card and "failures 1 (16.7 %)" in card
    row = next(line for line in card.splitlines() if line.startswith("| ur10_suction_cup (suction)"))
    assert [c.strip() for c in row.strip("|").split("|")][1] == "3"
    assert "| approach |" in card and "injected_drop" in card

    pulled = pull_dataset(REPO, tmp_path / "pulled")
    assert validate_dataset(pulled) == []
    assert ("snapshot_download", REPO, None) in local_hub.calls


def test_push_options_reach_lerobot(synth_copy, local_hub):
    argv = [
        "--action=push",
        f"--repo_id={REPO}",
        f"--root={synth_copy}",
        "--revision=v2",
        "--push_videos=false",
        "--upload_large_folder=true",
        "--private=true",
    ]
    assert hub_main(argv) == 0
    assert ("create_repo", REPO, "dataset", True) in local_hub.calls
    assert ("create_branch", REPO, "v2") in local_hub.calls
    upload = next(c for c in local_hub.calls if c[0] == "upload_large_folder")
    assert upload[3] == "v2" and "videos/" in upload[4]
    assert not any(c[0] == "upload_folder" for c in local_hub.calls)


def test_invalid_dataset_never_reaches_the_hub(synth_copy, local_hub, capsys):
    (synth_copy / "meta" / "miga.json").write_text("{not json")
    assert hub_main(["--action", "push", "--repo_id", REPO, "--root", str(synth_copy)]) == 1
    assert "refusing to push" in capsys.readouterr().out
    assert local_hub.calls == []


def test_info_plot_png(synth_dataset, tmp_path, capsys):
    from PIL import Image

    root, plan = synth_dataset
    out = tmp_path / "composition.png"
    assert info_main(["--repo_id", plan.repo_id, "--root", str(root), f"--plot={out}"]) == 0
    assert "Episodes per gripper x task" in capsys.readouterr().out  # the tables still print
    with Image.open(out) as im:
        assert im.format == "PNG" and im.size[0] > 300 and im.size[1] > 100
        assert len(set(im.convert("RGB").getdata())) > 10  # a drawn figure, not a blank canvas
    assert info_main(["--repo_id", plan.repo_id, "--root", str(root), f"--plot={tmp_path / 'x.jpg'}"]) == 2
    assert "PNG" in capsys.readouterr().err and not (tmp_path / "x.jpg").exists()


def test_progress_bars_for_tag_and_validate(synth_dataset, tmp_path, capsys):
    root, _ = synth_dataset
    assert validate_dataset(root, progress=True) == []
    err = capsys.readouterr().err
    assert "miga-validate: data files" in err and "miga-validate: decode observation.images" in err
    validate_dataset(root)  # off by default (a library call, or a CLI whose stderr is not a terminal)
    assert "miga-validate" not in capsys.readouterr().err

    plain = make_plain_dataset(tmp_path / "plain", "me/plain", n_episodes=1, length=3)
    tag_dataset(plain, platform="ur5", gripper="robotiq_2f85", progress=True)
    assert "miga-tag: data files" in capsys.readouterr().err
