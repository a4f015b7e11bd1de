"""Training on a MiGA dataset that a LeRobot tool edited and nobody repaired: one warning line at
``lerobot-train`` start naming the exact ``miga-repair`` command; none for an intact or a repaired one.

The dataset is a generated one (``miga-generate``'s synthetic source) edited by LeRobot's own
``delete_episodes`` / ``lerobot-edit-dataset``; the policy is built by LeRobot's ``make_policy`` with
the dataset's metadata, the call ``lerobot-train`` makes right after loading its dataset.
"""

from __future__ import annotations

import logging
import shutil
import sys
from pathlib import Path

import pytest

from cli_testlib import TINY_GVLA_ARGS, run_console_script
from miga_dataset.repair import repair_dataset

SOURCE = "test/miga_synth"
EDITED = "test/miga_cut"


def _tiny_config():
    """The tiny gvla of ``TINY_GVLA_ARGS`` as a config object (``--policy.x=v`` -> ``x=v``)."""
    from lerobot_gvla.configuration_gvla import GVLAConfig

    kwargs: dict = {}
    for arg in TINY_GVLA_ARGS:
        name, value = arg.removeprefix("--policy.").split("=", 1)
        if name not in ("type", "push_to_hub"):
            kwargs[name] = int(value) if value.isdigit() else value
    return GVLAConfig(**kwargs)


def _warnings_building_the_policy(root: Path, repo_id: str, caplog) -> list[str]:
    """The warnings logged while ``make_policy`` builds a tiny gvla for the dataset at ``root``."""
    from lerobot.datasets import LeRobotDatasetMetadata
    from lerobot.policies.factory import make_policy

    caplog.clear()
    with caplog.at_level(logging.WARNING):
        make_policy(_tiny_config(), ds_meta=LeRobotDatasetMetadata(repo_id, root=root))
    return [r.getMessage() for r in caplog.records if "miga-repair" in r.getMessage()]


def _delete_first_episode(src: Path, out: Path) -> Path:
    """LeRobot's delete_episodes: what ``lerobot-edit-dataset --operation.type=delete_episodes`` runs."""
    from lerobot.datasets import LeRobotDataset
    from lerobot.datasets.dataset_tools import delete_episodes

    delete_episodes(
        LeRobotDataset(SOURCE, root=src, video_backend="pyav"), [0], output_dir=out, repo_id=EDITED
    )
    return out


def test_edited_dataset_warns_once_with_the_repair_command(synth_copy, tmp_path, caplog):
    assert _warnings_building_the_policy(synth_copy, SOURCE, caplog) == []  # intact: not a word

    cut = _delete_first_episode(synth_copy, tmp_path / "cut")
    assert not (cut / "meta" / "miga.json").exists()  # what the LeRobot tool dropped
    (line,) = _warnings_building_the_policy(cut, EDITED, caplog)
    assert "\n" not in line
    assert f"`miga-repair --repo_id={EDITED} --root={cut}`" in line
    assert "meta/miga.json and the miga/* columns of meta/episodes missing" in line

    # the command it names is the fix: after it, training starts without the warning
    assert repair_dataset(cut).changed
    assert _warnings_building_the_policy(cut, EDITED, caplog) == []


def test_only_the_lost_part_is_named(synth_copy, caplog):
    """A tool that keeps the episodes table (remove_feature, merge) drops meta/miga.json alone."""
    (synth_copy / "meta" / "miga.json").unlink()
    (line,) = _warnings_building_the_policy(synth_copy, SOURCE, caplog)
    assert "(meta/miga.json missing" in line and "columns" not in line


def test_no_warning_without_gripper_features(tmp_path):
    """A plain LeRobot recording has no MiGA metadata to lose (miga-tag, not miga-repair, is its tool)."""
    from lerobot.datasets import LeRobotDatasetMetadata
    from miga_testlib import make_plain_dataset

    from lerobot_gvla.modeling_gvla import unrepaired_dataset_warning

    root = make_plain_dataset(tmp_path / "plain", "me/plain", n_episodes=1, length=3)
    assert unrepaired_dataset_warning(LeRobotDatasetMetadata("me/plain", root=root)) is None


# slow: the same check through the real commands; the tests above cover it on LeRobot's own
# delete_episodes output with make_policy, the call lerobot-train makes
@pytest.mark.slow
@pytest.mark.skipif(
    shutil.which("lerobot-train", path=str(Path(sys.executable).parent)) is None,
    reason="lerobot-train is not installed",
)
def test_lerobot_train_start_warns_about_an_edited_dataset(synth_copy, tmp_path):
    pytest.importorskip("accelerate", reason="lerobot-train needs accelerate (lerobot[training])")
    cut = tmp_path / "cut"
    run_console_script(  # the CLI a user runs
        "lerobot-edit-dataset",
        f"--repo_id={SOURCE}",
        f"--root={synth_copy}",
        f"--new_repo_id={EDITED}",
        f"--new_root={cut}",
        "--operation.type=delete_episodes",
        "--operation.episode_indices=[0]",
    )
    assert (cut / "meta" / "info.json").is_file() and not (cut / "meta" / "miga.json").exists()
    log = run_console_script(
        "lerobot-train",
        *TINY_GVLA_ARGS,
        f"--dataset.repo_id={EDITED}",
        f"--dataset.root={cut}",
        "--dataset.video_backend=pyav",
        f"--output_dir={tmp_path / 'run'}",
        "--steps=2",
        "--batch_size=2",
        "--num_workers=0",
        "--save_checkpoint=false",
    )
    lines = [line for line in log.splitlines() if "miga-repair" in line]
    assert len(lines) == 1, lines
    assert f"miga-repair --repo_id={EDITED} --root={cut}" in lines[0] and "GVLA:" in lines[0]
    assert "step:2" in log or "End of training" in log  # it warned, and trained anyway
