"""What the tests that run LeRobot's console scripts share: the tiny gvla flags of ``lerobot-train``."""

from __future__ import annotations

#: a gvla small enough that a few ``lerobot-train`` steps take seconds on a CPU (8 query heads:
#: LeRobot's joint attention assumes them; head_dim = width / 8)
TINY_GVLA_ARGS: tuple[str, ...] = (
    "--policy.type=gvla",
    "--policy.backbone_size=tiny",
    "--policy.device=cpu",
    "--policy.push_to_hub=false",
    "--policy.chunk_size=4",
    "--policy.n_action_steps=4",
    "--policy.tiny_width=64",
    "--policy.tiny_depth=2",
    "--policy.tiny_expert_width=32",
    "--policy.tiny_vision_width=32",
    "--policy.tiny_vision_depth=1",
    "--policy.tiny_vision_heads=2",
    "--policy.tiny_patch_size=16",
)
