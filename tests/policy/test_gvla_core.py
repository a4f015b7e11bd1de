"""GVLA against its backbone: parity, checkpoint loading, routing, load balance, gradients."""

from __future__ import annotations

import pytest
import torch
from gvla_helpers import DEFAULT_GRIPPERS, make_config, make_policy, model_batch
from lerobot.policies.pi0 import modeling_pi0
from lerobot.policies.pi05 import modeling_pi05

from lerobot_gvla.moa import AdapterPools, Router, load_balance_loss
from lerobot_gvla.modeling_gvla import GVLAPolicy

LEROBOT = {
    "pi05": (modeling_pi05, modeling_pi05.PI05Policy, "PI05Pytorch"),
    "pi0": (modeling_pi0, modeling_pi0.PI0Policy, "PI0Pytorch"),
}


def lerobot_policy(gvla: GVLAPolicy, monkeypatch, seed: int = 1):
    """LeRobot's own PI05Policy / PI0Policy whose core model has the same tiny modules.

    The core model is GVLA's tiny construction turned into an instance of LeRobot's exact classes,
    so every forward / sampling method that runs is LeRobot's.
    """
    module, policy_cls, core_name = LEROBOT[gvla.config.backbone]
    core_cls = getattr(module, core_name)

    def make_core(config, rtc_processor=None):
        torch.manual_seed(seed)
        core = type(gvla.model)(
            gvla.backbone_config, size="tiny", tiny=_tiny_spec(gvla), rtc_processor=rtc_processor
        )
        core.__class__ = core_cls
        core.paligemma_with_expert.__class__ = module.PaliGemmaWithExpertModel
        return core

    monkeypatch.setattr(module, core_name, make_core)
    cfg = gvla.backbone_config
    return policy_cls(cfg)


def _tiny_spec(policy):
    from lerobot_gvla.backbones import TinySpec

    return TinySpec.from_config(policy.config)


#: GVLA's speed-ups off: LeRobot's exact computation (lerobot_gvla.speedups)
EXACT = {"trim_language_padding": False, "attention_implementation": "eager"}


@pytest.mark.parametrize("backbone", ["pi05", "pi0"])
def test_parity_with_lerobot_when_gripper_components_are_off(backbone, monkeypatch):
    gvla = make_policy(backbone=backbone, gripper_tokenizer="none", **EXACT)
    ref = lerobot_policy(gvla, monkeypatch)
    module, _, core_name = LEROBOT[backbone]
    assert type(ref.model).__name__ == core_name and type(ref.model).__module__ == module.__name__
    missing, unexpected = ref.load_state_dict(gvla.state_dict(), strict=True)
    assert not missing and not unexpected
    batch = model_batch(bsize=2)
    gvla.train(), ref.train()
    torch.manual_seed(7)
    loss_g, _ = gvla.forward(batch)
    torch.manual_seed(7)
    loss_r, _ = ref.forward(batch)
    assert torch.equal(loss_g, loss_r)
    torch.manual_seed(11)
    act_g = gvla.predict_action_chunk(batch)
    torch.manual_seed(11)
    act_r = ref.predict_action_chunk(batch)
    assert torch.equal(act_g, act_r)


@pytest.mark.parametrize("backbone", ["pi05", "pi0"])
def test_fresh_moa_adds_nothing(backbone):
    """Zero-initialised up-projections: GVLA's own joint loop reproduces the backbone exactly."""
    gvla = make_policy(
        backbone=backbone, use_platform_prompt=False, use_type_prompt=False, use_instance_prompt=False
    )
    plain = make_policy(backbone=backbone, gripper_tokenizer="none")
    plain.load_state_dict(gvla.state_dict(), strict=False)
    batch = model_batch(bsize=2)
    gvla.train(), plain.train()
    torch.manual_seed(3)
    _, d_g = gvla.forward(batch)
    torch.manual_seed(3)
    _, d_p = plain.forward(batch)
    assert d_g["loss_action"] == d_p["loss_action"]
    noise = torch.randn(2, 4, gvla.config.max_action_dim)
    assert torch.equal(
        gvla.predict_action_chunk(batch, noise=noise), plain.predict_action_chunk(batch, noise=noise)
    )


@pytest.mark.parametrize("backbone", ["pi05", "pi0"])
def test_lerobot_checkpoint_loads_into_backbone(backbone, monkeypatch, tmp_path):
    gvla_template = make_policy(backbone=backbone, gripper_tokenizer="none")
    ref = lerobot_policy(gvla_template, monkeypatch, seed=5)
    ref.save_pretrained(tmp_path / "lerobot_ckpt")  # LeRobot's own save_pretrained
    gvla = make_policy(backbone=backbone, pretrained_backbone=str(tmp_path / "lerobot_ckpt"))
    ours = gvla.state_dict()
    for key, value in ref.state_dict().items():
        assert torch.equal(ours[key], value), key
    backbone_keys = {k for k in ours if k.startswith("model.")}
    assert backbone_keys == set(ref.state_dict())


def test_routers_pick_top_k_inside_the_sample_pool():
    torch.manual_seed(0)
    router = Router(in_dim=8, hidden_dim=16, num_pools=3, pool_size=4, top_k=2)
    pool = torch.tensor([0, 2, 1, 2])
    routing = router(torch.randn(4, 8), pool)
    assert routing.indices.shape == (4, 2) and routing.gates.shape == (4, 4)
    assert torch.allclose(routing.gates.sum(-1), torch.ones(4))
    assert ((routing.gates > 0).sum(-1) == 2).all()
    # the chosen adapters are the 2 best logits of the sample's own pool
    x = torch.randn(4, 8)
    routing = router(x, pool)
    full = router.mlp(x).view(4, 3, 4)
    for b in range(4):
        expected = full[b, pool[b]].topk(2).indices
        assert set(routing.indices[b].tolist()) == set(expected.tolist())
    # adapters of other pools are never used: zero them out of the pool tensor and nothing changes
    adapters = AdapterPools(num_pools=3, pool_size=4, dim=6, bottleneck=3)
    torch.nn.init.normal_(adapters.up_weight)
    h = torch.randn(4, 5, 6)
    out = adapters(h, routing)
    original = adapters.up_weight.detach().clone()
    with torch.no_grad():
        for b in range(4):
            adapters.up_weight.copy_(original)
            others = [p for p in range(3) if p != pool[b]]
            adapters.up_weight[others] = 0.0
            assert torch.allclose(adapters(h, routing)[b], out[b])


def _routing(indices, pool, size=4, probs=None):
    from lerobot_gvla.moa import Routing

    idx = torch.tensor(indices)
    weights = torch.full(idx.shape, 1.0 / idx.shape[1])
    gates = torch.zeros(idx.shape[0], size).scatter(-1, idx, weights)
    return Routing(pool=torch.tensor(pool), indices=idx, weights=weights, gates=gates, probs=probs)


def test_load_balance_loss_is_eq10_activation_frequency_variance():
    from lerobot_gvla.moa import activation_frequency, load_balance_floor

    # pool 0: samples pick {0,1} and {2,3}: every adapter active in half the samples -> Var 0
    balanced = _routing([[0, 1], [2, 3]], [0, 0])
    _, alpha = activation_frequency(balanced, num_pools=3)
    assert alpha.tolist() == [[0.5, 0.5, 0.5, 0.5]]
    assert load_balance_loss([{"gripper": balanced}], {"gripper": 3}).item() == 0.0
    # both samples pick {0,1}: alpha = [1,1,0,0], Var = 0.25, summed over pools / |G| = 3 pools
    skewed = _routing([[0, 1], [1, 0]], [0, 0])
    assert load_balance_loss([{"gripper": skewed}], {"gripper": 3}).item() == pytest.approx(0.25 / 3)
    # two pools in the batch, the second balanced: (0.25 + 0) / |G|; platform and gripper terms add up
    two = _routing([[0, 1], [0, 1], [0, 2], [1, 3]], [0, 0, 2, 2])
    _, alpha = activation_frequency(two, num_pools=3)
    assert alpha.tolist() == [[1.0, 1.0, 0.0, 0.0], [0.5, 0.5, 0.5, 0.5]]
    value = load_balance_loss([{"gripper": two, "platform": skewed}], {"gripper": 3, "platform": 2})
    assert value.item() == pytest.approx(0.25 / 3 + 0.25 / 2)
    # averaged over MoA layers
    assert load_balance_loss([{"gripper": skewed}, {"gripper": balanced}], {"gripper": 3}).item() == (
        pytest.approx(0.25 / 3 / 2)
    )
    # the single-gripper floor k (A - k) / A^2 is exactly the skewed pool's value
    assert load_balance_floor(pool_size=4, top_k=2) == 0.25
    assert load_balance_floor(pool_size=4, top_k=1) == pytest.approx(3 / 16)


def test_load_balance_gradient_flows_through_the_router_probabilities():
    probs = torch.tensor([[0.4, 0.3, 0.2, 0.1], [0.4, 0.3, 0.2, 0.1]], requires_grad=True)
    value = load_balance_loss([{"gripper": _routing([[0, 1], [0, 1]], [0, 0], probs=probs)}], {"gripper": 1})
    assert value.item() == pytest.approx(0.25)  # the value is the hard frequency's
    value.backward()
    # straight-through: the over-used adapters are pushed down, the idle ones up
    assert (probs.grad[:, :2] > 0).all() and (probs.grad[:, 2:] < 0).all()


def _manual_eq10(routes, num_pools, pool_size):
    total = 0.0
    for layer in routes:
        for name, r in layer.items():
            for pool in r.pool.unique().tolist():
                rows = r.indices[r.pool == pool]
                alpha = torch.zeros(pool_size)
                for adapters in rows.tolist():
                    for a in adapters:
                        alpha[a] += 1.0 / rows.shape[0]
                total += alpha.var(unbiased=False).item() / num_pools[name]
    return total / len(routes)


def test_load_balance_loss_of_the_real_routers_and_its_single_gripper_floor():
    from lerobot_gvla.moa import load_balance_floor

    policy = make_policy(moa_layers=[0, -1])
    cfg = policy.config
    vocab = cfg.gripper_vocabulary
    pools = {"platform": len(vocab["platform"]), "gripper": len(vocab["type"])}
    # two parallel-jaw instances share the parallel_jaw pool; the suction pool serves one gripper
    grippers = [
        ("franka_panda", "franka_hand"),
        ("franka_panda", "robotiq_2f85"),
        ("ur10", "ur10_suction_cup"),
        ("ur10", "ur10_suction_cup"),
    ]
    batch = model_batch(bsize=4, grippers=grippers)
    floor = load_balance_floor(cfg.gripper_pool_size, cfg.moa_top_k)
    for seed in range(3):
        torch.manual_seed(seed)
        with torch.no_grad():
            for moa in policy.moa.values():
                for router in (moa.platform_router, moa.gripper_router):
                    for p in router.parameters():
                        p.normal_()
        ids = policy._gripper_ids(batch)
        _, routes, _ = policy._gripper_context(ids, capture=None)
        lb = load_balance_loss(routes, pools)
        assert lb.item() == pytest.approx(_manual_eq10(routes, pools, cfg.gripper_pool_size), abs=1e-6)
        policy.train()
        _, out = policy.forward(batch)
        assert out["loss_lb"] == pytest.approx(lb.item(), abs=1e-6)
        for layer in routes:
            # every platform pool and the single-gripper suction pool sit exactly at the floor
            suction = layer["gripper"].pool == vocab["type"].index("suction")
            assert len(set(map(tuple, layer["gripper"].indices[suction].sort(-1).values.tolist()))) == 1
            platform_term = (layer["platform"].pool.unique().numel() * floor) / pools["platform"]
            gripper_rows = layer["gripper"]
            parallel = gripper_rows.pool == vocab["type"].index("parallel_jaw")
            alpha = torch.zeros(cfg.gripper_pool_size)
            for adapters in gripper_rows.indices[parallel].tolist():
                for a in adapters:
                    alpha[a] += 0.5
            gripper_term = (floor + alpha.var(unbiased=False).item()) / pools["gripper"]
            assert load_balance_loss([layer], pools).item() == pytest.approx(
                platform_term + gripper_term, abs=1e-6
            )
            # whatever the routers do: the floor of the 2 platform pools and the suction pool
            lower = 2 * floor / pools["platform"] + floor / pools["gripper"]
            assert load_balance_loss([layer], pools).item() >= lower - 1e-6
    # gradients of L_LB alone reach the routers (through the straight-through frequencies)
    policy.zero_grad()
    ids = policy._gripper_ids(batch)
    _, routes, _ = policy._gripper_context(ids, capture=None)
    load_balance_loss(routes, pools).backward()
    for moa in policy.moa.values():
        assert moa.gripper_router.mlp[-1].weight.grad.abs().sum() > 0
        assert moa.platform_router.mlp[-1].weight.grad.abs().sum() > 0


@pytest.mark.parametrize("head_input", ["last_layer_input", "final_output"])
def test_gradients_reach_prompts_routers_adapters_and_head(head_input):
    policy = make_policy(gripper_head_input=head_input)
    policy.train()
    with torch.no_grad():  # move the adapters off their exact-zero start so W_down gets gradient too
        for moa in policy.moa.values():
            moa.platform_adapters.up_weight.normal_(std=0.02)
            moa.gripper_adapters.up_weight.normal_(std=0.02)
    loss, out = policy.forward(model_batch(bsize=3))
    loss.backward()
    for key in ("loss_action", "loss_gripper", "loss_lb"):
        assert key in out
    named = dict(policy.named_parameters())
    groups = {
        "prompts": [n for n in named if n.startswith("gripper_conditioner.")],
        "routers": [n for n in named if "_router." in n],
        "adapters": [n for n in named if "_adapters." in n],
        "head": [n for n in named if n.startswith("gripper_head.")],
    }
    for group, names in groups.items():
        assert names, group
        for n in names:
            assert named[n].grad is not None and named[n].grad.abs().sum() > 0, n


def _chunk(policy, gripper, noise):
    return policy.predict_action_chunk(model_batch(bsize=1, grippers=[gripper]), noise=noise)


NO_PROMPTS = {"use_platform_prompt": False, "use_type_prompt": False, "use_instance_prompt": False}


def test_actions_depend_on_the_gripper_through_the_prompts_alone():
    """MoA off, prompts on: each prompt level changes the action."""
    policy = make_policy(ablation="no_moa")
    assert policy.moa is None
    noise = torch.randn(1, 4, policy.config.max_action_dim)
    base = _chunk(policy, ("franka_panda", "franka_hand"), noise)
    # another instance of the same type on the same platform: only P(u) differs
    assert not torch.allclose(base, _chunk(policy, ("franka_panda", "robotiq_2f85"), noise))
    # another platform, same gripper: only P(r) differs
    assert not torch.allclose(base, _chunk(policy, ("ur5", "franka_hand"), noise))
    # the prompts are the only path: identical prompt tables make the grippers indistinguishable
    with torch.no_grad():
        for table in ("platform_prompts", "type_prompts", "instance_prompts"):
            t = getattr(policy.gripper_conditioner, table)
            t.copy_(t[:1].expand_as(t))
    same = _chunk(policy, ("franka_panda", "franka_hand"), noise)
    assert torch.equal(_chunk(policy, ("ur10", "ur10_suction_cup"), noise), same)


def test_actions_depend_on_the_gripper_through_the_moa_alone(monkeypatch):
    """Prompts off, MoA on: the adapters picked from the sample's pools change the action."""
    from lerobot_gvla import moa as moa_module

    policy = make_policy(**NO_PROMPTS)
    assert policy.gripper_conditioner.platform_prompts is None
    with torch.no_grad():
        for moa in policy.moa.values():
            moa.gripper_adapters.up_weight.normal_(std=0.5)
            moa.platform_adapters.up_weight.normal_(std=0.5)
    noise = torch.randn(1, 4, policy.config.max_action_dim)
    base = _chunk(policy, ("franka_panda", "franka_hand"), noise)
    # without prompts the router keys are constant: only the pool (platform id, type id) differs
    assert not torch.allclose(base, _chunk(policy, ("franka_panda", "ur10_suction_cup"), noise))
    assert not torch.allclose(base, _chunk(policy, ("ur10", "franka_hand"), noise))
    # same pools (same platform and type), another instance: identical, since no prompt is read
    assert torch.equal(base, _chunk(policy, ("franka_panda", "robotiq_2f85"), noise))

    # the MoA output forced to zero: the MoA-only variant no longer depends on the gripper
    def zero_delta(self, routes):
        fused = original(self, routes)
        return moa_module.FusedDelta(
            fused.w_down, fused.b_down, torch.zeros_like(fused.w_up), torch.zeros_like(fused.b_up)
        )

    original = moa_module.DualMoA.prepare
    monkeypatch.setattr(moa_module.DualMoA, "prepare", zero_delta)
    policy._inference_cache.clear()
    zero = _chunk(policy, ("franka_panda", "franka_hand"), noise)
    assert torch.equal(zero, _chunk(policy, ("ur10", "ur10_suction_cup"), noise))
    assert not torch.allclose(zero, base)


def test_moa_routing_ignoring_the_pool_would_be_caught():
    """Pool routing is what separates grippers when the router keys are equal."""
    policy = make_policy(**NO_PROMPTS)
    with torch.no_grad():
        for moa in policy.moa.values():
            moa.gripper_adapters.up_weight.normal_(std=0.5)
    ids = policy._gripper_ids(model_batch(bsize=3))
    _, routes, _ = policy._gripper_context(ids, capture=None)
    for layer in routes:
        assert torch.equal(layer["gripper"].pool, ids.type)
        assert torch.equal(layer["platform"].pool, ids.platform)
    noise = torch.randn(1, 4, policy.config.max_action_dim)
    a = _chunk(policy, ("franka_panda", "franka_hand"), noise)
    assert not torch.allclose(a, _chunk(policy, ("franka_panda", "ur10_suction_cup"), noise))
    with torch.no_grad():  # make every type pool a copy of pool 0: routing by pool can no longer matter
        for moa in policy.moa.values():
            for p in moa.gripper_adapters.parameters():
                p.copy_(p[:1].expand_as(p))
            for p in moa.gripper_router.mlp[-1].parameters():
                view = p.view(len(policy.config.gripper_vocabulary["type"]), -1, *p.shape[1:])
                view.copy_(view[:1].expand_as(view))
    policy._inference_cache.clear()
    a = _chunk(policy, ("franka_panda", "franka_hand"), noise)
    assert torch.allclose(a, _chunk(policy, ("franka_panda", "ur10_suction_cup"), noise), atol=1e-6)


def test_plugin_discovery_registers_gvla():
    from lerobot.configs import PreTrainedConfig
    from lerobot.policies.factory import get_policy_class, make_policy_config
    from lerobot.processor import ProcessorStepRegistry
    from lerobot.utils.import_utils import register_third_party_plugins

    register_third_party_plugins()
    assert "gvla" in PreTrainedConfig.get_known_choices()
    assert get_policy_class("gvla") is GVLAPolicy
    assert make_policy_config("gvla", backbone_size="tiny", device="cpu").backbone == "pi05"
    assert {"gvla_gripper_processor", "gvla_tokenizer_processor"} <= set(ProcessorStepRegistry.list())


def test_fsdp_wrap_modules_exist_in_the_model():
    from accelerate.utils.dataclasses import get_module_class_from_name

    policy = make_policy()
    assert policy._fsdp_wrap_modules and policy._no_split_modules == policy._fsdp_wrap_modules
    for name in policy._fsdp_wrap_modules:
        assert get_module_class_from_name(policy, name) is not None, name


def test_config_exposes_public_surface():
    cfg = make_config(backbone="pi0", gripper_tokenizer="mlp")
    assert cfg.type == "gvla" and cfg.backbone == "pi0" and cfg.backbone_size == "tiny"
    with pytest.raises(ValueError, match="gripper_tokenizer"):
        make_config(gripper_tokenizer="bogus")
    with pytest.raises(ValueError, match="ablation"):
        make_config(ablation="no_everything")


def test_fused_delta_matches_reference_adapters():
    from lerobot_gvla.moa import DualMoA

    torch.manual_seed(0)
    moa = DualMoA(
        dim=12,
        key_dim=8,
        num_platforms=3,
        num_types=2,
        platform_pool_size=4,
        gripper_pool_size=3,
        top_k=2,
        bottleneck=5,
        router_hidden_dim=16,
    )
    with torch.no_grad():
        for p in moa.parameters():
            p.normal_()
    routes = moa.route(
        torch.randn(4, 8), torch.randn(4, 8), torch.tensor([0, 2, 1, 2]), torch.tensor([1, 0, 1, 1])
    )
    x = torch.randn(4, 6, 12)
    assert torch.allclose(moa.prepare(routes)(x), moa.delta(x, routes), atol=1e-4, rtol=1e-4)


@pytest.mark.parametrize("backbone", ["pi05", "pi0"])
def test_gradient_checkpointing_gives_the_same_loss_and_gradients(backbone):
    plain = make_policy(backbone=backbone, moa_layers=[0, -1])
    ckpt = make_policy(backbone=backbone, moa_layers=[0, -1], gradient_checkpointing=True)
    with torch.no_grad():
        for moa in plain.moa.values():
            moa.gripper_adapters.up_weight.normal_(std=0.05)
    ckpt.load_state_dict(plain.state_dict())
    grads = []
    for policy in (plain, ckpt):
        policy.train()
        torch.manual_seed(0)
        loss, _ = policy.forward(model_batch(bsize=2))
        loss.backward()
        grads.append((loss.detach(), policy.gripper_conditioner.instance_prompts.grad.clone()))
    assert torch.allclose(grads[0][0], grads[1][0])
    assert torch.allclose(grads[0][1], grads[1][1], atol=1e-6)


def test_bfloat16_backbone_trains_and_samples():
    policy = make_policy(dtype="bfloat16")
    policy.train()
    loss, _ = policy.forward(model_batch(bsize=2))
    loss.backward()
    assert torch.isfinite(loss)
    assert policy.gripper_conditioner.instance_prompts.grad is not None
    assert torch.isfinite(policy.predict_action_chunk(model_batch(bsize=2))).all()


def test_per_sample_losses_and_padded_actions():
    policy = make_policy()
    policy.train()
    batch = model_batch(bsize=3)
    torch.manual_seed(0)
    per_sample, out = policy.forward(batch, reduction="none")
    assert per_sample.shape == (3,) and torch.isfinite(per_sample).all()
    # padded time steps (past an episode's end) do not count in the action loss
    policy = make_policy(use_gripper_head=False)
    pad = torch.tensor([[False, False, True, True]] * 3)
    per_step = torch.ones(3, 4, policy.config.max_action_dim)
    per_step[:, 2:] = 1000.0
    policy.model.forward = lambda *args, **kwargs: per_step  # the backbone's per-element losses
    _, out = policy.forward(dict(batch, action_is_pad=pad))
    assert out["loss_action"] == pytest.approx(1.0)
    policy.config.mask_action_padding = False
    _, out = policy.forward(dict(batch, action_is_pad=pad))
    assert out["loss_action"] == pytest.approx(500.5)


def test_none_baseline_needs_no_gripper():
    policy = make_policy(gripper_tokenizer="none")
    batch = {k: v for k, v in model_batch(bsize=2).items() if not k.startswith("observation.gripper")}
    assert policy.predict_action_chunk(batch).shape == (2, 4, 7)
    from lerobot_gvla.processor_gvla import GVLAGripperProcessorStep, make_gvla_pre_post_processors

    pre, _ = make_gvla_pre_post_processors(policy.config)
    assert not any(isinstance(s, GVLAGripperProcessorStep) for s in pre.steps)


def test_inference_cache_follows_weight_updates():
    policy = make_policy()
    batch = model_batch(bsize=1, grippers=[DEFAULT_GRIPPERS[0]])
    noise = torch.randn(1, 4, policy.config.max_action_dim)
    first = policy.predict_action_chunk(batch, noise=noise)
    assert torch.equal(policy.predict_action_chunk(batch, noise=noise), first)  # served from the cache
    with torch.no_grad():
        policy.gripper_conditioner.instance_prompts.add_(1.0)  # an in-place update (optimizer step)
    assert not torch.equal(policy.predict_action_chunk(batch, noise=noise), first)
    other = model_batch(bsize=1, grippers=[DEFAULT_GRIPPERS[1]])
    fresh = make_policy()
    fresh.load_state_dict(policy.state_dict())
    assert torch.equal(
        policy.predict_action_chunk(other, noise=noise), fresh.predict_action_chunk(other, noise=noise)
    )
