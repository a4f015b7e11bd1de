"""Save -> load round trip of policy and processors; gripper identity through the processor."""

from __future__ import annotations

import torch
from gvla_helpers import DEFAULT_GRIPPERS, make_dataset, make_policy
from lerobot.policies.factory import make_pre_post_processors
from lerobot.utils.constants import ACTION

from lerobot_gvla.modeling_gvla import GVLAPolicy
from lerobot_gvla.processor_gvla import make_gvla_pre_post_processors


def _raw_batch(ds, indices):
    items = [ds[i] for i in indices]
    batch = {}
    for key in items[0]:
        values = [it[key] for it in items]
        batch[key] = (
            values if isinstance(values[0], str) else torch.stack([torch.as_tensor(v) for v in values])
        )
    batch[ACTION] = batch[ACTION][:, None].repeat(1, 4, 1)
    return batch


def test_round_trip_bit_exact_with_processors(tmp_path):
    from lerobot.datasets import LeRobotDataset

    make_dataset(tmp_path / "ds")
    ds = LeRobotDataset("test/miga_tiny", root=tmp_path / "ds")
    policy = make_policy()
    policy.config.fixed_gripper = None
    with torch.no_grad():  # trained-looking adapters so that the gripper changes the actions
        for moa in policy.moa.values():
            moa.gripper_adapters.up_weight.normal_(std=0.5)
            moa.platform_adapters.up_weight.normal_(std=0.5)
    pre, post = make_gvla_pre_post_processors(
        policy.config, dataset_stats=ds.meta.stats, dataset_meta=ds.meta
    )

    # two different grippers: frame 0 (episode 0, franka hand) and frame 6 (episode 1, suction cup)
    raw = _raw_batch(ds, [0, 6])
    assert raw["observation.gripper.instance"].tolist() != [0, 0]
    batch = pre(raw)
    noise = torch.randn(2, 4, policy.config.max_action_dim)
    actions = post(policy.predict_action_chunk(batch, noise=noise))
    single = [pre(_raw_batch(ds, [i])) for i in (0, 6)]
    per_gripper = [policy.predict_action_chunk(b, noise=noise[:1]) for b in single]
    assert not torch.allclose(per_gripper[0], per_gripper[1])
    policy.train()
    torch.manual_seed(0)
    loss, _ = policy.forward(batch)

    out = tmp_path / "ckpt"
    policy.save_pretrained(out)
    pre.save_pretrained(out)
    post.save_pretrained(out)

    loaded = GVLAPolicy.from_pretrained(out)
    pre2, post2 = make_pre_post_processors(loaded.config, pretrained_path=str(out))
    batch2 = pre2(_raw_batch(ds, [0, 6]))
    for key, value in batch.items():
        if isinstance(value, torch.Tensor):
            assert torch.equal(value, batch2[key]), key
    assert torch.equal(post2(loaded.predict_action_chunk(batch2, noise=noise)), actions)
    for b, expected in zip((0, 6), per_gripper, strict=True):
        assert torch.equal(loaded.predict_action_chunk(pre2(_raw_batch(ds, [b])), noise=noise[:1]), expected)
    loaded.train()
    torch.manual_seed(0)
    loss2, _ = loaded.forward(batch2)
    assert torch.equal(loss, loss2)
    assert loaded.config.gripper_vocabulary == policy.config.gripper_vocabulary


def test_processor_maps_dataset_indices_by_name(tmp_path):
    """A dataset whose vocabulary lists names in another order still reaches the right tokens."""
    from lerobot.datasets import LeRobotDataset

    from miga_taxonomy import default_taxonomy

    vocab = default_taxonomy().vocabulary()
    shuffled = {k: list(reversed(v)) for k, v in vocab.items()}
    make_dataset(tmp_path / "ds", vocabulary=shuffled)
    ds = LeRobotDataset("test/miga_tiny", root=tmp_path / "ds")
    policy = make_policy()
    pre, _ = make_gvla_pre_post_processors(policy.config, dataset_stats=ds.meta.stats, dataset_meta=ds.meta)
    batch = pre(_raw_batch(ds, [0, 6, 12]))
    names = [policy.config.gripper_vocabulary["instance"][i] for i in batch["observation.gripper.instance"]]
    assert names == [inst for _, inst in DEFAULT_GRIPPERS]
    platforms = [
        policy.config.gripper_vocabulary["platform"][i] for i in batch["observation.gripper.platform"]
    ]
    assert platforms == [p for p, _ in DEFAULT_GRIPPERS]


def test_fixed_gripper_when_the_batch_has_none(tmp_path):
    from lerobot.datasets import LeRobotDataset

    make_dataset(tmp_path / "ds")
    ds = LeRobotDataset("test/miga_tiny", root=tmp_path / "ds")
    policy = make_policy(
        fixed_gripper={"platform": "ur10", "type": "suction", "instance": "ur10_suction_cup"}
    )
    pre, _ = make_gvla_pre_post_processors(policy.config, dataset_stats=ds.meta.stats, dataset_meta=ds.meta)
    pre.save_pretrained(tmp_path / "proc")
    raw = _raw_batch(ds, [0])
    robot = {k: v for k, v in raw.items() if not k.startswith("observation.gripper.") and k != ACTION}
    from lerobot.processor import PolicyProcessorPipeline

    pre2 = PolicyProcessorPipeline.from_pretrained(tmp_path / "proc", "policy_preprocessor.json")
    out = pre2(robot)
    vocab = policy.config.gripper_vocabulary
    assert vocab["instance"][out["observation.gripper.instance"].item()] == "ur10_suction_cup"
    assert vocab["type"][out["observation.gripper.type"].item()] == "suction"
    assert policy.predict_action_chunk(out).shape == (1, 4, 7)


def test_init_from_copies_exactly_the_architecture_fields(tmp_path):
    """``init_from`` copies every field marked ``architecture(...)`` (``ARCHITECTURE_FIELDS``) from
    the source's config.json and nothing else: a run with all the defaults (full size) builds the
    source's network and loads its weights key for key. A shape-defining field left unmarked keeps
    this run's default and the load refuses the mismatch."""
    import json

    from gvla_helpers import features

    from lerobot_gvla.configuration_gvla import ARCHITECTURE_FIELDS, GVLAConfig

    # non-default shapes for the MoA, on top of the helpers' tiny sizes
    moa = dict(moa_layers=[0, -1], moa_bottleneck=8, router_hidden_dim=16, platform_pool_size=3)
    source = make_policy(gripper_pool_size=2, moa_top_k=1, **moa)
    source.save_pretrained(tmp_path / "src")
    saved = json.loads((tmp_path / "src" / "config.json").read_text())
    inputs, outputs = features()
    cfg = GVLAConfig(
        init_from=str(tmp_path / "src"),
        input_features=inputs,
        output_features=outputs,
        device="cpu",
        optimizer_lr=1e-3,
    )
    for name in ARCHITECTURE_FIELDS:
        got = list(cfg.image_resolution) if name == "image_resolution" else getattr(cfg, name)
        assert got == saved[name], name
    # this run's own settings stay (source: 2 denoising steps, lr 2.5e-5)
    assert (cfg.num_inference_steps, cfg.optimizer_lr) == (10, 1e-3)
    assert cfg.n_action_steps == saved["n_action_steps"] and cfg.init_from_applied
    adapted = GVLAPolicy(cfg)  # refuses a source whose keys or shapes differ from this network's
    want, got = source.state_dict(), adapted.state_dict()
    assert want.keys() == got.keys()
    assert all(torch.equal(want[k], got[k]) for k in want)
