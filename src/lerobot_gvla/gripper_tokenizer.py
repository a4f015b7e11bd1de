"""Multi-gripper tokenizer (paper section 4.1) and the baseline gripper encoders.

``gvla``: three learnable soft-prompt tables, P(r) per platform (p_r tokens), P(g) per gripper type
(p_g) and P(u) per gripper instance (p_u), concatenated as [P(r); P(g); P(u)] (eq. 1) and
prepended to the embedded observation (eq. 2). Their means also key the MoA routers.

Baselines (same token budget, no MoA): ``mlp`` (an MLP on the numeric gripper descriptor),
``vqvae`` (a VQ-VAE over descriptors, its quantized codes projected to tokens), ``noise`` (fresh
Gaussian tokens, no information), ``padding`` (one learnable token sequence shared by every
gripper). ``language`` puts the gripper's description in the text prompt (done by the processor)
and ``none`` adds nothing.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import torch
import torch.nn.functional as F
from torch import Tensor, nn


@dataclass
class GripperIds:
    """Gripper identity of a batch, as indices into the *checkpoint's* vocabulary."""

    platform: Tensor  # (B,) int64
    type: Tensor
    instance: Tensor


@dataclass
class GripperEncoding:
    tokens: Tensor | None = None  # (B, p, d) prepended to the prefix
    platform_key: Tensor | None = None  # (B, d) router input mean(P(r))
    gripper_key: Tensor | None = None  # (B, d) router input mean([P(g); P(u)])
    losses: dict[str, Tensor] = field(default_factory=dict)  # auxiliary losses (VQ-VAE)


class SoftPrompts(nn.Module):
    """P(r), P(g), P(u) tables (paper eq. 1-2) and the router keys derived from them.

    A level switched off (the ``without P(r)`` / ``P(g)`` / ``P(u)`` ablations) has no table at all:
    its tokens are not prepended and it is removed from the router keys. The platform key is
    mean(P(r)) (zeros without P(r)); the gripper key is mean([P(g); P(u)]) over the levels that are
    on (zeros when both are off). A zero key makes the router's choice inside the sample's pool a
    learned constant of that pool: the pool itself is still picked by the sample's id.
    """

    def __init__(
        self,
        *,
        dim: int,
        num_platforms: int,
        num_types: int,
        num_instances: int,
        platform_len: int,
        type_len: int,
        instance_len: int,
        init_std: float,
        use_platform: bool = True,
        use_type: bool = True,
        use_instance: bool = True,
    ):
        super().__init__()
        self.dim = dim
        self.use = {"platform": use_platform, "type": use_type, "instance": use_instance}
        sizes = {
            "platform": (num_platforms, platform_len),
            "type": (num_types, type_len),
            "instance": (num_instances, instance_len),
        }
        for level, (rows, length) in sizes.items():
            table = nn.Parameter(torch.randn(rows, length, dim) * init_std) if self.use[level] else None
            self.register_parameter(f"{level}_prompts", table)
        self.register_buffer("_anchor", torch.zeros(()), persistent=False)  # device / dtype

    def level_prompts(self, ids: GripperIds) -> dict[str, Tensor]:
        """Each switched-on level's prompt tokens for the batch: level -> (B, p_level, d)."""
        out = {}
        for level in ("platform", "type", "instance"):
            table = getattr(self, f"{level}_prompts")
            if table is not None:
                out[level] = table[getattr(ids, level)]
        return out

    def forward(self, ids: GripperIds) -> GripperEncoding:
        parts = self.level_prompts(ids)
        tokens = torch.cat(list(parts.values()), dim=1) if parts else None
        bsize = ids.instance.shape[0]
        dtype = next((t.dtype for t in parts.values()), self._anchor.dtype)
        zeros = torch.zeros(bsize, self.dim, device=self._anchor.device, dtype=dtype)
        platform_key = parts["platform"].mean(dim=1) if "platform" in parts else zeros
        gripper_parts = [parts[lv] for lv in ("type", "instance") if lv in parts]
        gripper_key = torch.cat(gripper_parts, dim=1).mean(dim=1) if gripper_parts else zeros
        return GripperEncoding(tokens=tokens, platform_key=platform_key, gripper_key=gripper_key)


def _mlp(in_dim: int, hidden: int, out_dim: int) -> nn.Sequential:
    return nn.Sequential(
        nn.Linear(in_dim, hidden), nn.GELU(), nn.Linear(hidden, hidden), nn.GELU(), nn.Linear(hidden, out_dim)
    )


class DescriptorTable(nn.Module):
    """Per-instance numeric descriptors, standardised over the vocabulary (rebuilt from config)."""

    def __init__(self, descriptors: list[list[float]]):
        super().__init__()
        table = torch.tensor(descriptors, dtype=torch.float32)
        self.register_buffer("table", table, persistent=False)
        self.register_buffer("mean", table.mean(dim=0), persistent=False)
        self.register_buffer("std", table.std(dim=0, unbiased=False).clamp_min(1e-3), persistent=False)

    def forward(self, instance: Tensor) -> Tensor:
        return (self.table[instance] - self.mean) / self.std


class MLPGripperEncoder(nn.Module):
    """Baseline: an MLP maps the gripper descriptor to prompt tokens."""

    def __init__(self, descriptors: list[list[float]], dim: int, num_tokens: int, hidden: int):
        super().__init__()
        self.descriptors = DescriptorTable(descriptors)
        self.num_tokens, self.dim = num_tokens, dim
        self.net = _mlp(len(descriptors[0]), hidden, num_tokens * dim)

    def forward(self, ids: GripperIds) -> GripperEncoding:
        x = self.descriptors(ids.instance)
        return GripperEncoding(tokens=self.net(x).view(-1, self.num_tokens, self.dim))


class VQVAEGripperEncoder(nn.Module):
    """Baseline: a VQ-VAE over descriptors; the quantized codes, projected, are the tokens."""

    def __init__(
        self,
        descriptors: list[list[float]],
        dim: int,
        num_tokens: int,
        hidden: int,
        codebook_size: int,
        code_dim: int,
        commitment: float,
    ):
        super().__init__()
        self.descriptors = DescriptorTable(descriptors)
        in_dim = len(descriptors[0])
        self.num_tokens, self.code_dim, self.commitment = num_tokens, code_dim, commitment
        self.encoder = _mlp(in_dim, hidden, num_tokens * code_dim)
        self.decoder = _mlp(num_tokens * code_dim, hidden, in_dim)
        self.codebook = nn.Embedding(codebook_size, code_dim)
        nn.init.uniform_(self.codebook.weight, -1.0 / codebook_size, 1.0 / codebook_size)
        self.proj = nn.Linear(code_dim, dim)

    def quantize(self, z: Tensor) -> tuple[Tensor, Tensor]:
        flat = z.reshape(-1, self.code_dim)
        codes = torch.cdist(flat, self.codebook.weight).argmin(dim=-1)
        return self.codebook(codes).view_as(z), codes.view(z.shape[:-1])

    def forward(self, ids: GripperIds) -> GripperEncoding:
        x = self.descriptors(ids.instance)
        z = self.encoder(x).view(-1, self.num_tokens, self.code_dim)
        q, _ = self.quantize(z)
        codebook_loss = F.mse_loss(q, z.detach())
        commit_loss = F.mse_loss(z, q.detach())
        q_st = z + (q - z).detach()  # straight-through
        recon = self.decoder(q_st.flatten(1))
        loss = F.mse_loss(recon, x) + codebook_loss + self.commitment * commit_loss
        return GripperEncoding(tokens=self.proj(q_st), losses={"loss_vq": loss})


class NoiseGripperEncoder(nn.Module):
    """Baseline: uninformative Gaussian tokens, drawn afresh each call."""

    def __init__(self, dim: int, num_tokens: int, std: float):
        super().__init__()
        self.dim, self.num_tokens, self.std = dim, num_tokens, std
        self.register_buffer("_anchor", torch.zeros(()), persistent=False)  # device / dtype

    def forward(self, ids: GripperIds) -> GripperEncoding:
        shape = (ids.instance.shape[0], self.num_tokens, self.dim)
        return GripperEncoding(tokens=torch.randn(shape, device=self._anchor.device) * self.std)


class PaddingGripperEncoder(nn.Module):
    """Baseline: one learnable token sequence, identical for every gripper."""

    def __init__(self, dim: int, num_tokens: int, init_std: float):
        super().__init__()
        self.tokens = nn.Parameter(torch.randn(1, num_tokens, dim) * init_std)

    def forward(self, ids: GripperIds) -> GripperEncoding:
        return GripperEncoding(tokens=self.tokens.expand(ids.instance.shape[0], -1, -1))


def build_gripper_conditioner(config, dim: int) -> nn.Module | None:
    """The gripper encoder selected by ``config.gripper_tokenizer`` (None for none / language)."""
    vocab = config.gripper_vocabulary
    kind = config.gripper_tokenizer
    n_tok = config.resolved_baseline_num_tokens
    if kind == "gvla":
        return SoftPrompts(
            dim=dim,
            num_platforms=len(vocab["platform"]),
            num_types=len(vocab["type"]),
            num_instances=len(vocab["instance"]),
            platform_len=config.platform_prompt_len,
            type_len=config.type_prompt_len,
            instance_len=config.instance_prompt_len,
            init_std=config.prompt_init_std,
            use_platform=config.use_platform_prompt,
            use_type=config.use_type_prompt,
            use_instance=config.use_instance_prompt,
        )
    if kind in ("mlp", "vqvae"):
        descriptors = [config.gripper_descriptors[n] for n in vocab["instance"]]
        if kind == "mlp":
            return MLPGripperEncoder(descriptors, dim, n_tok, config.baseline_hidden_dim)
        return VQVAEGripperEncoder(
            descriptors,
            dim,
            n_tok,
            config.baseline_hidden_dim,
            config.vq_codebook_size,
            config.vq_code_dim,
            config.vq_commitment,
        )
    if kind == "noise":
        return NoiseGripperEncoder(dim, n_tok, config.noise_token_std)
    if kind == "padding":
        return PaddingGripperEncoder(dim, n_tok, config.prompt_init_std)
    return None
