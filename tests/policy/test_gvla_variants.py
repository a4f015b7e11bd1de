"""Every baseline and ablation builds and trains; adaptation to an unseen gripper instance."""

from __future__ import annotations

import pytest
import torch
from gvla_helpers import make_policy, model_batch

from lerobot_gvla.configuration_gvla import ABLATIONS, GRIPPER_TOKENIZERS

VARIANTS = [{"gripper_tokenizer": t} for t in GRIPPER_TOKENIZERS if t != "gvla"] + [
    {"ablation": a} for a in ABLATIONS
]


def _train(policy, steps: int = 3) -> list[float]:
    policy.train()
    opt = torch.optim.AdamW(policy.get_optim_params(), lr=1e-3)
    losses = []
    for step in range(steps):
        loss, out = policy.forward(model_batch(bsize=3, seed=step))
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(loss.item())
        assert torch.isfinite(loss)
        assert "loss_action" in out
    return losses


@pytest.mark.parametrize("variant", VARIANTS, ids=lambda v: next(iter(v.values())))
def test_variant_builds_and_trains(variant):
    policy = make_policy(**variant)
    before = {n: p.detach().clone() for n, p in policy.named_parameters()}
    _train(policy)
    changed = [n for n, p in policy.named_parameters() if not torch.equal(before[n], p)]
    assert changed
    cfg = policy.config
    if cfg.gripper_tokenizer == "none":
        assert policy.num_added_parameters() == 0 and policy.gripper_head is None
    if variant.get("ablation") == "no_moa" or cfg.gripper_tokenizer != "gvla":
        assert policy.moa is None
    if variant.get("ablation") == "no_moa_gripper":
        assert all(not m.use_gripper and m.use_platform for m in policy.moa.values())
    if variant.get("ablation") == "no_moa_platform":
        assert all(m.use_gripper and not m.use_platform for m in policy.moa.values())
    if variant.get("ablation") == "no_type_prompt":
        enc = policy.gripper_conditioner(policy._gripper_ids(model_batch(bsize=2)))
        assert enc.tokens.shape[1] == cfg.platform_prompt_len + cfg.instance_prompt_len
    if cfg.gripper_tokenizer == "vqvae":
        _, out = policy.forward(model_batch(bsize=2))
        assert "loss_vq" in out
    assert policy.predict_action_chunk(model_batch(bsize=2)).shape == (2, 4, 7)


def _ids(policy, grippers):
    return policy._gripper_ids(model_batch(bsize=len(grippers), grippers=grippers))


TWO = [("franka_panda", "franka_hand"), ("ur10", "ur10_suction_cup")]


@pytest.mark.parametrize("kind", ["mlp", "vqvae"])
def test_descriptor_baselines_read_the_descriptor(kind):
    policy = make_policy(gripper_tokenizer=kind)
    enc = policy.gripper_conditioner
    ids = _ids(policy, TWO)
    before = enc(ids).tokens.detach().clone()
    assert not torch.allclose(before[0], before[1])  # two grippers, two descriptors, two token sets
    noise = torch.randn(1, 4, policy.config.max_action_dim)
    batch = model_batch(bsize=1, grippers=TWO[:1])
    act_before = policy.predict_action_chunk(batch, noise=noise)
    with torch.no_grad():  # change franka_hand's descriptor (its max aperture and force)
        row = policy.config.gripper_vocabulary["instance"].index("franka_hand")
        enc.descriptors.table[row, 2:5] *= 3.0
    policy._inference_cache.clear()
    after = enc(ids).tokens.detach()
    assert not torch.allclose(after[0], before[0]) and torch.equal(after[1], before[1])
    assert not torch.allclose(policy.predict_action_chunk(batch, noise=noise), act_before)


def test_noise_baseline_is_fresh_and_gripper_independent():
    policy = make_policy(gripper_tokenizer="noise")
    enc = policy.gripper_conditioner
    ids = _ids(policy, TWO)
    first, second = enc(ids).tokens, enc(ids).tokens
    assert not torch.allclose(first, second)  # a fresh draw every call
    assert first.std().item() == pytest.approx(policy.config.noise_token_std, rel=0.2)
    # the same random state gives the same tokens whatever the gripper: no identity in them
    swapped = _ids(policy, TWO[::-1])
    torch.manual_seed(5)
    a = enc(ids).tokens
    torch.manual_seed(5)
    b = enc(swapped).tokens
    assert torch.equal(a, b)
    # and the actions, at a fixed seed, do not depend on the gripper either
    noise = torch.randn(1, 4, policy.config.max_action_dim)
    chunks = []
    for gripper in TWO:
        torch.manual_seed(9)
        chunks.append(policy.predict_action_chunk(model_batch(bsize=1, grippers=[gripper]), noise=noise))
    assert torch.equal(chunks[0], chunks[1])


def test_padding_baseline_gives_every_gripper_the_same_tokens():
    policy = make_policy(gripper_tokenizer="padding")
    with torch.no_grad():
        policy.gripper_conditioner.tokens.normal_()
    tokens = policy.gripper_conditioner(_ids(policy, TWO)).tokens
    assert torch.equal(tokens[0], tokens[1])
    noise = torch.randn(1, 4, policy.config.max_action_dim)
    a, b = (policy.predict_action_chunk(model_batch(bsize=1, grippers=[g]), noise=noise) for g in TWO)
    assert torch.equal(a, b)
    # the learned sequence is used: changing it changes the action
    with torch.no_grad():
        policy.gripper_conditioner.tokens.add_(1.0)
    policy._inference_cache.clear()
    assert not torch.allclose(
        policy.predict_action_chunk(model_batch(bsize=1, grippers=TWO[:1]), noise=noise), a
    )


@pytest.mark.parametrize(
    "ablation,absent,gripper_key_levels",
    [
        ("no_platform_prompt", "platform", ("type", "instance")),
        ("no_type_prompt", "type", ("instance",)),
        ("no_instance_prompt", "instance", ("type",)),
    ],
)
def test_prompt_ablations_remove_the_level_from_tokens_and_router_inputs(
    ablation, absent, gripper_key_levels
):
    policy = make_policy(ablation=ablation)
    enc_module = policy.gripper_conditioner
    assert getattr(enc_module, f"{absent}_prompts") is None  # no table: nothing of it can be learned
    ids = _ids(policy, TWO)
    enc = enc_module(ids)
    parts = enc_module.level_prompts(ids)
    assert set(parts) == {"platform", "type", "instance"} - {absent}
    assert enc.tokens.shape[1] == sum(p.shape[1] for p in parts.values())
    expected_key = torch.cat([parts[lv] for lv in gripper_key_levels], dim=1).mean(dim=1)
    assert torch.equal(enc.gripper_key, expected_key)
    if absent == "platform":
        # without P(r) the platform router reads a constant: its choice inside the sample's platform
        # pool is a learned constant of that pool, the pool still follows the platform id
        assert torch.equal(enc.platform_key, torch.zeros_like(enc.platform_key))
        _, routes, _ = policy._gripper_context(ids, capture=None)
        assert torch.equal(routes[0]["platform"].pool, ids.platform)
    else:
        assert torch.equal(enc.platform_key, parts["platform"].mean(dim=1))
    # the switched-off level's ids change nothing in the tokens nor in the router keys
    other = dict(platform=ids.platform, type=ids.type, instance=ids.instance)
    other[absent] = torch.flip(other[absent], dims=[0])
    enc2 = enc_module(type(ids)(**other))
    assert torch.equal(enc2.tokens, enc.tokens)
    assert torch.equal(enc2.gripper_key, enc.gripper_key) and torch.equal(enc2.platform_key, enc.platform_key)


def _adapt_batch(policy, instance: str, platform: str = "franka_panda", bsize: int = 4, seed: int = 0):
    """A batch of one gripper, ids in the policy's vocabulary (the instance may be new to the taxonomy)."""
    cfg = policy.config
    vocab = cfg.gripper_vocabulary
    batch = model_batch(bsize=bsize, seed=seed)
    names = {"platform": platform, "type": cfg.gripper_instance_types[instance], "instance": instance}
    for level, name in names.items():
        batch[f"observation.gripper.{level}"] = torch.full((bsize,), vocab[level].index(name))
    return batch


@pytest.mark.parametrize("instance", ["robotiq_2f85", "my_jaw:parallel_jaw"], ids=["held_out", "new"])
def test_adaptation_initialises_from_the_type_routes_in_its_pool_and_trains_on_its_batch(tmp_path, instance):
    base = make_policy()
    with torch.no_grad():
        base.gripper_conditioner.instance_prompts.normal_()
        for moa in base.moa.values():
            moa.gripper_adapters.up_weight.normal_(std=0.1)
    base.save_pretrained(tmp_path / "base")
    name = instance.partition(":")[0]
    adapted = make_policy(init_from=str(tmp_path / "base"), adapt_instances=[instance], train_mode="gripper")
    cfg = adapted.config
    vocab = cfg.gripper_vocabulary
    row = vocab["instance"].index(name)
    assert cfg.gripper_instance_types[name] == "parallel_jaw"
    if name == "robotiq_2f85":  # already in the vocabulary: same row, re-initialised
        assert vocab == base.config.gripper_vocabulary
    else:
        assert row == len(base.config.gripper_vocabulary["instance"])
    old = base.gripper_conditioner.instance_prompts.detach()
    others = [
        i
        for i, n in enumerate(base.config.gripper_vocabulary["instance"])
        if n != name and base.config.gripper_instance_types[n] == "parallel_jaw"
    ]
    assert others
    table = adapted.gripper_conditioner.instance_prompts.detach().clone()
    assert torch.allclose(table[row], old[others].mean(dim=0))
    assert not torch.allclose(table[row], old[row]) if row < old.shape[0] else True
    untouched = [i for i in range(old.shape[0]) if i != row]
    assert torch.equal(table[untouched], old[untouched])
    # routing stays in the type's pool
    batch = _adapt_batch(adapted, name)
    ids = adapted._gripper_ids(batch)
    assert ids.instance.tolist() == [row] * 4
    _, routes, _ = adapted._gripper_context(ids, capture=None)
    assert (routes[0]["gripper"].pool == vocab["type"].index("parallel_jaw")).all()
    # train_mode=gripper on the new gripper's batch: its loss drops, the backbone stays bit-identical
    trainable = {n for n, p in adapted.named_parameters() if p.requires_grad}
    assert trainable and all(
        n.split(".")[0] in {"gripper_conditioner", "moa", "gripper_head"} for n in trainable
    )
    backbone = {k: v.clone() for k, v in adapted.state_dict().items() if k.startswith("model.")}
    adapted.train()
    opt = torch.optim.AdamW(adapted.get_optim_params(), lr=1e-2)

    def fixed_loss():
        torch.manual_seed(123)  # the same flow-matching noise and time for every evaluation
        return adapted.forward(batch)[0].item()

    before = fixed_loss()
    for step in range(20):
        torch.manual_seed(step)
        loss, _ = adapted.forward(batch)
        opt.zero_grad()
        loss.backward()
        opt.step()
    after = fixed_loss()
    assert after < 0.9 * before, (before, after)
    assert not torch.equal(adapted.gripper_conditioner.instance_prompts.detach()[row], table[row])
    for k, v in adapted.state_dict().items():
        if k.startswith("model."):
            assert torch.equal(backbone[k], v), k


@pytest.mark.parametrize("kind", ["mlp", "vqvae", "language", "padding"])
def test_baseline_moa_adds_gvla_adapters_to_a_baseline_tokenizer(kind):
    policy = make_policy(gripper_tokenizer=kind, baseline_moa=True)
    assert policy.moa is not None and policy.config.uses_gripper_identity
    _train(policy, steps=3)
    ups = [m.gripper_adapters.up_weight for m in policy.moa.values()]
    assert any(u.abs().sum() > 0 for u in ups)  # the adapters learned (they start at zero)
    policy.eval()
    noise = torch.randn(2, 4, policy.config.max_action_dim)
    batch = model_batch(bsize=2, grippers=TWO)
    with_moa = policy.predict_action_chunk(batch, noise=noise)
    with torch.no_grad():  # switch the adapters off: the actions must move
        for m in policy.moa.values():
            for pools in (m.platform_adapters, m.gripper_adapters):
                pools.up_weight.zero_()
                pools.up_bias.zero_()
    policy._inference_cache.clear()
    assert not torch.allclose(policy.predict_action_chunk(batch, noise=noise), with_moa)


def test_baseline_moa_routes_even_a_gripper_blind_tokenizer_by_type():
    # padding tokens are the same for every gripper; with the MoA the pool is picked by the type id,
    # so the two grippers now get different actions (what "a baseline with MoA" means)
    policy = make_policy(gripper_tokenizer="padding", baseline_moa=True)
    with torch.no_grad():
        for m in policy.moa.values():
            m.gripper_adapters.up_weight.normal_(std=0.5)
    noise = torch.randn(1, 4, policy.config.max_action_dim)
    a, b = (policy.predict_action_chunk(model_batch(bsize=1, grippers=[g]), noise=noise) for g in TWO)
    assert not torch.allclose(a, b)


@pytest.mark.parametrize("kind", ["gvla", "none"])
def test_baseline_moa_is_refused_where_it_means_nothing(kind):
    with pytest.raises(ValueError, match="baseline_moa applies to the baseline tokenizers"):
        make_policy(gripper_tokenizer=kind, baseline_moa=True)
