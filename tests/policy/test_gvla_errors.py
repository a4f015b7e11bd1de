"""Clear errors for unknown grippers and mismatched vocabularies; safe degenerate statistics."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from gvla_helpers import make_config, make_dataset, make_policy, model_batch
from lerobot.processor import TransitionKey

from lerobot_gvla.processor_gvla import (
    GVLAGripperProcessorStep,
    make_gvla_pre_post_processors,
    sanitize_stats,
)
from lerobot_gvla.vocabulary import GripperVocabularyError
from miga_taxonomy import default_taxonomy


def test_unknown_fixed_gripper_lists_known_names():
    with pytest.raises(
        GripperVocabularyError, match=r"fixed_gripper.*'mystery_hand'.*known instances: .*franka_hand"
    ):
        make_policy(fixed_gripper={"platform": "ur5", "type": "parallel_jaw", "instance": "mystery_hand"})


def test_dataset_with_unknown_gripper_gives_clear_error(tmp_path):
    vocab = default_taxonomy().vocabulary()
    vocab["instance"].append("mystery_hand")
    ds = make_dataset(
        tmp_path / "ds",
        vocabulary=vocab,
        grippers=[("ur5", "franka_hand")],
        episodes=1,
        frames=2,
        instance_types={"mystery_hand": "parallel_jaw"},
    )
    cfg = make_config()
    cfg.resolve_vocabulary()  # a checkpoint that only knows the taxonomy
    with pytest.raises(GripperVocabularyError, match=r"mystery_hand.*known instances.*adapt_instances"):
        cfg.resolve_vocabulary(ds.meta)
    # a fresh config takes the dataset's extra instance with the type its miga.json gives
    fresh = make_config()
    fresh.resolve_vocabulary(ds.meta)
    assert fresh.gripper_vocabulary["instance"][-1] == "mystery_hand"
    assert fresh.gripper_instance_types["mystery_hand"] == "parallel_jaw"


def test_unknown_name_without_miga_description_is_named(tmp_path):
    vocab = default_taxonomy().vocabulary()
    vocab["instance"].append("mystery_hand")
    ds = make_dataset(
        tmp_path / "ds",
        vocabulary=vocab,
        grippers=[("ur5", "franka_hand")],
        episodes=1,
        frames=2,
        write_miga_json=False,
    )
    with pytest.raises(GripperVocabularyError, match=r"test/miga_tiny.*'mystery_hand'.*miga.json"):
        make_config().resolve_vocabulary(ds.meta)


def test_dataset_with_gripper_ids_but_no_vocabulary_is_refused_before_training(tmp_path):
    """A MiGA 1.x or hand-edited dataset: ids in the frames, no vocabulary in the features' names."""
    from lerobot_gvla.modeling_gvla import GVLAPolicy

    ds = make_dataset(tmp_path / "ds", vocabulary_in_features=False, episodes=1, frames=2)
    pattern = r"dataset 'test/miga_tiny'.*observation\.gripper\.platform.*no vocabulary.*miga-repair"
    with pytest.raises(GripperVocabularyError, match=pattern):
        GVLAPolicy(make_config(), dataset_meta=ds.meta)
    # the miga.json that would have told the order is not read in its place: still refused
    assert (tmp_path / "ds" / "meta" / "miga.json").is_file()
    with pytest.raises(GripperVocabularyError, match="miga-repair"):
        make_gvla_pre_post_processors(make_config(), dataset_stats=ds.meta.stats, dataset_meta=ds.meta)
    # the gripper-agnostic backbone does not read the ids, so it trains on such a dataset
    make_config(gripper_tokenizer="none").resolve_vocabulary(ds.meta)


def test_dataset_ids_outside_their_vocabulary_are_refused(tmp_path):
    from miga_taxonomy import GRIPPER_KEYS

    ds = make_dataset(tmp_path / "ds", episodes=1, frames=2)
    key = GRIPPER_KEYS["instance"]
    ds.meta.stats[key]["max"] = np.array([99])
    with pytest.raises(GripperVocabularyError, match=r"observation\.gripper\.instance.*99.*miga-repair"):
        make_config().resolve_vocabulary(ds.meta)


def test_checkpoint_reused_on_a_dataset_with_another_vocabulary(tmp_path):
    from lerobot_gvla.modeling_gvla import GVLAPolicy

    policy = make_policy()
    policy.save_pretrained(tmp_path / "ckpt")
    vocab = default_taxonomy().vocabulary()
    shuffled = {k: list(reversed(v)) for k, v in vocab.items()}
    ds = make_dataset(tmp_path / "ds", vocabulary=shuffled, episodes=1, frames=2)
    with pytest.raises(GripperVocabularyError, match="init_from"):
        GVLAPolicy.from_pretrained(tmp_path / "ckpt", dataset_meta=ds.meta)
    from lerobot.configs import PreTrainedConfig

    cfg = PreTrainedConfig.from_pretrained(tmp_path / "ckpt")
    cfg.adapt_instances = ["new_jaw:parallel_jaw"]
    with pytest.raises(GripperVocabularyError, match="init_from"):
        GVLAPolicy.from_pretrained(tmp_path / "ckpt", config=cfg)


def test_adapt_instance_of_unknown_type():
    with pytest.raises(GripperVocabularyError, match="known types only"):
        make_policy(adapt_instances=["blob:tentacle"])
    with pytest.raises(GripperVocabularyError, match="type of new gripper instance"):
        make_policy(adapt_instances=["blob"])


def _live(obs, vocab=None):
    info = {"gripper_vocabulary": vocab} if vocab is not None else {}
    return {TransitionKey.OBSERVATION: dict(obs), TransitionKey.INFO: info}


def test_step_rejects_out_of_range_and_partial_ids():
    vocab = default_taxonomy().vocabulary()
    step = GVLAGripperProcessorStep(model_vocabulary=vocab)
    obs = {k: v for k, v in model_batch(bsize=1).items() if k.startswith("observation.gripper")}
    bad = dict(obs, **{"observation.gripper.instance": torch.tensor([99])})
    with pytest.raises(GripperVocabularyError, match="index .99. outside the declared vocabulary"):
        step(_live(bad, vocab))
    partial = {k: v for k, v in obs.items() if not k.endswith("type")}
    with pytest.raises(GripperVocabularyError, match="missing"):
        step(_live(partial, vocab))
    # no gripper and no fixed one in the step: left to the policy's --policy.fixed_gripper
    empty = {TransitionKey.OBSERVATION: {"observation.state": torch.zeros(1, 8)}}
    assert "observation.gripper.type" not in step(empty)[TransitionKey.OBSERVATION]
    # names the checkpoint does not know, coming from a dataset vocabulary
    source = {k: list(v) for k, v in vocab.items()}
    source["instance"][0] = "mystery_hand"
    step = GVLAGripperProcessorStep(model_vocabulary=vocab, source_vocabulary=source)
    with pytest.raises(GripperVocabularyError, match=r"'mystery_hand'.*known instances"):
        step(
            {
                TransitionKey.OBSERVATION: dict(obs, **{"observation.gripper.instance": torch.tensor([0])}),
                TransitionKey.COMPLEMENTARY_DATA: {"episode_index": torch.tensor([0])},
            }
        )


def test_step_never_guesses_a_vocabulary():
    """Ids whose source declares no vocabulary are refused, never read in taxonomy order."""
    vocab = default_taxonomy().vocabulary()
    obs = {k: v for k, v in model_batch(bsize=1).items() if k.startswith("observation.gripper")}
    step = GVLAGripperProcessorStep(model_vocabulary=vocab)
    with pytest.raises(GripperVocabularyError, match=r"live batch.*declares no vocabulary.*live_vocabulary"):
        step({TransitionKey.OBSERVATION: dict(obs)})
    dataset_batch = {
        TransitionKey.OBSERVATION: dict(obs),
        TransitionKey.COMPLEMENTARY_DATA: {"episode_index": torch.tensor([0])},
    }
    with pytest.raises(GripperVocabularyError, match="dataset batch.*without a dataset vocabulary"):
        step(dataset_batch)
    # a declared vocabulary in another order is read by name
    reversed_vocab = {k: list(reversed(v)) for k, v in vocab.items()}
    ids = {f"observation.gripper.{lv}": torch.tensor([0]) for lv in ("platform", "type", "instance")}
    out = step(_live(ids, reversed_vocab))[TransitionKey.OBSERVATION]
    assert vocab["instance"][out["observation.gripper.instance"].item()] == vocab["instance"][-1]
    # an explicit live_vocabulary (a deployment) serves batches that declare none
    step = GVLAGripperProcessorStep(model_vocabulary=vocab, live_vocabulary=reversed_vocab)
    out = step({TransitionKey.OBSERVATION: dict(ids)})[TransitionKey.OBSERVATION]
    assert vocab["platform"][out["observation.gripper.platform"].item()] == vocab["platform"][-1]


def test_policy_without_gripper_in_batch_uses_its_fixed_gripper_or_says_so():
    policy = make_policy()
    batch = {k: v for k, v in model_batch(bsize=1).items() if not k.startswith("observation.gripper")}
    with pytest.raises(GripperVocabularyError, match=r"preprocessor.*fixed_gripper"):
        policy.predict_action_chunk(batch)
    spec = {"platform": "ur10", "type": "suction", "instance": "ur10_suction_cup"}
    policy.config.fixed_gripper = spec  # as --policy.fixed_gripper at deployment
    noise = torch.randn(1, 4, policy.config.max_action_dim)
    explicit = model_batch(bsize=1, grippers=[("ur10", "ur10_suction_cup")])
    assert torch.equal(
        policy.predict_action_chunk(batch, noise=noise), policy.predict_action_chunk(explicit, noise=noise)
    )


def test_sanitize_binary_suction_command():
    stats = {
        "action": {
            "q01": np.array([-1.0, 0.0, 5.0]),
            "q99": np.array([-1.0, 2.0, 5.0]),
            "min": np.array([-1.0, -0.5, 5.0]),
            "max": np.array([1.0, 2.5, 5.0]),
            "mean": np.array([-0.98, 1.0, 5.0]),
            "std": np.array([0.2, 0.5, 0.0]),
        }
    }
    safe = sanitize_stats(stats)
    assert safe["action"]["q01"].tolist() == [-1.0, 0.0, 4.0]
    assert safe["action"]["q99"].tolist() == [1.0, 2.0, 6.0]
    assert safe["action"]["std"].tolist() == [0.2, 0.5, 1.0]
    assert stats["action"]["q01"].tolist() == [-1.0, 0.0, 5.0]  # the input is not modified


def test_degenerate_stats_do_not_blow_up_inputs(tmp_path):
    from lerobot.datasets import LeRobotDataset

    make_dataset(tmp_path / "ds")
    ds = LeRobotDataset("test/miga_tiny", root=tmp_path / "ds")
    assert ds.meta.stats["action"]["q01"][6] == ds.meta.stats["action"]["q99"][6]  # suction never on
    policy = make_policy()
    pre, post = make_gvla_pre_post_processors(
        policy.config, dataset_stats=ds.meta.stats, dataset_meta=ds.meta
    )
    item = ds[0]
    raw = {k: (v[None] if isinstance(v, torch.Tensor) else [v]) for k, v in item.items()}
    raw["action"] = raw["action"].clone()
    raw["action"][0, 6] = 1.0  # the suction switched on for once
    out = pre(raw)
    assert out["action"].abs().max() < 10
    assert out["observation.state"].abs().max() < 10
    assert torch.allclose(post(out["action"]), raw["action"], atol=1e-5)


def test_dataset_batches_use_the_dataset_vocabulary_live_batches_the_declared_one(tmp_path):
    """A dataset that lists only its grippers (its own order) next to an env that declares its own."""
    tax = default_taxonomy()
    local = {
        "platform": ["ur10", "franka_panda"],
        "type": ["suction", "parallel_jaw"],
        "instance": ["ur10_suction_cup", "franka_hand"],
    }
    ds = make_dataset(
        tmp_path / "ds",
        vocabulary=local,
        grippers=[("ur10", "ur10_suction_cup"), ("franka_panda", "franka_hand")],
        episodes=2,
        frames=2,
    )
    policy = make_policy()
    pre, _ = make_gvla_pre_post_processors(policy.config, dataset_stats=ds.meta.stats, dataset_meta=ds.meta)
    assert policy.config.dataset_gripper_vocabulary == local
    model_vocab = policy.config.gripper_vocabulary
    step = next(s for s in pre.steps if isinstance(s, GVLAGripperProcessorStep))
    ids = {
        "observation.gripper.platform": torch.tensor([[0]]),
        "observation.gripper.type": torch.tensor([[0]]),
        "observation.gripper.instance": torch.tensor([[0]]),
    }
    from_dataset = step(
        {
            TransitionKey.OBSERVATION: dict(ids),
            TransitionKey.COMPLEMENTARY_DATA: {"episode_index": torch.tensor([0])},
        }
    )
    live = step(
        {
            TransitionKey.OBSERVATION: dict(ids),
            TransitionKey.COMPLEMENTARY_DATA: {"task": ["x"]},
            TransitionKey.INFO: {"gripper_vocabulary": tax.vocabulary()},
        }
    )
    instance = "observation.gripper.instance"
    assert (
        model_vocab["instance"][from_dataset[TransitionKey.OBSERVATION][instance].item()]
        == "ur10_suction_cup"
    )
    assert model_vocab["instance"][live[TransitionKey.OBSERVATION][instance].item()] == tax.instance_names[0]
