"""The gvla model card as the Hub reads it (``huggingface_hub.ModelCard``): the local README.md that
``save_pretrained`` writes and the card a push uploads both carry the training datasets, LeRobot's
metadata and the plugin's install / import lines; the rollout example fits the checkpoint's layout."""

from __future__ import annotations

import json

import huggingface_hub
import torch
import yaml
from gvla_helpers import make_config, make_dataset
from huggingface_hub import ModelCard

from lerobot_gvla.layouts import features_layout
from lerobot_gvla.model_card import INSTALL_LINE, gvla_card_section, gvla_model_card
from lerobot_gvla.modeling_gvla import GVLAPolicy

SO101_JOINTS = [
    f"{j}.pos" for j in ("shoulder_pan", "shoulder_lift", "elbow_flex", "wrist_flex", "wrist_roll", "gripper")
]


def _install_and_import_are_stated(text: str) -> None:
    assert "pip install lerobot_policy_gvla" in text and INSTALL_LINE == "pip install lerobot_policy_gvla"
    assert "import lerobot_policy_gvla" in text
    head = text.split("## GVLA")[0]  # LeRobot's part of the card comes first: the note is under its title
    assert "`pip install lerobot_policy_gvla`" in head.split("## Model Details")[0]


def test_local_card_names_its_training_datasets_and_how_to_install(tmp_path):
    first = make_dataset(tmp_path / "a", episodes=2, repo_id="someone/miga_a")
    torch.manual_seed(0)
    policy = GVLAPolicy(make_config(), dataset_meta=first.meta)
    out = tmp_path / "ckpt"
    policy.save_pretrained(out)

    card = ModelCard.load(out / "README.md")
    assert card.data.datasets == ["someone/miga_a"]
    assert card.data.library_name == "lerobot" and card.data.license == "apache-2.0"
    assert {"gvla", "lerobot", "robotics", "multi-gripper"} <= set(card.data.tags)
    assert card.data.pipeline_tag == "robotics"
    _install_and_import_are_stated(card.text)
    assert "--dataset.repo_id=someone/miga_a" in card.text  # the fine-tune command names the data too
    assert json.loads((out / "config.json").read_text())["trained_datasets"] == ["someone/miga_a"]

    # going on training it on more data (--policy.path): the card names both datasets
    second = make_dataset(tmp_path / "b", episodes=2, repo_id="someone/miga_b")
    again = GVLAPolicy.from_pretrained(out, dataset_meta=second.meta)
    again.save_pretrained(tmp_path / "ckpt2")
    assert ModelCard.load(tmp_path / "ckpt2" / "README.md").data.datasets == [
        "someone/miga_a",
        "someone/miga_b",
    ]

    # a policy built without a dataset knows none: no invented datasets metadata
    GVLAPolicy(make_config()).save_pretrained(tmp_path / "bare")
    bare = ModelCard.load(tmp_path / "bare" / "README.md")
    assert bare.data.datasets is None and "<your MiGA dataset>" in bare.text
    _install_and_import_are_stated(bare.text)


def test_init_from_keeps_the_source_datasets(tmp_path):
    ds = make_dataset(tmp_path / "a", episodes=1, repo_id="someone/miga_a")
    GVLAPolicy(make_config(), dataset_meta=ds.meta).save_pretrained(tmp_path / "src")
    new = make_dataset(tmp_path / "n", episodes=1, repo_id="someone/new_task")
    cfg = make_config(init_from=str(tmp_path / "src"))
    assert cfg.trained_datasets == ["someone/miga_a"]
    GVLAPolicy(cfg, dataset_meta=new.meta)
    assert cfg.trained_datasets == ["someone/miga_a", "someone/new_task"]


def test_pushed_card_parses_with_the_hub_card_parser(tmp_path, monkeypatch):
    # no network: the hub's /api/validate-yaml endpoint, which generate_model_card calls, is replaced by
    # a local check that the front matter parses
    checked = []
    monkeypatch.setattr(
        huggingface_hub.repocard.RepoCard,
        "validate",
        lambda card, repo_type=None: checked.append(
            isinstance(yaml.safe_load(str(card).split("---")[1]), dict)
        ),
    )
    ds = make_dataset(tmp_path / "a", episodes=1, repo_id="someone/miga_a")
    policy = GVLAPolicy(make_config(), dataset_meta=ds.meta)
    policy.config.repo_id = "someone/my_gvla"
    # what LeRobot's push_model_to_hub calls (its dataset: --dataset.repo_id of the run) and then saves
    card = policy.generate_model_card("someone/miga_pushed", "gvla", None, ["sim"], dataset_meta=ds.meta)
    assert checked == [True]
    card.save(str(tmp_path / "README.md"))
    loaded = ModelCard.load(tmp_path / "README.md")
    assert loaded.data.datasets == ["someone/miga_a", "someone/miga_pushed"]
    assert {"sim", "gvla", "lerobot"} <= set(loaded.data.tags) and loaded.data.library_name == "lerobot"
    _install_and_import_are_stated(loaded.text)
    assert 'GVLAPolicy.from_pretrained("someone/my_gvla")' in loaded.text


def test_lerobot_train_example_starts_a_gvla_run_from_the_base_model():
    policy = GVLAPolicy(make_config())
    policy.config.pretrained_backbone = "lerobot/pi05_base"  # as a run that started from it records
    text = str(gvla_model_card(policy, None))
    # LeRobot's template would say --policy.path=lerobot/pi05_base: a pi05 run, not a gvla one
    assert "--policy.path=lerobot/pi05_base" not in text
    assert "--policy.type=gvla --policy.pretrained_backbone=lerobot/pi05_base \\" in text
    assert "Fine-tuned from:** [lerobot/pi05_base]" in text


def test_rollout_example_fits_the_checkpoint_layout():
    policy = GVLAPolicy(make_config())
    cfg = policy.config
    cfg.trained_grippers = [{"platform": "franka_panda", "type": "parallel_jaw", "instance": "franka_hand"}]
    cfg.trained_layout = features_layout(
        {
            "observation.state": {"dtype": "float32", "shape": (8,), "names": None},
            "action": {"dtype": "float32", "shape": (7,), "names": None},
        }
    )
    running = gvla_card_section(cfg, checkpoint="me/eef").split("### Running it")[1].split("###")[0]
    # an eef-delta checkpoint: no LeRobot arm reports its state, so no arm is named as if it fitted
    assert "so101_follower" not in running and "--robot.type=<your robot type>" in running
    assert "SO-101 follower's state is its 6 `<joint>.pos` values" in running and "refused" in running
    assert "lerobot-eval --policy.path=me/eef --env.type=miga" in running
    assert "--env.grippers='[franka_hand]' --env.platforms='[franka_panda]'" in running

    so101 = {"dtype": "float32", "shape": (6,), "names": SO101_JOINTS}
    cfg.trained_layout = features_layout({"observation.state": so101, "action": so101})
    cfg.trained_grippers = [{"platform": "so101", "type": "parallel_jaw", "instance": "so101_jaw"}]
    running = gvla_card_section(cfg, checkpoint="me/so101").split("### Running it")[1].split("###")[0]
    assert "--robot.type=so101_follower --robot.port=/dev/ttyACM0" in running
    assert "refused" not in running and "lerobot-eval" not in running

    # joint positions of an arm LeRobot does not drive: the type is the user's to fill in
    cfg.trained_grippers = [{"platform": "ur5", "type": "parallel_jaw", "instance": "robotiq_2f85"}]
    running = gvla_card_section(cfg).split("### Running it")[1].split("###")[0]
    assert "--robot.type=<your robot type> --robot.port=<your robot port>" in running
