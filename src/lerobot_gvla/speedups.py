"""Faster ways to compute the same training step and action chunk (each one switchable in the config).

Measured on the tiny pi0.5 training step on a 2-core CPU (``bench/bench_train_throughput.py``,
docs/policy.md); each keeps what is computed, up to float rounding:

* :func:`trim_language_padding` (``trim_language_padding``): the tokenizer pads every prompt to
  ``tokenizer_max_length`` and the model masks the padding out of attention, so the padded columns
  cost time and change nothing. A batch keeps the columns up to its longest prompt.
* :func:`fused_attention` (``attention_implementation="sdpa"``): LeRobot's pi0 / pi0.5 joint layer
  calls transformers' explicit ``softmax(QK^T / sqrt(d) + mask) V``; in this scope the same call runs
  ``torch.nn.functional.scaled_dot_product_attention`` with the same additive mask and scale (one
  fused kernel forward and backward instead of four full-size attention matrices).
* :func:`keep_freed_heap_memory` (``cpu_allocator_tuning``): glibc hands freed heap memory back to
  the system and takes it again on the next step: tens of thousands of page faults per tiny training
  step. Raising its trim and mmap thresholds keeps that memory in the process.
"""

from __future__ import annotations

import contextlib
import ctypes
import logging
import threading
from collections.abc import Iterator

import torch
import torch.nn.functional as F
from torch import Tensor
from transformers.models.gemma import modeling_gemma

logger = logging.getLogger(__name__)

# glibc's mallopt parameters (malloc.h) and the values set: freed memory stays in the heap up to
# 1 GiB above what is in use, and blocks below 32 MiB come from the heap instead of their own mmap.
_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3
TRIM_THRESHOLD_BYTES, MMAP_THRESHOLD_BYTES = 1 << 30, 32 << 20

_allocator_tuned: bool | None = None
_swap_lock = threading.RLock()
_swap_depth = 0
_swapped_out = None  # what the outermost scope replaced, put back when it exits


def trim_language_padding(tokens: Tensor, masks: Tensor) -> tuple[Tensor, Tensor]:
    """``tokens`` / ``masks`` (B, L) without the trailing columns that are padding in every row.

    Right-padded prompts only (the GVLA tokenizer step pads on the right): a column after the last
    valid token of every row is masked out of attention, and the positions of the valid tokens come
    from the cumulative sum of the mask, so dropping it leaves every valid token's computation as it
    was. At least one column is kept.
    """
    if tokens.ndim != 2 or masks.shape != tokens.shape:
        return tokens, masks
    valid_columns = masks.bool().any(dim=0)
    keep = int(valid_columns.nonzero().max()) + 1 if bool(valid_columns.any()) else 1
    if keep == tokens.shape[1]:
        return tokens, masks
    return tokens[:, :keep], masks[:, :keep]


def sdpa_attention_forward(
    module: torch.nn.Module,
    query: Tensor,
    key: Tensor,
    value: Tensor,
    attention_mask: Tensor | None,
    scaling: float,
    dropout: float = 0.0,
    **kwargs,
) -> tuple[Tensor, None]:
    """transformers' ``eager_attention_forward`` contract, computed by torch's fused attention.

    Returns ``(output (B, L, H, D), None)``: no attention weights (nobody reads them in pi0 / pi0.5).
    """
    groups = getattr(module, "num_key_value_groups", 1)
    key = modeling_gemma.repeat_kv(key, groups)
    value = modeling_gemma.repeat_kv(value, groups)
    if attention_mask is not None:
        attention_mask = attention_mask[:, :, :, : key.shape[-2]]
        if attention_mask.dtype != torch.bool:  # additive (0 / large negative), as eager adds it
            attention_mask = attention_mask.to(query.dtype)
    out = F.scaled_dot_product_attention(
        query,
        key,
        value,
        attn_mask=attention_mask,
        dropout_p=dropout if module.training else 0.0,
        scale=scaling,
    )
    return out.transpose(1, 2).contiguous(), None


@contextlib.contextmanager
def fused_attention(enabled: bool = True) -> Iterator[None]:
    """Within this scope, transformers' Gemma eager attention (the function LeRobot's pi0 / pi0.5
    joint layer calls by name) is :func:`sdpa_attention_forward`.

    The swap is process-wide for the scope's duration (LeRobot looks the function up on the module at
    each call); scopes nest and are counted under a lock, and the original is restored when the
    outermost one exits.
    """
    global _swap_depth, _swapped_out
    if not enabled:
        yield
        return
    with _swap_lock:
        if _swap_depth == 0:
            _swapped_out = modeling_gemma.eager_attention_forward
            modeling_gemma.eager_attention_forward = sdpa_attention_forward
        _swap_depth += 1
    try:
        yield
    finally:
        with _swap_lock:
            _swap_depth -= 1
            if _swap_depth == 0:
                modeling_gemma.eager_attention_forward = _swapped_out
                _swapped_out = None


def keep_freed_heap_memory() -> bool:
    """Raise glibc's trim and mmap thresholds for this process (once); whether they are set.

    False where the C library is not glibc (macOS, musl): nothing changes there.
    """
    global _allocator_tuned
    if _allocator_tuned is None:
        try:
            libc = ctypes.CDLL("libc.so.6")
            _allocator_tuned = bool(libc.mallopt(_M_TRIM_THRESHOLD, TRIM_THRESHOLD_BYTES)) and bool(
                libc.mallopt(_M_MMAP_THRESHOLD, MMAP_THRESHOLD_BYTES)
            )
        except (OSError, AttributeError):
            _allocator_tuned = False
        logger.debug("glibc allocator thresholds raised: %s", _allocator_tuned)
    return _allocator_tuned
