"""Gripper identities named on the command line: ``instance`` or ``platform/instance``."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from .data import AnalysisError


@dataclass(frozen=True)
class GripperSpec:
    """A gripper identity to feed: ``platform`` None keeps each sample's own platform."""

    instance: str
    platform: str | None = None

    def label(self) -> str:
        return self.instance if self.platform is None else f"{self.platform}/{self.instance}"


def parse_gripper(text: str, vocab: dict[str, list[str]], what: str) -> GripperSpec:
    """``"franka_hand"`` or ``"franka_panda/franka_hand"``, checked against the checkpoint's names."""
    parts = str(text).strip().split("/")
    if len(parts) > 2 or not all(parts):
        raise AnalysisError(f"{what}: {text!r} is not 'instance' or 'platform/instance'")
    platform, instance = (None, parts[0]) if len(parts) == 1 else (parts[0], parts[1])
    if instance not in vocab["instance"]:
        raise AnalysisError(
            f"{what}: gripper instance {instance!r} is not in the checkpoint's vocabulary; known instances: "
            f"{', '.join(vocab['instance'])}"
        )
    if platform is not None and platform not in vocab["platform"]:
        raise AnalysisError(
            f"{what}: platform {platform!r} is not in the checkpoint's vocabulary; known platforms: "
            f"{', '.join(vocab['platform'])}"
        )
    return GripperSpec(instance=instance, platform=platform)


def parse_grippers(texts: Sequence[str], vocab: dict[str, list[str]], what: str) -> list[GripperSpec]:
    specs = [parse_gripper(t, vocab, what) for t in texts]
    return list(dict.fromkeys(specs))
