"""miga-info tables, hub push / pull with local folders, and the format's import boundary."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from miga_testlib import leftovers

from miga_dataset.hub import is_local_target, pull_dataset, push_dataset, resolve_root
from miga_dataset.schema import MigaFormatError
from miga_dataset.scripts.hub import main as hub_main
from miga_dataset.scripts.info import main as info_main
from miga_dataset.validate import validate_dataset


def test_info_table(synth_dataset, capsys):
    root, plan = synth_dataset
    assert info_main(["--repo_id", plan.repo_id, "--root", str(root)]) == 0
    out = capsys.readouterr().out
    assert "6 episodes" in out and "failures 1 (16.7 %)" in out
    row = next(line for line in out.splitlines() if line.startswith("ur10_suction_cup (suction)"))
    assert row.split()[2] == "3"  # 3 episodes of SyntheticLift
    assert "franka_hand (parallel_jaw)" in out and "SyntheticLift" in out
    sub = out.split("Sub-steps")[1]
    assert "approach" in sub and "injected_drop" in sub

    assert info_main(["--repo_id", plan.repo_id, "--root", str(root), "--json", "true"]) == 0
    c = json.loads(capsys.readouterr().out)
    assert c["episodes"] == 6 and c["failures"] == 1
    assert {x["gripper"]: x["episodes"] for x in c["cells"]} == {"franka_hand": 3, "ur10_suction_cup": 3}
    assert c["substeps"]["approach"]["segments"] == 6
    assert c["frames"] == sum(g["frames"] for g in c["per_gripper"].values())


def test_push_pull_local_folders(synth_dataset, tmp_path):
    root, _ = synth_dataset
    target = tmp_path / "remote" / "miga"
    assert is_local_target(target) and is_local_target("./x") and not is_local_target("user/miga_flat")
    assert hub_main(["--action", "push", "--repo_id", str(target), "--root", str(root)]) == 0
    assert (target / "meta" / "miga.json").is_file()
    pulled = pull_dataset(str(target), tmp_path / "pulled")
    assert validate_dataset(pulled) == []
    with pytest.raises(MigaFormatError, match="already exists"):
        push_dataset(root, target)
    # the tools resolve --repo_id as a folder when --root does not exist yet
    assert resolve_root(str(target), tmp_path / "again") == tmp_path / "again"
    assert validate_dataset(tmp_path / "again") == []
    assert leftovers(tmp_path, "pulled") == [] and leftovers(tmp_path, "again") == []


def test_missing_dataset_error_is_clear(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("HF_HUB_OFFLINE", "1")
    assert info_main(["--repo_id", "nobody/nothing", "--root", str(tmp_path / "nope")]) == 2
    err = capsys.readouterr().err
    assert "no dataset at" in err and "nobody/nothing" in err
    assert not (tmp_path / "nope").exists()


def test_format_never_imports_mujoco():
    code = (
        "import sys\n"
        "import miga_dataset, miga_dataset.writer, miga_dataset.validate, miga_dataset.tagger\n"
        "import miga_dataset.importer, miga_dataset.aggregate, miga_dataset.generate\n"
        "import miga_dataset.viewer, miga_dataset.hub, miga_dataset.info, miga_dataset.sources\n"
        "from miga_dataset.scripts import generate, validate, info, import_published, tag, view, merge, hub\n"
        "bad = [m for m in ('mujoco', 'miga_envs', 'lerobot_gvla.modeling_gvla', 'lerobot_gvla.configuration_gvla')"
        " if m in sys.modules]\n"
        "assert not bad, bad\n"
    )
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
