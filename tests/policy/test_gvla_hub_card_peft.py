"""The gvla checkpoint as a LeRobot user meets it: its model card, its gripper on a robot whose
observations carry none (filled from a single-gripper dataset), and LeRobot's PEFT / LoRA path."""

from __future__ import annotations

import dataclasses
import importlib.util

import pytest
import torch
import yaml
from gvla_helpers import make_config, make_dataset, model_batch
from lerobot.configs.default import PeftConfig
from lerobot.policies.factory import make_pre_post_processors
from lerobot.utils.constants import ACTION

from lerobot_gvla.layouts import features_layout
from lerobot_gvla.model_card import gvla_card_section, gvla_model_card, random_weights_warning
from lerobot_gvla.modeling_gvla import GRIPPER_MODULES, GVLAPolicy
from lerobot_gvla.processor_gvla import make_gvla_pre_post_processors
from lerobot_gvla.vocabulary import GripperVocabularyError

UR5_3F = {"platform": "ur5", "type": "three_finger", "instance": "robotiq_3f"}


def _frame_batch(ds, index: int) -> dict:
    item = ds[index]
    batch = {k: (v if isinstance(v, str) else torch.as_tensor(v)[None]) for k, v in item.items()}
    batch["task"] = [item["task"]]
    batch[ACTION] = batch[ACTION][:, None].repeat(1, 4, 1)
    return batch


def _robot_observation(batch: dict) -> dict:
    """What a robot gives the policy: cameras, state and the task; no gripper keys, no dataset index."""
    return {
        k: v
        for k, v in batch.items()
        if k.startswith("observation.images") or k in ("observation.state", "task")
    }


def _trained_looking(policy) -> None:
    with torch.no_grad():  # adapters away from zero so that the gripper changes the actions
        for moa in policy.moa.values():
            moa.gripper_adapters.up_weight.normal_(std=0.5)
            moa.platform_adapters.up_weight.normal_(std=0.5)


def test_single_gripper_dataset_stores_its_gripper_in_the_checkpoint(tmp_path):
    ds = make_dataset(tmp_path / "ds", grippers=[("ur5", "robotiq_3f")], episodes=2)
    torch.manual_seed(0)
    policy = GVLAPolicy(make_config(), dataset_meta=ds.meta)
    assert policy.config.fixed_gripper == {
        "platform": "ur5",
        "type": UR5_3F["type"],
        "instance": "robotiq_3f",
    }
    _trained_looking(policy)
    pre, post = make_gvla_pre_post_processors(
        policy.config, dataset_stats=ds.meta.stats, dataset_meta=ds.meta
    )
    out = tmp_path / "ckpt"
    policy.save_pretrained(out)
    pre.save_pretrained(out)
    post.save_pretrained(out)

    loaded = GVLAPolicy.from_pretrained(out)
    pre2, post2 = make_pre_post_processors(loaded.config, pretrained_path=str(out))
    recorded = _frame_batch(ds, 0)
    noise = torch.randn(1, 4, loaded.config.max_action_dim)
    with_ids = post2(loaded.predict_action_chunk(pre2(dict(recorded)), noise=noise))
    robot = post2(loaded.predict_action_chunk(pre2(_robot_observation(recorded)), noise=noise))
    assert torch.equal(robot, with_ids)  # no flag: the checkpoint knows its gripper

    # another gripper gives other actions, so the equality above is the gripper's doing
    other = {"platform": "ur10", "type": "suction", "instance": "ur10_suction_cup"}
    batch = pre2(_robot_observation(recorded))
    vocab = loaded.config.gripper_vocabulary
    for level, name in other.items():
        batch[f"observation.gripper.{level}"] = torch.tensor([vocab[level].index(name)])
    assert not torch.allclose(post2(loaded.predict_action_chunk(batch, noise=noise)), robot)

    card = (out / "README.md").read_text()
    assert "robotiq_3f" in card.split("### Trained grippers")[1] and "no extra flag is needed" in card


def test_multi_gripper_dataset_leaves_no_fixed_gripper(tmp_path):
    ds = make_dataset(tmp_path / "ds")  # three grippers
    policy = GVLAPolicy(make_config(), dataset_meta=ds.meta)
    assert policy.config.fixed_gripper is None
    robot = _robot_observation(_frame_batch(ds, 0))
    pre, _ = make_gvla_pre_post_processors(policy.config, dataset_stats=ds.meta.stats, dataset_meta=ds.meta)
    with pytest.raises(GripperVocabularyError, match="fixed_gripper"):
        policy.predict_action_chunk(pre(robot))
    # a user-given fixed gripper is kept on a single-gripper dataset of another gripper
    single = make_dataset(tmp_path / "one", grippers=[("ur5", "robotiq_3f")], episodes=1, repo_id="test/one")
    user = {"platform": "ur10", "type": "suction", "instance": "ur10_suction_cup"}
    cfg = make_config(fixed_gripper=dict(user))
    GVLAPolicy(cfg, dataset_meta=single.meta)
    assert cfg.fixed_gripper == user and not cfg.fixed_gripper_from_dataset


def test_model_card_names_base_model_vocabulary_cameras_and_commands(tmp_path):
    ds = make_dataset(tmp_path / "ds", grippers=[("ur5", "robotiq_3f")], episodes=1)
    cfg = make_config()
    del cfg.input_features["observation.images.wrist"]  # a stream of the dataset the policy does not read
    policy = GVLAPolicy(cfg, dataset_meta=ds.meta)
    policy.config.pretrained_backbone = "lerobot/pi05_base"  # as the run that started from it records
    card = str(gvla_model_card(policy, "someone/my_miga", dataset_meta=ds.meta, checkpoint="someone/my_gvla"))
    meta = yaml.safe_load(card.split("---")[1])
    # the dataset the policy was built with (recorded in its config), then the push's
    assert meta["base_model"] == "lerobot/pi05_base"
    assert meta["datasets"] == ["test/miga_tiny", "someone/my_miga"]
    assert "gvla" in meta["tags"] and meta["library_name"] == "lerobot"
    assert "Fine-tuned from:** [lerobot/pi05_base]" in card
    section = card.split("## GVLA")[1]
    assert "`observation.images.front`" in section and "not read: `observation.images.wrist`" in section
    assert "robotiq_3f (three_finger)" in section  # the vocabulary with each instance's type
    assert "lerobot-rollout --strategy.type=base" in section and "--policy.path=someone/my_gvla" in section
    assert "{ front: {type: opencv, index_or_path: 0" in section and "wrist: {" not in section
    assert "lerobot-train --policy.path=someone/my_gvla --dataset.repo_id=someone/my_miga" in section
    assert "Warning" not in section


def test_model_card_states_the_trained_layout(tmp_path):
    ds = make_dataset(tmp_path / "ds", grippers=[("ur5", "robotiq_3f")], episodes=1)
    policy = GVLAPolicy(make_config(), dataset_meta=ds.meta)  # training records the dataset's layout
    layout = str(gvla_model_card(policy, None)).split("### Action / state layout")[1].split("###")[0]
    assert "**state** (`observation.state`): `miga_eef8`, 8-D" in layout
    assert "**action**: `miga_eef_delta7`, 7-D" in layout
    assert "--policy.init_from=<this checkpoint>" in layout
    running = str(gvla_model_card(policy, None)).split("### Running it")[1]
    assert "state layout is `miga_eef8` (8-D)" in running and "--env.type=miga" in running

    joints = [f"{j}.pos" for j in ("shoulder_pan", "shoulder_lift", "elbow_flex", "wrist_flex", "wrist_roll")]
    so101 = {
        "observation.state": {"dtype": "float32", "shape": (6,), "names": [*joints, "gripper.pos"]},
        "action": {"dtype": "float32", "shape": (6,), "names": [*joints, "gripper.pos"]},
    }
    policy.config.trained_layout = features_layout(so101)  # as a run on an SO-101 recording records
    layout = gvla_card_section(policy.config).split("### Action / state layout")[1].split("###")[0]
    assert (
        "**state** (`observation.state`): `joint_pos`, 6-D: `shoulder_pan.pos`, `shoulder_lift.pos`" in layout
    )
    assert "`wrist_roll.pos`, `gripper.pos`" in layout and "miga_eef" not in layout
    assert "state layout is" not in gvla_card_section(policy.config)  # an arm's layout: the rollout fits

    many = [f"j{i}" for i in range(20)]
    policy.config.trained_layout = features_layout(
        {"observation.state": {"dtype": "float32", "shape": (20,), "names": many}}
    )
    layout = gvla_card_section(policy.config).split("### Action / state layout")[1].split("###")[0]
    assert "`native`, 20-D (20 names, see `trained_layout` in config.json)" in layout and "`j3`" not in layout

    policy.config.trained_layout = None  # a checkpoint from before layouts were recorded
    layout = gvla_card_section(policy.config).split("### Action / state layout")[1].split("###")[0]
    assert "Not recorded" in layout and "8-D" not in layout


def test_random_weights_warning():
    assert random_weights_warning(make_config()) is None  # tiny: random weights are the point
    full = dataclasses.replace(make_config(), backbone_size="full")
    assert "random weights" in random_weights_warning(full)
    assert random_weights_warning(dataclasses.replace(full, pretrained_backbone="lerobot/pi05_base")) is None
    assert random_weights_warning(dataclasses.replace(full, init_from_applied=True, init_from="x/y")) is None
    policy = GVLAPolicy(make_config())
    policy.config.backbone_size = "full"  # the card of a full model saved without any start weights
    assert "> **Warning:** backbone_size='full'" in str(gvla_model_card(policy, None))


@pytest.mark.skipif(
    importlib.util.find_spec("peft") is None, reason="peft is not installed (pip install 'lerobot[peft]')"
)
def test_peft_lora_fine_tunes_with_gripper_components_fully_trainable(tmp_path):
    torch.manual_seed(0)
    base = GVLAPolicy(make_config())
    base.save_pretrained(tmp_path / "base")
    policy = GVLAPolicy.from_pretrained(tmp_path / "base")
    policy.config.pretrained_path = tmp_path / "base"  # what --policy.path sets
    # exactly LeRobot's --peft path: the CLI dataclass as a dict of overrides
    peft_model = policy.wrap_with_peft(peft_cli_overrides=dataclasses.asdict(PeftConfig(r=4)))
    trainable = {n for n, p in peft_model.named_parameters() if p.requires_grad}
    assert any("lora_A" in n and "gemma_expert" in n and "q_proj" in n for n in trainable)
    assert any("lora_A" in n and "action_in_proj" in n for n in trainable)
    assert not any(
        "gemma_expert" in n and "mlp" in n for n in trainable
    )  # the rest of the backbone is frozen
    for module in GRIPPER_MODULES:  # every gripper parameter has a trainable full copy
        names = [n for n, _ in getattr(policy, module).named_parameters() if "original_module" in n]
        assert names, module
        assert all(
            n.replace("original_module", "modules_to_save.default")
            in {x.split(f"{module}.", 1)[1] for x in trainable if f"{module}." in x}
            for n in names
        ), module

    opt = torch.optim.AdamW([p for p in peft_model.parameters() if p.requires_grad], lr=1e-2)
    before = {n: p.detach().clone() for n, p in peft_model.named_parameters() if p.requires_grad}
    peft_model.train()
    for step in range(3):
        loss, _ = peft_model.forward(model_batch(bsize=2, seed=step))
        assert torch.isfinite(loss)
        opt.zero_grad()
        loss.backward()
        opt.step()
    changed = {
        n for n, p in peft_model.named_parameters() if p.requires_grad and not torch.equal(p, before[n])
    }
    for module in GRIPPER_MODULES:  # the copies the forward uses are the ones that learn
        assert any(f"{module}." in n and "modules_to_save" in n for n in changed), module
    assert any("lora_B" in n for n in changed)
