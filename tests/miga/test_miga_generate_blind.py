"""``miga-generate --hide_gripper=true``: blind-gripper episodes, recorded as such, never mixed.

The simulator's mode itself (the gripper's pixels, the wrist pose) is tested in tests/envs; here:
the dataset says it is blind (``meta/miga.json``), its state's gripper dims are the blind mode's
(the last command and a constant, whatever the gripper), and ``miga-merge`` refuses a blind and a
sighted source together.
"""

from __future__ import annotations

import json

import numpy as np
import pyarrow.parquet as pq
import pytest

from miga_dataset.scripts.generate import main as generate_main
from miga_dataset.scripts.merge import main as merge_main


def _generate(root, *extra: str) -> int:
    return generate_main(
        [
            "--repo_id=test/blind",
            f"--root={root}",
            "--source=expert",
            "--tasks=[FlatCan]",
            "--platforms=[franka_panda]",
            "--grippers=[franka_hand,ur10_suction_cup]",
            "--episodes_per_cell=1",
            "--failure_rate=0",
            "--image_size=32",
            "--depth=false",
            "--num_workers=0",
            "--seed=2",
            *extra,
        ]
    )


@pytest.fixture(scope="module")
def generated(tmp_path_factory):
    base = tmp_path_factory.mktemp("blind")
    assert _generate(base / "blind", "--hide_gripper=true") == 0
    assert _generate(base / "sighted") == 0
    return base


def _state(root) -> np.ndarray:
    table = pq.read_table(sorted((root / "data").rglob("*.parquet"))[0], columns=["observation.state"])
    return np.stack(table.column("observation.state").to_numpy(zero_copy_only=False))


def test_blind_dataset_records_its_mode_and_blind_state(generated):
    blind = json.loads((generated / "blind" / "meta" / "miga.json").read_text())
    sighted = json.loads((generated / "sighted" / "meta" / "miga.json").read_text())
    assert blind["hide_gripper"] is True and sighted["hide_gripper"] is False
    state = _state(generated / "blind")
    assert set(np.unique(state[:, 7])) == {0.0}  # the constant
    assert set(np.unique(state[:, 6])) <= {-1.0, 1.0} and len(np.unique(state[:, 6])) == 2  # commands
    # sighted, the same dims are the gripper models' own (an opening, a seal...): not just +-1 and 0
    sighted_state = _state(generated / "sighted")
    assert len(np.unique(np.round(sighted_state[:, 6:], 4), axis=0)) > 3


def test_merging_blind_and_sighted_data_is_refused(generated, capsys):
    out = generated / "merged"
    sources = f"--sources=[{generated / 'blind'},{generated / 'sighted'}]"
    assert merge_main(["--repo_id=test/merged", f"--root={out}", sources]) == 2
    assert "the sources differ in hide_gripper (['False', 'True'])" in capsys.readouterr().err
    assert not out.exists()


def test_hide_gripper_needs_the_simulator(tmp_path, capsys):
    code = generate_main(
        ["--repo_id=test/x", f"--root={tmp_path / 'x'}", "--source=synthetic", "--hide_gripper=true"]
    )
    assert code == 2
    assert "--source=synthetic takes no option 'hide_gripper'" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()
