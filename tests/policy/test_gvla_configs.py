"""The example train configs in lerobot_configs/ parse as LeRobot train configs with a gvla policy."""

from __future__ import annotations

import json
from pathlib import Path

import draccus
import pytest
from lerobot.configs.train import TrainPipelineConfig

from lerobot_gvla.configuration_gvla import GVLAConfig

CONFIGS = sorted((Path(__file__).parents[2] / "lerobot_configs").glob("*.json"))


@pytest.mark.parametrize("path", CONFIGS, ids=lambda p: p.name)
def test_example_config_parses(path, tmp_path, monkeypatch):
    raw = json.loads(path.read_text())
    if raw["policy"].get("init_from"):
        # the adaptation example starts from a trained checkpoint: point it at a tiny one
        from gvla_helpers import make_policy

        make_policy().save_pretrained(tmp_path / "ckpt")
        raw["policy"]["init_from"] = str(tmp_path / "ckpt")
    raw["policy"]["device"] = "cpu"
    cfg_file = tmp_path / path.name
    cfg_file.write_text(json.dumps(raw))
    with draccus.config_type("json"):
        cfg = draccus.parse(TrainPipelineConfig, str(cfg_file), args=[])
    assert isinstance(cfg.policy, GVLAConfig)
    assert cfg.policy.type == "gvla"
    if raw["policy"].get("init_from"):
        assert cfg.policy.init_from_applied and cfg.policy.backbone_size == "tiny"


def test_the_gripper_head_is_gvlas_and_a_flag_gives_it_to_a_control():
    """L_gripper classifies the gripper type from the image features: a control tokenizer trained
    with it is told to see the gripper, so it is off for the controls unless asked for."""
    from lerobot_gvla.configuration_gvla import GVLAConfig

    assert GVLAConfig(backbone_size="tiny").uses_gripper_head
    for tokenizer in ("mlp", "vqvae", "language", "noise", "padding", "none"):
        assert not GVLAConfig(backbone_size="tiny", gripper_tokenizer=tokenizer).uses_gripper_head, tokenizer
        with_head = GVLAConfig(backbone_size="tiny", gripper_tokenizer=tokenizer, use_gripper_head=True)
        assert with_head.uses_gripper_head == (tokenizer != "none"), tokenizer
    assert not GVLAConfig(backbone_size="tiny", use_gripper_head=False).uses_gripper_head
