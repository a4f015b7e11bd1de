"""``lerobot-train`` with a per-rank record of every optimizer step (run under ``accelerate launch``).

Usage: ``accelerate launch ... ddp_train_probe.py <record folder> <lerobot-train arguments>``.
The real training runs unchanged; after each of its steps every rank writes
``<record folder>/rank<N>.json``: the steps it took, the dataset indices of its batches, the
gripper ids its preprocessor produced for its last batch, the MoA routing gates of that batch under
the just-updated weights, and a checksum of all the weights.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import torch
from lerobot.scripts import lerobot_train

from miga_taxonomy import GRIPPER_KEYS, GRIPPER_LEVELS

RECORD = Path(sys.argv.pop(1))
_update = lerobot_train.update_policy
_seen: list[list[int]] = []


def _routing(model, batch) -> list[dict[str, list]]:
    """Every MoA layer's dense gates for ``batch`` (eval mode, as a single-process load would use)."""
    was_training = model.training
    model.eval()
    try:
        with torch.enable_grad():  # the inference cache is bypassed: the routes are computed
            _, routes, _ = model._gripper_context(model._gripper_ids(batch), None)
    finally:
        model.train(was_training)
    return [{name: r.gates.detach().tolist() for name, r in layer.items()} for layer in routes]


def recording_update(train_metrics, policy, batch, optimizer, grad_clip_norm, accelerator, *args, **kwargs):
    out = _update(train_metrics, policy, batch, optimizer, grad_clip_norm, accelerator, *args, **kwargs)
    model = accelerator.unwrap_model(policy)
    _seen.append(batch["index"].reshape(-1).tolist())
    record = {
        "rank": accelerator.process_index,
        "world_size": accelerator.num_processes,
        "distributed_type": str(accelerator.distributed_type),
        "backend": str(accelerator.state.backend),
        "steps": len(_seen),
        "indices": _seen,
        "gripper_ids": {lv: batch[GRIPPER_KEYS[lv]].reshape(-1).tolist() for lv in GRIPPER_LEVELS},
        "routing": _routing(model, batch),
        "checksum": float(sum(p.detach().double().sum() for p in model.parameters())),
    }
    RECORD.mkdir(parents=True, exist_ok=True)
    (RECORD / f"rank{accelerator.process_index}.json").write_text(json.dumps(record))
    return out


lerobot_train.update_policy = recording_update

if __name__ == "__main__":
    lerobot_train.main()
