"""Gripper encodings of a checkpoint's tokenizer, one row per gripper instance (the heatmaps).

What an encoding is, per ``gripper_tokenizer``:

* ``gvla``: the soft prompts ``[P(r); P(g); P(u)]`` of the instance (its platform's, its type's
  and its own rows, the levels the checkpoint has), flattened;
* ``mlp`` / ``vqvae``: the prefix tokens the baseline encoder makes from the instance's descriptor
  (for ``vqvae`` the projected quantized codes), flattened;
* ``language``: the mean, over the description's tokens, of the VLM's text embeddings of the
  instance's description (the text that baseline writes into the prompt);
* ``padding``: the shared token sequence (identical for every instance);
* ``noise``: one draw of the noise tokens per instance (seeded), uninformative by design;
* ``none``: no encoding.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import Tensor

from ..gripper_tokenizer import GripperIds

NO_ENCODING = {"none": "gripper_tokenizer=none adds no gripper encoding"}


@torch.no_grad()
def gripper_encodings(
    policy, grippers: Sequence[tuple[str, str]], seed: int = 0, tokenizer=None
) -> tuple[Tensor | None, str | None]:
    """``(M, F)`` encodings of ``grippers`` ((platform, instance) names), or (None, reason).

    ``tokenizer`` (the checkpoint's text tokenizer) is needed for ``language`` only.
    """
    cfg = policy.config
    kind = cfg.gripper_tokenizer
    if kind in NO_ENCODING:
        return None, NO_ENCODING[kind]
    vocab = cfg.gripper_vocabulary
    types = [cfg.gripper_instance_types[inst] for _, inst in grippers]
    if kind == "language":
        if tokenizer is None:
            return None, "the language baseline's encodings need the checkpoint's text tokenizer"
        descriptions = cfg.gripper_descriptions or {}
        rows = []
        embed = policy.model.paligemma_with_expert.embed_language_tokens
        device = policy.model.action_in_proj.weight.device
        for _, inst in grippers:
            text = descriptions.get(inst) or inst.replace("_", " ")
            ids = tokenizer(text, add_special_tokens=False, return_tensors="pt")["input_ids"].to(device)
            rows.append(embed(ids)[0].float().mean(dim=0).cpu())
        return torch.stack(rows), None
    device = policy.model.action_in_proj.weight.device
    ids = GripperIds(
        platform=torch.tensor([vocab["platform"].index(p) for p, _ in grippers], device=device),
        type=torch.tensor([vocab["type"].index(t) for t in types], device=device),
        instance=torch.tensor([vocab["instance"].index(i) for _, i in grippers], device=device),
    )
    state = torch.random.get_rng_state()
    torch.manual_seed(seed)
    try:
        enc = policy.gripper_conditioner(ids)
    finally:
        torch.random.set_rng_state(state)
    if enc.tokens is None:
        return None, f"gripper_tokenizer={kind} with every prompt level switched off makes no tokens"
    return enc.tokens.detach().float().flatten(1).cpu(), None
