"""A small multinomial logistic-regression probe (torch, full-batch L-BFGS, float64).

scikit-learn is not a dependency of the plugin; this is the same model as its
``LogisticRegression(multi_class="multinomial", penalty="l2")``: standardised features, a linear
layer with bias, cross-entropy plus ``l2 / 2 * ||W||^2`` (the bias is not penalised), minimised
to convergence with L-BFGS from zeros, so a fit is deterministic.
"""

from __future__ import annotations

from collections.abc import Hashable, Sequence
from dataclasses import dataclass

import numpy as np
import torch


@dataclass
class LogisticProbe:
    """A fitted probe: ``classes[argmax(((x - mean) / std) @ weight + bias)]``."""

    classes: list
    mean: np.ndarray
    std: np.ndarray
    weight: np.ndarray  # (d, C)
    bias: np.ndarray  # (C,)

    def logits(self, x) -> np.ndarray:
        z = (_as_np(x) - self.mean) / self.std
        return z @ self.weight + self.bias

    def predict(self, x) -> list:
        if len(self.classes) == 1:
            return [self.classes[0]] * len(_as_np(x))
        return [self.classes[i] for i in self.logits(x).argmax(axis=1)]


def _as_np(x) -> np.ndarray:
    if isinstance(x, torch.Tensor):
        x = x.detach().cpu().double().numpy()
    x = np.asarray(x, dtype=np.float64)
    if x.ndim != 2:
        raise ValueError(f"probe features must be (N, d), got shape {x.shape}")
    return x


def fit_logistic_probe(x, y: Sequence[Hashable], l2: float = 1e-2, max_iter: int = 200) -> LogisticProbe:
    """Fit the probe on features ``x`` ``(N, d)`` and labels ``y`` (any hashable values)."""
    feats = _as_np(x)
    labels = list(y)
    if feats.shape[0] != len(labels) or not labels:
        raise ValueError(
            f"the probe needs one label per sample: {feats.shape[0]} samples, {len(labels)} labels"
        )
    classes = list(dict.fromkeys(labels))
    mean = feats.mean(axis=0)
    std = feats.std(axis=0)
    std = np.where(std > 1e-12, std, 1.0)
    d, c = feats.shape[1], len(classes)
    if c == 1:
        return LogisticProbe(classes, mean, std, np.zeros((d, 1)), np.zeros(1))
    z = torch.from_numpy((feats - mean) / std)
    target = torch.tensor([classes.index(v) for v in labels])
    weight = torch.zeros(d, c, dtype=torch.float64, requires_grad=True)
    bias = torch.zeros(c, dtype=torch.float64, requires_grad=True)
    opt = torch.optim.LBFGS(
        [weight, bias], lr=1.0, max_iter=max_iter, tolerance_grad=1e-9, line_search_fn="strong_wolfe"
    )

    def closure():
        opt.zero_grad()
        loss = torch.nn.functional.cross_entropy(z @ weight + bias, target) + 0.5 * l2 * (weight**2).sum()
        loss.backward()
        return loss

    opt.step(closure)
    return LogisticProbe(classes, mean, std, weight.detach().numpy(), bias.detach().numpy())
