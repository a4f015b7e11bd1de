"""The checkpoint's own action normaliser, as a raw -> normalised map for PE and CAPD.

PE and CAPD in dataset units mix metres, radians and the +-1 gripper command, so whichever
dimension has the largest raw scale (the gripper command) dominates both. The paper's policy is
trained and predicts in its normaliser's space, where every action dimension has a comparable
scale; :class:`ActionNormalizer` maps raw actions into that space.

It does not re-implement any normalisation mode: it copies the action statistics and mode out of
the checkpoint's LeRobot pipelines (the postprocessor's ``UnnormalizerProcessorStep``, the one that
turns the policy's output into dataset units, else the preprocessor's ``NormalizerProcessorStep``)
into a private ``NormalizerProcessorStep`` and runs LeRobot's forward transform, so MEAN_STD,
MIN_MAX, QUANTILES and QUANTILE10 mean exactly what they mean in training. The copy is private
because LeRobot's step moves its statistics to the device / dtype of whatever it last saw; the
pipeline the predictor uses is left untouched.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
from lerobot.configs.types import FeatureType, NormalizationMode, PolicyFeature
from lerobot.processor import (
    NormalizerProcessorStep,
    TransitionKey,
    UnnormalizerProcessorStep,
    create_transition,
)
from lerobot.utils.constants import ACTION

# the statistics each mode reads (what analysis.json records next to the mode)
_MODE_STATS: dict[NormalizationMode, tuple[str, ...]] = {
    NormalizationMode.MEAN_STD: ("mean", "std"),
    NormalizationMode.MIN_MAX: ("min", "max"),
    NormalizationMode.QUANTILES: ("q01", "q99"),
    NormalizationMode.QUANTILE10: ("q10", "q90"),
    NormalizationMode.IDENTITY: (),
}


@dataclass(frozen=True)
class ActionNormalizer:
    """Raw (dataset-unit) actions ``(..., D)`` -> the policy's normalised action space.

    Build one with :meth:`from_pipelines` (a loaded checkpoint) or :meth:`from_stats` (given
    statistics); call it on a numpy array or a tensor, get a float64 numpy array of the same shape.
    """

    mode: NormalizationMode
    stats: dict[str, np.ndarray]
    eps: float
    source: str
    _step: NormalizerProcessorStep | None

    @classmethod
    def from_stats(
        cls,
        mode: NormalizationMode | str,
        stats: Mapping[str, Any],
        *,
        eps: float = 1e-8,
        source: str = "given statistics",
    ) -> ActionNormalizer:
        """A normaliser of ``mode`` with per-dimension ``stats`` (e.g. ``{"mean": [...], "std": [...]}``)."""
        mode = NormalizationMode(mode)
        needed = _MODE_STATS[mode]
        missing = [k for k in needed if k not in stats]
        if missing:
            raise ValueError(
                f"{mode.value} action normalisation needs the statistics {missing}; got {sorted(stats)}"
            )
        # float64 so the analysis adds no rounding of its own; only the mode's statistics are kept
        kept = {k: np.asarray(stats[k], dtype=np.float64).reshape(-1) for k in needed}
        dims = {v.shape[0] for v in kept.values()}
        if len(dims) > 1:
            raise ValueError(f"the action statistics disagree on the action dimension: {dims}")
        if mode == NormalizationMode.IDENTITY:
            return cls(mode=mode, stats={}, eps=eps, source=source, _step=None)
        (dim,) = dims
        step = NormalizerProcessorStep(
            features={ACTION: PolicyFeature(type=FeatureType.ACTION, shape=(dim,))},
            norm_map={FeatureType.ACTION: mode},
            stats={ACTION: kept},
            eps=eps,
            device="cpu",
            dtype=torch.float64,
        )
        return cls(mode=mode, stats=kept, eps=eps, source=source, _step=step)

    @classmethod
    def identity(cls, source: str) -> ActionNormalizer:
        """No normalisation (the checkpoint normalises no action): normalised == raw."""
        return cls(mode=NormalizationMode.IDENTITY, stats={}, eps=0.0, source=source, _step=None)

    @classmethod
    def from_pipelines(cls, preprocessor: Any, postprocessor: Any) -> ActionNormalizer:
        """The action normalisation a loaded checkpoint's postprocessor undoes.

        The postprocessor's ``UnnormalizerProcessorStep`` is the authority (it is what maps the
        policy's output to dataset units); the preprocessor's ``NormalizerProcessorStep`` (the
        training target's normalisation, the same statistics) is the fallback. Neither with action
        statistics: the identity, with the reason in ``source``.
        """
        candidates = [
            (s, "postprocessor unnormalizer_processor")
            for s in _steps(postprocessor)
            if isinstance(s, UnnormalizerProcessorStep)
        ] + [
            (s, "preprocessor normalizer_processor")
            for s in _steps(preprocessor)
            if isinstance(s, NormalizerProcessorStep)
        ]
        for step, where in candidates:
            mode = NormalizationMode(step.norm_map.get(FeatureType.ACTION, NormalizationMode.IDENTITY))
            # state_dict() holds the statistics the step actually applies (loaded from the checkpoint's
            # safetensors, or an explicit override), under "action.<stat>"
            prefix = f"{ACTION}."
            stats = {
                k[len(prefix) :]: v.detach().cpu().double().numpy()
                for k, v in step.state_dict().items()
                if k.startswith(prefix)
            }
            if mode == NormalizationMode.IDENTITY:
                return cls.identity(f"{where} (action mode IDENTITY)")
            if stats:
                return cls.from_stats(mode, stats, eps=float(step.eps), source=where)
        return cls.identity("no action normaliser in the checkpoint's pipelines")

    @property
    def is_identity(self) -> bool:
        return self._step is None

    def __call__(self, actions: Any) -> np.ndarray:
        """``actions`` ``(..., D)`` in dataset units -> normalised, float64 numpy, same shape."""
        a = (
            actions.detach().cpu().double()
            if isinstance(actions, torch.Tensor)
            else torch.as_tensor(np.asarray(actions, dtype=np.float64))
        )
        if self._step is None:
            return a.numpy().copy()  # a float64 input tensor would otherwise be aliased
        dim = next(iter(self.stats.values())).shape[0]
        if a.shape[-1] != dim:
            raise ValueError(f"actions have {a.shape[-1]} dimensions; the normaliser's statistics have {dim}")
        # LeRobot's own forward transform (the step's public call on a transition holding the action)
        out = self._step(create_transition(action=a))[TransitionKey.ACTION]
        return out.detach().cpu().double().numpy()

    def describe(self) -> dict[str, Any]:
        """What ``analysis.json`` records: mode, where it came from and the statistics used."""
        return {
            "mode": self.mode.value,
            "source": self.source,
            "eps": self.eps,
            "stats": {k: v.tolist() for k, v in self.stats.items()},
        }


def _steps(pipeline: Any) -> Iterable[Any]:
    return list(getattr(pipeline, "steps", []) or [])
