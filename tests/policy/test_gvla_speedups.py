"""The training-speed options compute what LeRobot's path computes, and each one really runs.

Each option is checked two ways: the result against the option switched off (equal up to float
rounding), and a probe that fails when the option silently does nothing (the attention function that
ran, the number of language columns the backbone saw, the optimizer's kernel).
"""

from __future__ import annotations

import pytest
import torch
from gvla_helpers import make_config, make_policy, model_batch
from lerobot.optim.optimizers import OptimizerConfig
from lerobot.utils.constants import OBS_LANGUAGE_ATTENTION_MASK, OBS_LANGUAGE_TOKENS
from transformers.models.gemma import modeling_gemma

from lerobot_gvla import speedups
from lerobot_gvla.configuration_gvla import GVLAAdamWConfig

SLOW_PATH = {"trim_language_padding": False, "attention_implementation": "eager", "optimizer_fused": False}


def _padded_batch(bsize: int = 3) -> dict:
    """A batch whose prompts are right-padded to 40 columns, the longest prompt 27 tokens."""
    batch = model_batch(bsize=bsize, lang_len=40)
    mask = torch.zeros(bsize, 40, dtype=torch.bool)
    for row, length in enumerate([27, 19, 23][:bsize]):
        mask[row, :length] = True
    batch[OBS_LANGUAGE_ATTENTION_MASK] = mask
    batch[OBS_LANGUAGE_TOKENS] = torch.where(mask, batch[OBS_LANGUAGE_TOKENS], 0)
    return batch


def _train_steps(policy, batch, steps: int = 3) -> tuple[list[float], dict[str, torch.Tensor]]:
    """Losses of ``steps`` optimizer steps, and the gradients of the first."""
    optimizer = policy.config.get_optimizer_preset().build(policy.get_optim_params())
    losses, first_grads = [], {}
    for step in range(steps):
        policy.train()
        torch.manual_seed(100 + step)
        loss, _ = policy.forward(batch)
        loss.backward()
        if step == 0:
            first_grads = {n: p.grad.clone() for n, p in policy.named_parameters() if p.grad is not None}
        optimizer.step()
        optimizer.zero_grad()
        losses.append(loss.item())
    return losses, first_grads


# each backbone once; gradient checkpointing (the recomputed layers) on one of them
@pytest.mark.parametrize(("backbone", "checkpointing"), [("pi05", False), ("pi0", True)])
def test_fast_path_trains_and_samples_like_the_slow_path(backbone, checkpointing):
    batch = _padded_batch()
    slow = make_policy(backbone=backbone, gradient_checkpointing=checkpointing, **SLOW_PATH)
    fast = make_policy(backbone=backbone, gradient_checkpointing=checkpointing)
    fast.load_state_dict(slow.state_dict())
    slow_losses, slow_grads = _train_steps(slow, batch)
    fast_losses, fast_grads = _train_steps(fast, batch)
    assert fast_losses == pytest.approx(slow_losses, abs=1e-5)
    # gradients, not weights after AdamW: a key bias's gradient is zero up to rounding (softmax
    # ignores a constant per query), and AdamW scales that rounding noise up to a full step
    assert fast_grads.keys() == slow_grads.keys()
    for key, value in slow_grads.items():
        torch.testing.assert_close(fast_grads[key], value, atol=1e-5, rtol=1e-3, msg=key)
    noise = torch.randn(3, slow.config.chunk_size, slow.config.max_action_dim)
    slow.eval(), fast.eval()
    torch.testing.assert_close(
        fast.predict_action_chunk(batch, noise=noise),
        slow.predict_action_chunk(batch, noise=noise),
        atol=1e-5,
        rtol=1e-4,
    )


def _count_calls(monkeypatch, module, name: str) -> list[int]:
    calls = [0]
    original = getattr(module, name)

    def counted(*args, **kwargs):
        calls[0] += 1
        return original(*args, **kwargs)

    monkeypatch.setattr(module, name, counted)
    return calls


@pytest.mark.parametrize("implementation", ["sdpa", "eager"])
def test_attention_implementation_decides_which_attention_runs(monkeypatch, implementation):
    eager_calls = _count_calls(monkeypatch, modeling_gemma, "eager_attention_forward")
    sdpa_calls = _count_calls(monkeypatch, speedups, "sdpa_attention_forward")
    policy = make_policy(attention_implementation=implementation)
    batch = _padded_batch()
    policy.train()
    loss, _ = policy.forward(batch)
    loss.backward()
    policy.eval()
    policy.predict_action_chunk(batch)
    layers = policy.config.tiny_depth
    if implementation == "sdpa":
        # joint pass: one call per layer; sampling: the prefix pass and each denoising step
        assert eager_calls[0] == 0 and sdpa_calls[0] >= layers * (2 + policy.config.num_inference_steps)
    else:
        assert sdpa_calls[0] == 0 and eager_calls[0] >= layers * (2 + policy.config.num_inference_steps)
    # the scope is closed: transformers' own function is back
    assert modeling_gemma.eager_attention_forward.__name__ == "counted"


def test_gradient_checkpointing_recomputes_with_fused_attention(monkeypatch):
    """The recomputation in backward runs the same attention as the forward did."""
    eager_calls = _count_calls(monkeypatch, modeling_gemma, "eager_attention_forward")
    sdpa_calls = _count_calls(monkeypatch, speedups, "sdpa_attention_forward")
    policy = make_policy(gradient_checkpointing=True)
    policy.train()
    loss, _ = policy.forward(_padded_batch())
    forward_calls = sdpa_calls[0]
    loss.backward()
    assert eager_calls[0] == 0
    # every checkpointed layer ran again, fused (LeRobot's outer checkpoint of the whole joint pass
    # recomputes it once more)
    assert forward_calls > 0 and sdpa_calls[0] >= 2 * forward_calls


@pytest.mark.parametrize("trim", [True, False])
def test_language_padding_is_trimmed_to_the_longest_prompt(monkeypatch, trim):
    policy = make_policy(trim_language_padding=trim)
    seen = []
    original = type(policy.model).embed_prefix

    def recording(self, images, img_masks, tokens, masks):
        seen.append(tokens.shape[1])
        return original(self, images, img_masks, tokens, masks)

    monkeypatch.setattr(type(policy.model), "embed_prefix", recording)
    policy.train()
    policy.forward(_padded_batch())
    policy.eval()
    policy.predict_action_chunk(_padded_batch())
    assert seen == ([27, 27] if trim else [40, 40])


def test_trim_language_padding_on_known_input():
    tokens = torch.arange(12).reshape(2, 6)
    masks = torch.tensor([[1, 1, 0, 0, 0, 0], [1, 1, 1, 0, 0, 0]], dtype=torch.bool)
    out_tokens, out_masks = speedups.trim_language_padding(tokens, masks)
    assert torch.equal(out_tokens, tokens[:, :3]) and torch.equal(out_masks, masks[:, :3])
    full = torch.ones(2, 6, dtype=torch.bool)
    assert speedups.trim_language_padding(tokens, full)[0] is tokens  # nothing to drop: no copy
    empty = torch.zeros(2, 6, dtype=torch.bool)
    assert speedups.trim_language_padding(tokens, empty)[0].shape == (2, 1)  # one column kept


def test_sdpa_matches_eager_attention_with_an_additive_mask():
    torch.manual_seed(0)
    module = torch.nn.Module()
    module.num_key_value_groups, module.training = 2, False
    q = torch.randn(2, 4, 9, 8)
    k, v = torch.randn(2, 2, 9, 8), torch.randn(2, 2, 9, 8)
    allowed = torch.rand(2, 1, 9, 9) > 0.3
    allowed[..., 0] = True  # every query sees at least one key
    mask = torch.where(allowed, 0.0, -2.3819763e38)
    ref, _ = modeling_gemma.eager_attention_forward(module, q, k, v, mask, 0.35)
    out, weights = speedups.sdpa_attention_forward(module, q, k, v, mask, 0.35)
    assert weights is None and out.shape == ref.shape == (2, 9, 4, 8)
    torch.testing.assert_close(out, ref, atol=1e-6, rtol=1e-5)


def test_fused_attention_scope_nests_and_restores():
    original = modeling_gemma.eager_attention_forward
    with speedups.fused_attention():
        with speedups.fused_attention():
            assert modeling_gemma.eager_attention_forward is speedups.sdpa_attention_forward
        assert modeling_gemma.eager_attention_forward is speedups.sdpa_attention_forward
    assert modeling_gemma.eager_attention_forward is original
    with pytest.raises(RuntimeError), speedups.fused_attention():
        raise RuntimeError("restored even on error")
    assert modeling_gemma.eager_attention_forward is original
    with speedups.fused_attention(enabled=False):
        assert modeling_gemma.eager_attention_forward is original


@pytest.mark.parametrize("fused", [True, False])
def test_optimizer_preset_builds_the_chosen_adamw_kernel(fused):
    policy = make_policy(optimizer_fused=fused)
    preset = policy.config.get_optimizer_preset()
    assert isinstance(preset, GVLAAdamWConfig) and preset.type == "gvla_adamw"
    assert OptimizerConfig.get_choice_class("gvla_adamw") is GVLAAdamWConfig  # train_config.json reloads
    optimizer = preset.build(policy.get_optim_params())
    assert isinstance(optimizer, torch.optim.AdamW)
    assert bool(optimizer.defaults["fused"]) is fused
    assert optimizer.defaults["lr"] == policy.config.optimizer_lr


def test_unknown_attention_implementation_names_the_valid_ones():
    with pytest.raises(ValueError, match=r"attention_implementation 'flash'; valid: sdpa, eager"):
        make_config(attention_implementation="flash")


def test_allocator_thresholds_are_set_on_glibc():
    import platform

    if platform.libc_ver()[0] != "glibc":
        pytest.skip("glibc's mallopt only")
    assert speedups.keep_freed_heap_memory() is True
    assert speedups.keep_freed_heap_memory() is True  # idempotent
