"""Dual mixture of adapters (paper section 4.2).

Two routers, each ``G(P) = Softmax(TopK(MLP(mean(P))))``: the platform router reads mean(P(r)) and
picks adapters from the sample's *platform* pool; the gripper router reads mean([P(g); P(u)]) and
picks from the sample's *gripper-type* pool. Each adapter is a bottleneck
``W_up(GeLU(W_down x))``; the weighted adapters are added to the action-expert stream as a
residual. Up-projections start at zero, so a fresh MoA adds exactly nothing.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
import torch.nn.functional as F
from torch import Tensor, nn


@dataclass
class Routing:
    """One router's decision for a batch."""

    pool: Tensor  # (B,) pool of each sample
    indices: Tensor  # (B, k) selected adapters inside the pool
    weights: Tensor  # (B, k) softmax over the selected logits
    gates: Tensor  # (B, A) dense gates (zeros outside the top-k)
    probs: Tensor | None = None  # (B, A) softmax over the whole pool (load-balance gradient)


class Router(nn.Module):
    """Softmax(TopK(MLP(x))) restricted to the sample's pool."""

    def __init__(self, in_dim: int, hidden_dim: int, num_pools: int, pool_size: int, top_k: int):
        super().__init__()
        if top_k > pool_size:
            raise ValueError(f"top_k ({top_k}) > pool size ({pool_size})")
        self.num_pools, self.pool_size, self.top_k = num_pools, pool_size, top_k
        self.mlp = nn.Sequential(
            nn.Linear(in_dim, hidden_dim), nn.GELU(), nn.Linear(hidden_dim, num_pools * pool_size)
        )

    def forward(self, x: Tensor, pool: Tensor) -> Routing:
        logits = self.mlp(x.float()).view(-1, self.num_pools, self.pool_size)
        # the sample's own pool (a gather: its backward is a scatter-add, no sort)
        logits = logits.gather(1, pool.view(-1, 1, 1).expand(-1, 1, self.pool_size)).squeeze(1)  # (B, A)
        top, idx = logits.topk(self.top_k, dim=-1)
        weights = top.softmax(dim=-1)
        gates = torch.zeros_like(logits).scatter(-1, idx, weights)
        return Routing(pool=pool, indices=idx, weights=weights, gates=gates, probs=logits.softmax(dim=-1))


class AdapterPools(nn.Module):
    """``num_pools`` pools of ``pool_size`` bottleneck adapters on a ``dim``-wide stream."""

    def __init__(self, num_pools: int, pool_size: int, dim: int, bottleneck: int):
        super().__init__()
        self.down_weight = nn.Parameter(torch.empty(num_pools, pool_size, dim, bottleneck))
        self.down_bias = nn.Parameter(torch.zeros(num_pools, pool_size, bottleneck))
        self.up_weight = nn.Parameter(torch.zeros(num_pools, pool_size, bottleneck, dim))
        self.up_bias = nn.Parameter(torch.zeros(num_pools, pool_size, dim))
        nn.init.normal_(self.down_weight, std=dim**-0.5)

    def forward(self, x: Tensor, routing: Routing) -> Tensor:
        """sum_i G_i * A_i(x) over each sample's selected adapters; x: (B, S, d)."""
        pool = routing.pool[:, None]  # (B, 1)
        idx = routing.indices  # (B, k)
        dtype = x.dtype
        x = x.to(self.down_weight.dtype)
        w_down, b_down = self.down_weight[pool, idx], self.down_bias[pool, idx]  # (B,k,d,b), (B,k,b)
        w_up, b_up = self.up_weight[pool, idx], self.up_bias[pool, idx]  # (B,k,b,d), (B,k,d)
        h = F.gelu(torch.einsum("bsd,bkde->bkse", x, w_down) + b_down[:, :, None, :])
        y = torch.einsum("bkse,bked->bksd", h, w_up) + b_up[:, :, None, :]
        return (y * routing.weights[:, :, None, None].to(y.dtype)).sum(dim=1).to(dtype)


class DualMoA(nn.Module):
    """Platform MoA + gripper MoA at one action-expert layer."""

    def __init__(
        self,
        *,
        dim: int,
        key_dim: int,
        num_platforms: int,
        num_types: int,
        platform_pool_size: int,
        gripper_pool_size: int,
        top_k: int,
        bottleneck: int,
        router_hidden_dim: int,
        use_platform: bool = True,
        use_gripper: bool = True,
    ):
        super().__init__()
        self.use_platform, self.use_gripper = use_platform, use_gripper
        if use_platform:
            self.platform_router = Router(
                key_dim, router_hidden_dim, num_platforms, platform_pool_size, top_k
            )
            self.platform_adapters = AdapterPools(num_platforms, platform_pool_size, dim, bottleneck)
        if use_gripper:
            self.gripper_router = Router(key_dim, router_hidden_dim, num_types, gripper_pool_size, top_k)
            self.gripper_adapters = AdapterPools(num_types, gripper_pool_size, dim, bottleneck)

    def route(self, platform_key: Tensor, gripper_key: Tensor, platform: Tensor, gtype: Tensor) -> dict:
        out = {}
        if self.use_platform:
            out["platform"] = self.platform_router(platform_key, platform)
        if self.use_gripper:
            out["gripper"] = self.gripper_router(gripper_key, gtype)
        return out

    def delta(self, x: Tensor, routes: dict) -> Tensor:
        """x + delta(x) is the layer's new output (reference form; see ``prepare``)."""
        dx = torch.zeros_like(x)
        if "platform" in routes:
            dx = dx + self.platform_adapters(x, routes["platform"])
        if "gripper" in routes:
            dx = dx + self.gripper_adapters(x, routes["gripper"])
        return dx

    def prepare(self, routes: dict) -> FusedDelta:
        """The same delta with each sample's selected adapters gathered and fused once.

        The routing depends on the gripper only, so it is fixed for a whole forward pass or a whole
        action chunk (all denoising steps): gather the 2k selected adapters of each sample once,
        fold the gates into W_up, and every call is two batched matmuls.
        """
        downs, down_bias, ups, up_bias, gates = [], [], [], [], []
        for name, pools in (("platform", "platform_adapters"), ("gripper", "gripper_adapters")):
            if name not in routes:
                continue
            adapters, r = getattr(self, pools), routes[name]
            bsize, k = r.indices.shape
            # one index per selected adapter into the (pool, adapter) rows: index_select's backward
            # is an index_add (no sort), cheaper than advanced indexing's index_put
            flat = (r.pool[:, None] * adapters.down_weight.shape[1] + r.indices).reshape(-1)
            for out, param in zip(
                (downs, down_bias, ups, up_bias),
                (adapters.down_weight, adapters.down_bias, adapters.up_weight, adapters.up_bias),
                strict=True,
            ):
                rows = param.flatten(0, 1).index_select(0, flat)
                out.append(rows.view(bsize, k, *rows.shape[1:]))
            gates.append(r.weights.to(adapters.up_weight.dtype))
        w = torch.cat(gates, dim=1) if len(gates) > 1 else gates[0]  # (B, K)
        cat = (lambda parts: torch.cat(parts, dim=1)) if len(gates) > 1 else (lambda parts: parts[0])
        w_down, w_up = cat(downs), cat(ups)  # (B, K, d, b), (B, K, b, d)
        bsize, k, d, b = w_down.shape
        return FusedDelta(
            w_down=w_down.permute(0, 2, 1, 3).reshape(bsize, d, k * b),
            b_down=cat(down_bias).reshape(bsize, 1, k * b),
            w_up=(w_up * w[..., None, None]).reshape(bsize, k * b, d),
            b_up=torch.bmm(w[:, None, :], cat(up_bias)),  # (B, 1, d): sum_i w_i b_up_i
        )


@dataclass
class FusedDelta:
    """delta(x) = GeLU(x W_down + b_down) W_up + b_up with per-sample, gate-weighted matrices."""

    w_down: Tensor  # (B, d, K*b)
    b_down: Tensor  # (B, 1, K*b)
    w_up: Tensor  # (B, K*b, d)
    b_up: Tensor  # (B, 1, d)

    def __call__(self, x: Tensor) -> Tensor:
        dtype = x.dtype
        if dtype != self.w_down.dtype:
            x = x.to(self.w_down.dtype)
        y = torch.baddbmm(self.b_up, F.gelu(torch.baddbmm(self.b_down, x, self.w_down)), self.w_up)
        return y if y.dtype == dtype else y.to(dtype)


def _pool_frequencies(routing: Routing, num_pools: int) -> Tensor:
    """(num_pools, A) activation frequencies of every pool (zeros for a pool without samples).

    The value is the hard frequency; its gradient is taken straight through from k times the mean
    dense router probabilities of the pool. Sums over a pool's samples are one matmul with the
    one-hot pool matrix (no data-dependent shapes, no host sync).
    """
    gates = routing.gates
    soft_src = routing.probs if routing.probs is not None else gates
    top_k = routing.indices.shape[1]
    hits = torch.zeros_like(soft_src).scatter_(-1, routing.indices, 1.0)
    onehot = F.one_hot(routing.pool, num_pools).to(soft_src.dtype)  # (B, P)
    sums = onehot.t() @ torch.cat([hits, soft_src * top_k], dim=1)  # (P, 2A)
    counts = onehot.sum(dim=0).clamp_min(1.0)[:, None]
    freq, soft = (sums / counts).split(gates.shape[1], dim=1)
    return freq.detach().float() + (soft - soft.detach()).float()


def activation_frequency(routing: Routing, num_pools: int) -> tuple[Tensor, Tensor]:
    """alpha of the paper's eq. 10 for every pool that has samples in the batch.

    Returns (pool ids present, (P_present, A) frequencies): ``alpha[p, i]`` is the fraction of pool
    ``p``'s samples whose top-k includes adapter ``i`` (each row sums to k). The hard count has no
    gradient, so its gradient is taken straight through from k times the mean dense router
    probabilities of the pool (same expectation scale): the value is exactly the frequency.
    """
    present = torch.nonzero(torch.bincount(routing.pool, minlength=num_pools) > 0).flatten()
    return present, _pool_frequencies(routing, num_pools)[present]


def load_balance_floor(pool_size: int, top_k: int) -> float:
    """The lowest value Var(alpha) can take in a pool whose samples all have the same router input.

    A router's input is a function of the gripper alone, so every sample of such a pool (every
    platform pool, a type pool serving a single gripper instance) selects the same k adapters: alpha
    is k ones and A - k zeros, whose (population) variance is k (A - k) / A^2.
    """
    return top_k * (pool_size - top_k) / pool_size**2


def load_balance_loss(routes: list[dict], num_pools: dict[str, int]) -> Tensor:
    """The paper's L_LB (eq. 10), averaged over the MoA layers.

    Per router: sum over the pools of Var(alpha_pool) divided by the number of pools of that
    router (|R| platforms, |G| gripper types); a pool without samples in the batch contributes 0.
    The two routers' terms are added. See :func:`activation_frequency` for alpha and
    :func:`load_balance_floor` for the value a pool served by one gripper cannot go below.
    """
    total = None
    for layer_routes in routes:
        for name, routing in layer_routes.items():
            # every pool: one without samples has alpha = 0, so Var = 0 (it contributes nothing)
            alpha = _pool_frequencies(routing, num_pools[name])
            term = alpha.var(dim=1, unbiased=False).sum() / num_pools[name]
            total = term if total is None else total + term
    if total is None:
        return torch.zeros(())
    return total / max(len(routes), 1)
