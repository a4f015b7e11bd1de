"""The dataset card ``miga-hub push`` uploads, read back with ``huggingface_hub.DatasetCard``: LeRobot's
metadata, the plugin's install / import lines and commands that name the dataset's real repo id.

The hub is the local stand-in of ``test_miga_hub_card`` (no network here); LeRobot's
``push_to_hub`` and its card template are the real code.
"""

from __future__ import annotations

import pytest
from huggingface_hub import DatasetCard
from test_miga_hub_card import LocalHub

from miga_dataset.hub import composition_markdown
from miga_dataset.info import composition
from miga_dataset.scripts.hub import main as hub_main

REPO = "someone/miga_synth"


@pytest.fixture
def local_hub(tmp_path, monkeypatch) -> LocalHub:
    hub = LocalHub(tmp_path / "hub")
    hub.install(monkeypatch)
    return hub


def test_pushed_dataset_card_says_how_to_install_and_names_the_repo(synth_copy, local_hub):
    assert (
        hub_main(["--action", "push", "--repo_id", REPO, "--root", str(synth_copy), "--tags", "[sim]"]) == 0
    )
    card = DatasetCard.load(local_hub.repo(REPO) / "README.md")
    assert card.data.license == "apache-2.0" and card.data.task_categories == ["robotics"]
    assert {"LeRobot", "sim", "MiGA", "multi-gripper"} <= set(card.data.tags)
    text = card.text
    assert "pip install lerobot_policy_gvla" in text and "`import lerobot_policy_gvla`" in text
    assert f"lerobot-train --policy.type=gvla --dataset.repo_id={REPO}" in text
    assert f'LeRobotDataset("{REPO}")' in text
    assert "<this repo" not in text and "<this dataset" not in text


def test_composition_without_a_repo_id_says_so(synth_copy):
    text = composition_markdown(composition(synth_copy))
    assert "--dataset.repo_id=<this dataset's repo id>" in text and "pip install lerobot_policy_gvla" in text
