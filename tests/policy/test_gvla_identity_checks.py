"""Every place an (instance, type) pair or a vocabulary enters is cross-checked before any work.

fixed_gripper specs, dataset frames, a dataset's meta/miga.json cache and episodes table, the
checkpoint files (config.json vs the saved processor vs the weights), and the record of the
grippers a checkpoint was trained on.
"""

from __future__ import annotations

import json
import logging

import pyarrow as pa
import pyarrow.parquet as pq
import pytest
import torch
from gvla_helpers import make_config, make_dataset, make_policy, model_batch
from lerobot.processor import TransitionKey

from lerobot_gvla.processor_gvla import GVLAGripperProcessorStep, make_gvla_pre_post_processors
from lerobot_gvla.vocabulary import GripperVocabularyError
from miga_taxonomy import EPISODE_COLUMNS, default_taxonomy

SUCTION_AS_JAW = {"platform": "ur10", "type": "parallel_jaw", "instance": "ur10_suction_cup"}


# --- fixed_gripper: a type that contradicts its instance ------------------------------------------
def test_fixed_gripper_type_contradicting_its_instance_is_refused():
    pattern = r"fixed_gripper.*'ur10_suction_cup'.*'suction'.*not 'parallel_jaw'"
    with pytest.raises(GripperVocabularyError, match=pattern):
        make_config(fixed_gripper=SUCTION_AS_JAW)  # at parse time: the taxonomy knows the instance
    policy = make_policy()
    policy.config.fixed_gripper = SUCTION_AS_JAW  # set at deployment, past the config check
    batch = {k: v for k, v in model_batch(bsize=1).items() if not k.startswith("observation.gripper")}
    with pytest.raises(GripperVocabularyError, match=pattern):
        policy.predict_action_chunk(batch)
    vocab = policy.config.gripper_vocabulary
    with pytest.raises(GripperVocabularyError, match=pattern):
        GVLAGripperProcessorStep(
            model_vocabulary=vocab,
            instance_types=policy.config.gripper_instance_types,
            fixed_gripper=SUCTION_AS_JAW,
        )
    # the consistent spec is accepted
    ok = dict(SUCTION_AS_JAW, type="suction")
    make_config(fixed_gripper=ok)


def test_unknown_fixed_gripper_on_a_fresh_run_does_not_blame_a_checkpoint():
    spec = {"platform": "ur5", "type": "parallel_jaw", "instance": "mystery_hand"}
    with pytest.raises(GripperVocabularyError) as err:
        make_policy(fixed_gripper=spec)
    assert "checkpoint" not in str(err.value) and "taxonomy" in str(err.value), err.value


def test_batch_whose_type_contradicts_its_instance_is_refused():
    vocab = default_taxonomy().vocabulary()
    types = {n: default_taxonomy().type_of(n) for n in vocab["instance"]}
    step = GVLAGripperProcessorStep(model_vocabulary=vocab, instance_types=types)
    ids = {
        "observation.gripper.platform": torch.tensor([vocab["platform"].index("ur10")]),
        "observation.gripper.type": torch.tensor([vocab["type"].index("parallel_jaw")]),
        "observation.gripper.instance": torch.tensor([vocab["instance"].index("ur10_suction_cup")]),
    }
    transition = {TransitionKey.OBSERVATION: ids, TransitionKey.INFO: {"gripper_vocabulary": vocab}}
    with pytest.raises(GripperVocabularyError, match=r"'ur10_suction_cup'.*'parallel_jaw'.*'suction'"):
        step(transition)


# --- dataset frames and meta/miga.json --------------------------------------------------------------
def test_dataset_frames_whose_type_contradicts_the_instance_are_refused(tmp_path):
    from lerobot_gvla.modeling_gvla import GVLAPolicy

    # the suction cup's frames carry the parallel_jaw type id (miga.json and the taxonomy say suction)
    ds = make_dataset(
        tmp_path / "ds", episodes=3, frames=2, instance_types={"ur10_suction_cup": "parallel_jaw"}
    )
    pattern = r"dataset 'test/miga_tiny'.*'ur10_suction_cup'.*'parallel_jaw'.*'suction'"
    with pytest.raises(GripperVocabularyError, match=pattern):
        GVLAPolicy(make_config(), dataset_meta=ds.meta)


def _edit_miga_json(root, edit):
    path = root / "meta" / "miga.json"
    raw = json.loads(path.read_text())
    edit(raw)
    path.write_text(json.dumps(raw))


def test_miga_json_contradicting_the_features_or_the_taxonomy_is_refused(tmp_path):
    from lerobot.datasets import LeRobotDatasetMetadata

    root = tmp_path / "ds"
    make_dataset(root, episodes=2, frames=2)
    meta = LeRobotDatasetMetadata("test/miga_tiny", root=root)
    make_config().resolve_vocabulary(meta)  # consistent: fine

    _edit_miga_json(root, lambda raw: raw["vocabulary"]["instance"].reverse())
    with pytest.raises(
        GripperVocabularyError, match=r"vocabulary cached in meta/miga\.json differs.*features.*miga-repair"
    ):
        make_config().resolve_vocabulary(meta)
    _edit_miga_json(root, lambda raw: raw["vocabulary"]["instance"].reverse())

    def wrong_type(raw):
        raw["gripper_instances"]["ur10_suction_cup"]["type"] = "parallel_jaw"

    _edit_miga_json(root, wrong_type)
    with pytest.raises(
        GripperVocabularyError, match=r"miga\.json.*'ur10_suction_cup'.*'parallel_jaw'.*taxonomy.*'suction'"
    ):
        make_config().resolve_vocabulary(meta)

    # a dataset that a LeRobot tool left without miga.json still trains
    (root / "meta" / "miga.json").unlink()
    cfg = make_config()
    cfg.resolve_vocabulary(meta)
    assert cfg.dataset_gripper_vocabulary == default_taxonomy().vocabulary()


def test_episodes_table_contradicting_the_instance_type_is_refused(tmp_path):
    from lerobot.datasets import LeRobotDatasetMetadata

    root = tmp_path / "ds"
    make_dataset(root, episodes=2, frames=2)
    for path in sorted((root / "meta" / "episodes").rglob("*.parquet")):
        table = pq.read_table(path)
        table = table.append_column(EPISODE_COLUMNS["type"], pa.array(["parallel_jaw"] * table.num_rows))
        pq.write_table(table, path)
    meta = LeRobotDatasetMetadata("test/miga_tiny", root=root)
    with pytest.raises(
        GripperVocabularyError, match=r"episode 1.*'ur10_suction_cup'.*'parallel_jaw'.*'suction'"
    ):
        make_config().resolve_vocabulary(meta)


def test_frames_contradicting_the_episodes_table_are_refused(tmp_path):
    """Episode 0's frames relabelled as another instance of the same type (so no type check fires)."""
    from lerobot.datasets import LeRobotDatasetMetadata

    root = tmp_path / "ds"
    make_dataset(root, episodes=2, frames=2)
    meta = LeRobotDatasetMetadata("test/miga_tiny", root=root)
    make_config().resolve_vocabulary(meta)  # consistent: accepted
    vocab = default_taxonomy().vocabulary()
    other = vocab["instance"].index("robotiq_2f85")  # a parallel jaw, like episode 0's franka_hand
    for path in sorted((root / "data").rglob("*.parquet")):
        table = pq.read_table(path)
        column = table.column("observation.gripper.instance").to_pylist()
        episodes = table.column("episode_index").to_pylist()
        fixed = [other if ep == 0 else ids for ep, ids in zip(episodes, column, strict=True)]
        index = table.schema.get_field_index("observation.gripper.instance")
        table = table.set_column(
            index, table.schema.field(index), pa.array(fixed, table.schema.field(index).type)
        )
        pq.write_table(table, path)
    meta = LeRobotDatasetMetadata("test/miga_tiny", root=root)
    with pytest.raises(
        GripperVocabularyError,
        match=r"2 frame\(s\) of episode 0 carry the gripper instance 'robotiq_2f85'.*used 'franka_hand'",
    ):
        make_config().resolve_vocabulary(meta)


def test_training_records_the_grippers_of_the_dataset(tmp_path):
    ds = make_dataset(tmp_path / "ds", episodes=3, frames=2)
    cfg = make_config()
    cfg.resolve_vocabulary(ds.meta)
    assert cfg.trained_grippers == [
        {"platform": "franka_panda", "type": "parallel_jaw", "instance": "franka_hand"},
        {"platform": "ur10", "type": "suction", "instance": "ur10_suction_cup"},
        {"platform": "ur5", "type": "three_finger", "instance": "robotiq_3f"},
    ]


def test_dataset_without_gripper_ids_needs_a_fixed_gripper(tmp_path):
    from lerobot.datasets import LeRobotDataset

    from lerobot_gvla.modeling_gvla import GVLAPolicy

    src = make_dataset(tmp_path / "ds", episodes=1, frames=2)
    features = {k: v for k, v in src.meta.features.items() if not k.startswith("observation.gripper")}
    features = {
        k: v
        for k, v in features.items()
        if k not in ("timestamp", "frame_index", "episode_index", "index", "task_index")
    }
    ds = LeRobotDataset.create(
        "test/plain", fps=10, features=features, root=tmp_path / "plain", use_videos=False
    )
    item = src[0]
    frame = {
        k: item[k].numpy()
        if k not in ("observation.images.front", "observation.images.wrist")
        else (item[k].permute(1, 2, 0).numpy() * 255).astype("uint8")
        for k in features
    }
    frame["task"] = "pick"
    ds.add_frame(frame)
    ds.save_episode()
    ds.finalize()
    with pytest.raises(
        GripperVocabularyError, match=r"dataset 'test/plain'.*no observation\.gripper.*fixed_gripper"
    ):
        GVLAPolicy(make_config(), dataset_meta=ds.meta)
    GVLAPolicy(make_config(fixed_gripper=dict(SUCTION_AS_JAW, type="suction")), dataset_meta=ds.meta)


# --- unseen grippers at evaluation -----------------------------------------------------------------
def _env_transition(vocab, platform, gtype, instance):
    ids = {
        "observation.gripper.platform": torch.tensor([[vocab["platform"].index(platform)]]),
        "observation.gripper.type": torch.tensor([[vocab["type"].index(gtype)]]),
        "observation.gripper.instance": torch.tensor([[vocab["instance"].index(instance)]]),
    }
    return {TransitionKey.OBSERVATION: ids, TransitionKey.INFO: {"gripper_vocabulary": vocab}}


def test_unseen_gripper_is_named_once_with_what_will_be_used(tmp_path, caplog):
    ds = make_dataset(tmp_path / "ds", episodes=3, frames=2)
    cfg = make_config()
    pre, _ = make_gvla_pre_post_processors(cfg, dataset_stats=ds.meta.stats, dataset_meta=ds.meta)
    step = next(s for s in pre.steps if isinstance(s, GVLAGripperProcessorStep))
    assert step.trained_grippers == cfg.trained_grippers
    env_vocab = default_taxonomy().vocabulary()
    with caplog.at_level(logging.WARNING):
        step(_env_transition(env_vocab, "franka_panda", "parallel_jaw", "franka_hand"))  # trained on
        assert not [r for r in caplog.records if "never trained" in r.getMessage()]
        for _ in range(2):
            step(_env_transition(env_vocab, "franka_panda", "parallel_jaw", "robotiq_2f85"))
            step(_env_transition(env_vocab, "ur10", "parallel_jaw", "franka_hand"))
    warnings = [r.getMessage() for r in caplog.records if "never trained" in r.getMessage()]
    assert len(warnings) == 2, warnings  # once per unseen gripper
    assert "instance 'robotiq_2f85'" in warnings[0] and "parallel_jaw" in warnings[0]
    assert "type's prompt P(g)" in warnings[0] and "pool" in warnings[0]
    assert "platform 'ur10'" in warnings[1]


def test_unknown_type_is_refused_listing_the_known(tmp_path):
    vocab = default_taxonomy().vocabulary()
    model = {k: list(v) for k, v in vocab.items()}
    model["type"].remove("soft")
    model["instance"] = [n for n in model["instance"] if default_taxonomy().type_of(n) != "soft"]
    types = {n: default_taxonomy().type_of(n) for n in model["instance"]}
    step = GVLAGripperProcessorStep(model_vocabulary=model, instance_types=types)
    soft = next(n for n in vocab["instance"] if default_taxonomy().type_of(n) == "soft")
    with pytest.raises(GripperVocabularyError) as err:
        step(_env_transition(vocab, "franka_panda", "soft", soft))
    message = str(err.value)
    assert "\n" not in message and "'soft'" in message and "parallel_jaw" in message, message


# --- checkpoint files cross-checked at load --------------------------------------------------------
def _save_checkpoint(tmp_path):
    ds = make_dataset(tmp_path / "ds", episodes=3, frames=2)
    policy = make_policy()
    pre, post = make_gvla_pre_post_processors(
        policy.config, dataset_stats=ds.meta.stats, dataset_meta=ds.meta
    )
    ckpt = tmp_path / "ckpt"
    policy.save_pretrained(ckpt)
    pre.save_pretrained(ckpt)
    post.save_pretrained(ckpt)
    return ckpt


def _edit_config(ckpt, edit):
    path = ckpt / "config.json"
    raw = json.loads(path.read_text())
    edit(raw)
    path.write_text(json.dumps(raw))


def test_reordered_config_vocabulary_is_refused_at_load(tmp_path):
    from lerobot_gvla.modeling_gvla import GVLAPolicy

    ckpt = _save_checkpoint(tmp_path)
    GVLAPolicy.from_pretrained(ckpt)  # consistent: loads
    _edit_config(ckpt, lambda raw: raw["gripper_vocabulary"]["instance"].reverse())
    with pytest.raises(GripperVocabularyError, match=r"config\.json.*policy_preprocessor\.json"):
        GVLAPolicy.from_pretrained(ckpt)


def test_dropped_vocabulary_entry_names_the_entry(tmp_path):
    from lerobot_gvla.modeling_gvla import GVLAPolicy

    ckpt = _save_checkpoint(tmp_path)

    def drop(raw):
        raw["gripper_vocabulary"]["instance"].remove("robotiq_2f85")

    _edit_config(ckpt, drop)
    with pytest.raises(GripperVocabularyError, match=r"'robotiq_2f85'"):
        GVLAPolicy.from_pretrained(ckpt)
    # dropped from both files: the weights still have the row; named, not a torch size mismatch
    path = ckpt / "policy_preprocessor.json"
    raw = json.loads(path.read_text())
    for step in raw["steps"]:
        if step.get("registry_name") == "gvla_gripper_processor":
            step["config"]["model_vocabulary"]["instance"].remove("robotiq_2f85")
    path.write_text(json.dumps(raw))
    n = len(default_taxonomy().instance_names)  # the checkpoint's vocabulary is the whole taxonomy
    with pytest.raises(
        GripperVocabularyError, match=rf"model\.safetensors.*{n} instance.*config\.json.*{n - 1}"
    ):
        GVLAPolicy.from_pretrained(ckpt)
