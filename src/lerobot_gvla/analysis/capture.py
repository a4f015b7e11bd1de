"""Pooled hidden states of every VLM layer and every action-expert layer, by forward hooks.

The hooks are registered from outside on the policy's decoder layers (LeRobot's
``PiGemmaModel`` calls each layer as a module in the prefix-only pass and in every denoising
step of ``sample_actions``) and removed on exit; the policy's code is not touched. Hooks run in
registration order, so a layer that carries GVLA's MoA residual is seen *with* it (what the next
layer receives).

Pooling, per sample:

* VLM layer ``l``: the mean of layer ``l``'s output over the valid prefix tokens; with
  ``pool="observation"`` (default) the gripper prompt tokens at the front of the prefix are left
  out, so the probe reads what the gripper identity did to the image and language tokens rather
  than the prompt embedding itself; ``pool="all"`` keeps them. A token is valid when it attends to
  itself in the layer's 4-D attention mask (padding rows are fully masked).
* action-expert layer ``l``: the mean of layer ``l``'s output over the suffix (action) tokens,
  averaged over the denoising steps of the chunk.
"""

from __future__ import annotations

from collections import defaultdict

import torch
from torch import Tensor, nn

POOLS = ("observation", "all")


def vlm_layers(policy) -> nn.ModuleList:
    """The VLM (PaliGemma language model) decoder layers of a GVLA / pi0 / pi0.5 policy."""
    return policy.model.paligemma_with_expert.paligemma.model.language_model.layers


def expert_layers(policy) -> nn.ModuleList:
    """The action-expert (Gemma) decoder layers of a GVLA / pi0 / pi0.5 policy."""
    return policy.model.paligemma_with_expert.gemma_expert.model.layers


def prompt_token_count(config) -> int:
    """How many gripper tokens a GVLA config prepends to the prefix (0 for none / language)."""
    kind = getattr(config, "gripper_tokenizer", "none")
    if kind == "gvla":
        return sum(
            getattr(config, f"{level}_prompt_len")
            for level in ("platform", "type", "instance")
            if getattr(config, f"use_{level}_prompt")
        )
    if kind in ("mlp", "vqvae", "noise", "padding"):
        return config.resolved_baseline_num_tokens
    return 0


def _valid_tokens(mask: Tensor | None, x: Tensor) -> Tensor:
    """(B, L) booleans: tokens that attend to themselves in a (B, 1, L, L') additive mask."""
    if mask is None or mask.ndim != 4 or mask.shape[-2] != x.shape[1]:
        return torch.ones(x.shape[:2], dtype=torch.bool, device=x.device)
    q = mask.shape[-2]
    offset = mask.shape[-1] - q  # keys of a cached prefix come first
    diag = torch.diagonal(mask[:, 0, :, offset:], dim1=-2, dim2=-1)
    return diag == 0


class HiddenStateCapture:
    """Context manager collecting pooled per-layer hidden states of ``predict_action_chunk`` calls.

    Usage::

        with HiddenStateCapture(policy) as cap:
            policy.predict_action_chunk(batch, noise=noise)
            states = cap.pop()   # {"vlm": (n_vlm, B, d_vlm), "expert": (n_expert, B, d_expert)}

    ``pop()`` returns what the calls since the last ``pop()`` produced (one call per pop: the
    prefix pass fills the VLM layers once, each denoising step adds to the expert layers' mean).
    """

    def __init__(self, policy, pool: str = "observation"):
        if pool not in POOLS:
            raise ValueError(f"pool={pool!r} is not a pooling; valid: {', '.join(POOLS)}")
        self.policy = policy
        self.pool = pool
        self.skip = prompt_token_count(policy.config) if pool == "observation" else 0
        self._handles: list = []
        self._reset()

    def _reset(self) -> None:
        self._vlm: dict[int, Tensor] = {}
        self._expert_sum: dict[int, Tensor] = {}
        self._expert_n: dict[int, int] = defaultdict(int)

    def __enter__(self) -> HiddenStateCapture:
        for i, layer in enumerate(vlm_layers(self.policy)):
            self._handles.append(layer.register_forward_hook(self._vlm_hook(i), with_kwargs=True))
        for i, layer in enumerate(expert_layers(self.policy)):
            self._handles.append(layer.register_forward_hook(self._expert_hook(i), with_kwargs=True))
        return self

    def __exit__(self, *exc) -> None:
        for h in self._handles:
            h.remove()
        self._handles = []

    @staticmethod
    def _output(out) -> Tensor:
        return out if isinstance(out, Tensor) else out[0]

    def _vlm_hook(self, idx: int):
        def hook(module, args, kwargs, out):
            x = self._output(out).detach().float()
            valid = _valid_tokens(kwargs.get("attention_mask"), x)
            valid[:, : self.skip] = False
            w = valid.to(x.dtype)[..., None]
            self._vlm[idx] = ((x * w).sum(dim=1) / w.sum(dim=1).clamp_min(1.0)).cpu()

        return hook

    def _expert_hook(self, idx: int):
        def hook(module, args, kwargs, out):
            x = self._output(out).detach().float().mean(dim=1).cpu()
            self._expert_sum[idx] = x if idx not in self._expert_sum else self._expert_sum[idx] + x
            self._expert_n[idx] += 1

        return hook

    def pop(self) -> dict[str, Tensor]:
        """Pooled states since the last pop: ``{"vlm": (L_vlm, B, d), "expert": (L_exp, B, d)}``."""
        n_vlm, n_exp = len(vlm_layers(self.policy)), len(expert_layers(self.policy))
        if len(self._vlm) != n_vlm or len(self._expert_sum) != n_exp:
            raise RuntimeError(
                f"hidden-state capture saw {len(self._vlm)}/{n_vlm} VLM and {len(self._expert_sum)}/{n_exp} "
                "expert layers: run exactly one predict_action_chunk call between pops"
            )
        out = {
            "vlm": torch.stack([self._vlm[i] for i in range(n_vlm)]),
            "expert": torch.stack([self._expert_sum[i] / self._expert_n[i] for i in range(n_exp)]),
        }
        self._reset()
        return out
