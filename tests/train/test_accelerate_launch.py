"""``lerobot-train --policy.type=gvla`` past one process: two ranks under ``accelerate launch`` (gloo).

On a machine without GPUs, ``accelerate launch --multi_gpu --num_processes 2`` starts the two
processes (through torchrun) and ``--policy.device=cpu`` makes lerobot-train ask Accelerate for
the CPU, which then joins them with the gloo backend (``--cpu --num_processes 2`` alone starts one
process: Accelerate's multi-CPU path needs mpirun). The training script is lerobot-train itself,
run by ``ddp_train_probe.py``, which records each rank's steps, batches, processed gripper ids,
MoA routing gates and a checksum of the weights.
"""

from __future__ import annotations

import json
import os
import shutil
import socket
import subprocess
import sys
from pathlib import Path

import pytest
import torch

os.environ.setdefault("HF_HUB_OFFLINE", "1")

from cli_testlib import TINY_GVLA_ARGS
from miga_taxonomy import GRIPPER_KEYS, GRIPPER_LEVELS

pytest.importorskip("accelerate", reason="lerobot-train needs accelerate (lerobot[training])")

BIN = Path(sys.executable).parent
PROBE = Path(__file__).with_name("ddp_train_probe.py")
REPO_ID = "test/ddp"
TINY = [
    *TINY_GVLA_ARGS,
    "--policy.num_inference_steps=2",
    "--policy.optimizer_lr=1e-3",
    "--policy.scheduler_warmup_steps=1",
]
STEPS, BATCH = 3, 2


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _dataset(root: Path) -> Path:
    """A generated MiGA dataset: 3 grippers (two types), 2 episodes each."""
    from miga_dataset.generate import GenerationPlan, generate

    plan = GenerationPlan(
        repo_id=REPO_ID,
        tasks=["SyntheticLift"],
        platforms=["ur10"],
        grippers=["franka_hand", "robotiq_2f85", "ur10_suction_cup"],
        episodes_per_cell=2,
        episodes_per_part=2,
        failure_rate=0.0,
        source="synthetic",
        source_options={"image_size": 48, "render": True, "depth": False, "episode_length": [10, 12]},
    )
    generate(plan, root, num_workers=0, progress=False)
    return root


@pytest.fixture(scope="module")
def ddp_run(tmp_path_factory) -> dict:
    work = tmp_path_factory.mktemp("ddp")
    ds_root = _dataset(work / "ds")
    out, record = work / "run", work / "record"
    accelerate = shutil.which("accelerate", path=str(BIN)) or "accelerate"
    cmd = [accelerate, "launch", "--multi_gpu", "--num_processes", "2", "--num_machines", "1"]
    cmd += ["--mixed_precision", "no", "--dynamo_backend", "no", "--main_process_port", str(_free_port())]
    cmd += [str(PROBE), str(record), *TINY, f"--dataset.repo_id={REPO_ID}", f"--dataset.root={ds_root}"]
    cmd += [f"--batch_size={BATCH}", "--num_workers=0", f"--steps={STEPS}", f"--save_freq={STEPS}"]
    cmd += ["--log_freq=1", "--seed=7", f"--output_dir={out}"]
    env = dict(os.environ, HF_HUB_OFFLINE="1", WANDB_MODE="disabled", OMP_NUM_THREADS="1")
    proc = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=900)
    log = proc.stdout + proc.stderr
    assert proc.returncode == 0, log[-6000:]
    ranks = [json.loads((record / f"rank{r}.json").read_text()) for r in (0, 1)]
    return {
        "log": log,
        "ranks": ranks,
        "ckpt": out / "checkpoints" / "last" / "pretrained_model",
        "ds": ds_root,
    }


def test_both_ranks_step_in_one_gloo_group(ddp_run):
    r0, r1 = ddp_run["ranks"]
    for rank, r in enumerate((r0, r1)):
        assert (r["rank"], r["world_size"], r["steps"]) == (rank, 2, STEPS)
        assert r["distributed_type"] == "DistributedType.MULTI_CPU" and r["backend"] == "gloo"
    assert f"Effective batch size: {BATCH} x 2 = {2 * BATCH}" in ddp_run["log"]
    # each rank trains on its own samples, and DDP keeps their weights identical
    seen0 = {i for step in r0["indices"] for i in step}
    seen1 = {i for step in r1["indices"] for i in step}
    assert not seen0 & seen1
    assert r0["checksum"] == r1["checksum"]


def _single_process(ckpt: Path, ds_root: Path, indices: list[int]) -> tuple[dict, list[dict]]:
    """The checkpoint loaded in this one process (as lerobot-eval does): ids and gates of the samples."""
    from lerobot.configs import PreTrainedConfig
    from lerobot.datasets import LeRobotDataset
    from lerobot.policies.factory import make_policy, make_pre_post_processors

    import lerobot_policy_gvla  # noqa: F401  (LeRobot's plugin discovery: registers gvla)

    cfg = PreTrainedConfig.from_pretrained(ckpt)
    cfg.pretrained_path = ckpt
    ds = LeRobotDataset(REPO_ID, root=ds_root)
    policy = make_policy(cfg, ds_meta=ds.meta)
    policy.eval()
    pre, _ = make_pre_post_processors(
        cfg, pretrained_path=str(ckpt), preprocessor_overrides={"device_processor": {"device": "cpu"}}
    )
    batch = torch.utils.data.default_collate([ds[i] for i in indices])
    processed = pre(batch)
    ids = {lv: processed[GRIPPER_KEYS[lv]].reshape(-1).tolist() for lv in GRIPPER_LEVELS}
    with torch.enable_grad():
        _, routes, _ = policy._gripper_context(policy._gripper_ids(processed), None)
    gates = [{name: r.gates.detach().tolist() for name, r in layer.items()} for layer in routes]
    return ids, gates


def test_checkpoint_routes_and_processes_as_each_rank_did(ddp_run):
    ckpt = ddp_run["ckpt"]
    assert (ckpt / "model.safetensors").is_file() and (ckpt / "policy_preprocessor.json").is_file()
    for r in ddp_run["ranks"]:
        last = r["indices"][-1]
        ids, gates = _single_process(ckpt, ddp_run["ds"], last)
        assert ids == r["gripper_ids"], f"rank {r['rank']}: the processor gave other gripper ids"
        assert len(gates) == len(r["routing"]) > 0
        for layer, (mine, theirs) in enumerate(zip(gates, r["routing"], strict=True)):
            assert mine.keys() == theirs.keys() == {"platform", "gripper"}
            for name in mine:
                torch.testing.assert_close(
                    torch.tensor(mine[name]), torch.tensor(theirs[name]), msg=f"layer {layer} {name}"
                )


def test_fsdp_auto_wrap_units_are_the_declared_modules():
    """Accelerate's FSDP transformer auto-wrap (no class list given) wraps exactly what GVLA declares."""
    from accelerate.utils import FullyShardedDataParallelPlugin
    from accelerate.utils.fsdp_utils import fsdp2_prepare_auto_wrap_policy
    from lerobot.configs import FeatureType, PolicyFeature

    from lerobot_gvla.configuration_gvla import GVLAConfig
    from lerobot_gvla.modeling_gvla import GVLAPolicy

    inputs = {
        "observation.images.front": PolicyFeature(FeatureType.VISUAL, (3, 64, 64)),
        "observation.state": PolicyFeature(FeatureType.STATE, (8,)),
    }
    tiny = dict(a.removeprefix("--policy.").split("=") for a in TINY if a.startswith("--policy.tiny_"))
    cfg = GVLAConfig(
        input_features=inputs,
        output_features={"action": PolicyFeature(FeatureType.ACTION, (7,))},
        backbone_size="tiny",
        device="cpu",
        moa_layers=[0, -1],
        **{k: int(v) for k, v in tiny.items()},
    )
    with torch.device("meta"):  # the architecture only
        policy = GVLAPolicy(cfg, load_pretrained_weights=False)
    plugin = FullyShardedDataParallelPlugin(auto_wrap_policy="transformer_based_wrap", fsdp_version=2)
    wrap = fsdp2_prepare_auto_wrap_policy(plugin, policy)
    units = sorted(type(m).__name__ for m in policy.modules() if wrap(m))
    n_vision = sum(type(m).__name__ == "SiglipEncoderLayer" for m in policy.modules())
    assert units == sorted(["AdapterPools"] * 4 + ["SiglipEncoderLayer"] * n_vision)  # 2 MoA layers x 2 pools
    assert set(GVLAPolicy._no_split_modules) == {"SiglipEncoderLayer", "AdapterPools"}
