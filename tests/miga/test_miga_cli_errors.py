"""Every ``miga-*`` tool answers bad input and faults with one clear line and exit 2 (issue 11)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from miga_testlib import leftovers

from miga_dataset.scripts.generate import main as generate_main
from miga_dataset.scripts.hub import main as hub_main
from miga_dataset.scripts.info import main as info_main
from miga_dataset.scripts.merge import main as merge_main
from miga_dataset.scripts.tag import main as tag_main
from miga_dataset.scripts.validate import main as validate_main

GEN = ["--repo_id", "test/gen", "--source", "synthetic", "--tasks", "[SyntheticLift]"]
GEN += ["--grippers", "[franka_hand]", "--episodes_per_cell", "2", "--episodes_per_part", "2"]
GEN += ["--image_size", "48", "--num_workers", "0", "--depth", "false"]


def _one_error_line(err: str, prog: str) -> str:
    lines = [line for line in err.splitlines() if line.strip()]
    assert "Traceback" not in err, err
    assert len(lines) == 1 and lines[0].startswith(f"{prog}: error: "), err
    return lines[0]


def _bad_taxonomies(tmp_path: Path) -> dict[str, tuple[str, str]]:
    bad_toml = tmp_path / "bad.toml"
    bad_toml.write_text("[gripper_instance.x\n")
    dup = tmp_path / "dup.toml"
    dup.write_text("[platform.ur10]\ndof = 6\npayload_kg = 10.0\nreach_m = 1.3\n")
    return {
        "missing file": (str(tmp_path / "nope.toml"), "does not exist"),
        "bad TOML": (str(bad_toml), str(bad_toml)),
        "duplicate name": (str(dup), "duplicate platform name 'ur10'"),
    }


@pytest.mark.parametrize("case", ["missing file", "bad TOML", "duplicate name"])
def test_bad_taxonomy_path_is_one_line_and_exit_2(case, synth_dataset, tmp_path, monkeypatch, capsys):
    root, _ = synth_dataset
    value, expected = _bad_taxonomies(tmp_path)[case]
    monkeypatch.setenv("MIGA_TAXONOMY_PATH", value)
    for prog, main, args in (
        ("miga-validate", validate_main, ["--root", str(root)]),
        ("miga-info", info_main, ["--root", str(root)]),
        ("miga-tag", tag_main, ["--root", str(root), "--platform", "ur10", "--gripper", "franka_hand"]),
        ("miga-generate", generate_main, [*GEN, "--root", str(tmp_path / "gen")]),
    ):
        assert main(args) == 2, prog
        line = _one_error_line(capsys.readouterr().err, prog)
        assert "MIGA_TAXONOMY_PATH" in line and expected in line, line
    assert not (tmp_path / "gen").exists()


@pytest.fixture
def read_only_dir(tmp_path):
    """A folder nothing can be created in (``chattr +i`` as root, where mode bits do not stop root)."""
    ro = tmp_path / "ro"
    ro.mkdir()
    if os.geteuid() != 0:
        ro.chmod(0o555)
        yield ro
        ro.chmod(0o755)
        return
    if shutil.which("chattr") is None or subprocess.run(["chattr", "+i", str(ro)]).returncode != 0:
        pytest.skip("cannot make a read-only folder here (root without chattr +i)")
    try:
        yield ro
    finally:
        subprocess.run(["chattr", "-i", str(ro)], check=False)


def test_read_only_output_parent_is_one_line(read_only_dir, synth_dataset, capsys):
    src, _ = synth_dataset
    out = read_only_dir / "out"
    for prog, main, args in (
        ("miga-generate", generate_main, [*GEN, "--root", str(out)]),
        ("miga-merge", merge_main, ["--repo_id", "me/m", "--root", str(out), "--sources", f"[{src}]"]),
        ("miga-hub", hub_main, ["--action", "push", "--repo_id", str(out), "--root", str(src)]),
        ("miga-hub", hub_main, ["--action", "pull", "--repo_id", str(src), "--root", str(out)]),
    ):
        assert main(args) == 2, prog
        line = _one_error_line(capsys.readouterr().err, prog)
        assert f"cannot write into {read_only_dir}" in line, line
    assert list(read_only_dir.iterdir()) == []


@pytest.mark.parametrize("which", ["data", "meta/episodes"])
def test_info_on_a_truncated_parquet_names_the_file(which, synth_copy, capsys):
    path = sorted(synth_copy.glob(f"{which}/*/*.parquet"))[0]
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    assert info_main(["--root", str(synth_copy)]) == 2
    line = _one_error_line(capsys.readouterr().err, "miga-info")
    assert f"{path}: unreadable parquet file" in line, line


def test_stdout_closed_early_is_no_traceback(synth_dataset):
    root, _ = synth_dataset
    for module in ("info", "validate"):
        proc = subprocess.Popen(
            [sys.executable, "-m", f"miga_dataset.scripts.{module}", "--root", str(root)],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
        )
        proc.stdout.close()  # `| head` that has already gone: the tool's first write fails
        err = proc.stderr.read().decode()
        proc.wait(timeout=120)
        assert "Traceback" not in err and "BrokenPipeError" not in err, err
        assert proc.returncode == 141, (module, proc.returncode, err)


def _nan_action(root: Path) -> None:
    path = sorted(root.glob("data/*/*.parquet"))[0]
    t = pq.read_table(path)
    i = t.column_names.index("action")
    rows = t.column("action").to_pylist()
    rows[1] = [float("nan"), *rows[1][1:]]
    pq.write_table(t.set_column(i, t.schema.field(i), pa.array(rows, type=t.schema.field(i).type)), path)


def test_hub_push_validates_first(synth_copy, tmp_path, monkeypatch, capsys):
    _nan_action(synth_copy)
    target = tmp_path / "remote"
    assert hub_main(["--action", "push", "--repo_id", str(target), "--root", str(synth_copy)]) == 1
    out = capsys.readouterr().out
    assert "refusing to push" in out and "action" in out and "--force" in out
    assert not target.exists() and leftovers(tmp_path, "remote") == []

    # a hub id: refused before any network call
    import huggingface_hub

    def no_network(*a, **k):
        raise AssertionError("network call")

    monkeypatch.setattr(huggingface_hub, "HfApi", no_network)
    assert hub_main(["--action", "push", "--repo_id", "me/miga_bad", "--root", str(synth_copy)]) == 1
    assert "refusing to push" in capsys.readouterr().out

    # --force overrides
    assert (
        hub_main(["--action", "push", "--repo_id", str(target), "--root", str(synth_copy), "--force", "true"])
        == 0
    )
    assert np.isnan(pq.read_table(sorted(target.glob("data/*/*.parquet"))[0]).column("action")[1][0].as_py())
