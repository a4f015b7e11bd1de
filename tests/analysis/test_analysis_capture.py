"""Hidden-state capture by forward hooks, checked against the language model's own hidden states."""

from __future__ import annotations

import pytest
import torch
from analysis_testlib import make_policy
from gvla_helpers import model_batch
from lerobot.policies.pi05.modeling_pi05 import make_att_2d_masks

from lerobot_gvla.analysis.capture import HiddenStateCapture, prompt_token_count


def _reference_vlm_states(policy, batch, skip: int) -> list[torch.Tensor]:
    """Per-layer means over valid prefix tokens from position ``skip``, via output_hidden_states."""
    from lerobot_gvla.modeling_gvla import GVLAPolicy

    images, img_masks, tokens, masks, _ = policy._backbone_inputs(batch)
    ids = GVLAPolicy._gripper_ids(policy, batch)
    ctx, _, _ = policy._gripper_context(ids, capture=None)
    with policy.model.gripper_context(ctx):
        embs, pad, att = policy.model.embed_prefix(images, img_masks, tokens, masks)
    att4d = torch.where(make_att_2d_masks(pad, att)[:, None], 0.0, -2.3819763e38)
    lm = policy.model.paligemma_with_expert.paligemma.model.language_model
    out = lm.forward(
        inputs_embeds=embs,
        attention_mask=att4d,
        position_ids=torch.cumsum(pad, 1) - 1,
        output_hidden_states=True,
    )
    valid = pad.clone()
    valid[:, :skip] = False
    w = valid.float()[..., None]
    # hidden_states: the embeddings, then each layer's output (the last one after the final norm)
    return [(h * w).sum(1) / w.sum(1) for h in out.hidden_states[1 : len(lm.layers)]]


@pytest.mark.parametrize(("tokenizer", "pool"), [("none", "all"), ("gvla", "observation"), ("gvla", "all")])
def test_pooled_vlm_states_match_the_language_models_hidden_states(tokenizer, pool):
    policy = make_policy(gripper_tokenizer=tokenizer)
    policy.eval()
    batch = model_batch(3)
    layers = [*policy.model.paligemma_with_expert.paligemma.model.language_model.layers]
    layers += [*policy.model.paligemma_with_expert.gemma_expert.model.layers]
    hooks_before = [len(layer._forward_hooks) for layer in layers]
    skip = prompt_token_count(policy.config) if pool == "observation" else 0
    assert skip == (6 if (tokenizer, pool) == ("gvla", "observation") else 0)
    with HiddenStateCapture(policy, pool=pool) as cap:
        policy.predict_action_chunk(batch, noise=torch.randn(3, 4, 32))
        states = cap.pop()
    assert states["vlm"].shape == (2, 3, 64) and states["expert"].shape == (2, 3, 32)
    with torch.no_grad():
        reference = _reference_vlm_states(policy, batch, skip)
    for layer, ref in enumerate(reference):  # every layer but the last, whose reference is normed
        torch.testing.assert_close(states["vlm"][layer], ref, rtol=1e-4, atol=1e-5)
    # the hooks are gone after the block
    assert [len(layer._forward_hooks) for layer in layers] == hooks_before
    with pytest.raises(RuntimeError, match="exactly one predict_action_chunk"):
        cap.pop()


def test_expert_states_see_the_moa_residual():
    policy = make_policy()
    policy.eval()
    with torch.no_grad():
        for moa in policy.moa.values():
            moa.gripper_adapters.up_weight.normal_(std=0.5)
    batch = model_batch(2, grippers=[("franka_panda", "franka_hand")] * 2)
    noise = torch.randn(2, 4, 32)
    with HiddenStateCapture(policy) as cap:
        policy.predict_action_chunk(batch, noise=noise, num_steps=1)
        with_moa = cap.pop()
        with torch.no_grad():
            for moa in policy.moa.values():
                moa.gripper_adapters.up_weight.zero_()
        policy.predict_action_chunk(batch, noise=noise, num_steps=1)
        without = cap.pop()
    # the MoA sits on the last expert layer: in one denoising step only its captured output changes
    assert torch.equal(with_moa["vlm"], without["vlm"])
    assert torch.equal(with_moa["expert"][0], without["expert"][0])
    assert not torch.allclose(with_moa["expert"][1], without["expert"][1])
    with pytest.raises(ValueError, match="valid: observation, all"):
        HiddenStateCapture(policy, pool="tokens")
