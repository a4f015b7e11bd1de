"""``gvla-analyze`` end to end on tiny saved checkpoints: every gripper_tokenizer variant and an ablation."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from analysis_testlib import REPO_ID, analysis_dataset, save_checkpoint

from lerobot_gvla.analysis.cli import main
from miga_taxonomy import default_taxonomy

VARIANTS = [
    ("gvla", {}),
    ("none", {}),
    ("mlp", {}),
    ("vqvae", {}),
    ("language", {}),
    ("noise", {}),
    ("padding", {}),
    ("gvla", {"ablation": "no_type_prompt"}),
]


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    root = tmp_path_factory.mktemp("analysis") / "ds"
    return analysis_dataset(root)


def _args(ckpt, dataset, out, *extra):
    return [
        f"--policy.path={ckpt}",
        f"--dataset.repo_id={REPO_ID}",
        f"--dataset.root={dataset.root}",
        f"--output_dir={out}",
        "--max_samples=16",
        "--progress=false",
        *extra,
    ]


@pytest.mark.parametrize(
    ("tokenizer", "extra"), VARIANTS, ids=[v[0] + "-" + "-".join(v[1].values()) for v in VARIANTS]
)
def test_every_variant_end_to_end(tmp_path, dataset, tokenizer, extra):
    ckpt = save_checkpoint(tmp_path / "ckpt", dataset, gripper_tokenizer=tokenizer, **extra)
    out = tmp_path / "out"
    assert main(_args(ckpt, dataset, out)) == 0
    result = json.loads((out / "analysis.json").read_text())
    assert (out / "summary.md").read_text().startswith("# gvla-analyze")
    for png in ("lpa_gcs.png", "s_type.png"):
        assert (out / png).stat().st_size > 1000
    assert result["samples"] == 16 and result["gripper_tokenizer"] == tokenizer
    assert result["pe"]["overall"] > 0
    layers = {e["layer"]: e for e in result["layers"]}
    assert set(layers) == {"vlm.0", "vlm.1", "expert.0", "expert.1"}
    assert result["probe"]["holdout_instance"] == "robotiq_2f85" and result["probe"]["reason"] is None
    assert all(0.0 <= e["lpa"] <= 1.0 and 0.0 <= e["lpa_fixed"] <= 1.0 for e in layers.values())
    # S_type normalised by the within-type spread, the raw one beside it
    assert all(
        e["s_type"] >= 0 and e["s_type_raw"] >= 0 and e["s_type_within_std"] > 0 for e in layers.values()
    )
    for e in layers.values():
        assert e["s_type"] == pytest.approx(e["s_type_raw"] / e["s_type_within_std"])
    assert set(result["s_type"]) == set(result["s_type_raw"]) == {"expert.0", "expert.1"}
    # PE in the checkpoint's normaliser space (its own action mode, e.g. QUANTILES for pi05), raw beside it
    norm = result["action_normalization"]
    saved_mode = json.loads((ckpt / "config.json").read_text())["normalization_mapping"]["ACTION"]
    assert norm["mode"] == saved_mode and norm["source"] == "postprocessor unnormalizer_processor"
    assert norm["stats"] and all(len(v) == 7 for v in norm["stats"].values())
    for key in ("pe", "pe_raw"):
        pe = result[key]
        assert pe["overall"] > 0 and len(pe["per_dim"]) == 7
        # per-sample means over dims, then over samples: the per-dim figures average to the overall one
        assert sum(pe["per_dim"]) / 7 == pytest.approx(pe["overall"])
        assert sum(pe["per_dim_share"]) == pytest.approx(1.0)
    assert result["pe"]["overall"] != pytest.approx(result["pe_raw"]["overall"])
    summary = (out / "summary.md").read_text()
    assert "PE raw" in summary and "CAPD raw" in summary and "S_type raw" in summary
    assert "| action dim | PE (normalised) | share | PE raw | share raw |" in summary
    capd, capd_raw = result["capd"], result["capd_raw"]
    assert capd["grippers"] == capd_raw["grippers"] and capd["reason"] == capd_raw["reason"]
    if tokenizer == "none":
        # gripper-blind: no counterfactual pass, both metrics 0 by construction, with the reason
        assert capd["overall"] == 0.0 and "none" in capd["reason"] and capd_raw["overall"] == 0.0
        assert result["gcs"]["mean"] == 0.0 and result["probe"]["gcs_reason"]
        assert result["embeddings"]["similarity"] is None if "similarity" in result["embeddings"] else True
        assert result["embeddings"]["reason"] and not (out / "embedding_heatmap.png").exists()
        assert result["timing"]["passes"] == 2  # the true identity only, 2 batches
    elif tokenizer in ("noise", "padding"):
        # tokens that carry no gripper information: the same seed, the same chunk for every identity
        assert capd["overall"] == pytest.approx(0.0, abs=1e-6)
        assert capd_raw["overall"] == pytest.approx(0.0, abs=1e-7)
        assert all(e["gcs"] == pytest.approx(0.0, abs=1e-9) for e in layers.values())
    else:
        assert capd["overall"] > 1e-5 and capd_raw["overall"] > 1e-5, capd
        # the checkpoint's trained grippers (recorded in its config, else the analysed ones but the held-out)
        assert capd["reason"] is None
        assert {"franka_hand", "ur10_suction_cup", "robotiq_3f"} <= set(capd["grippers"]), capd
        assert (out / "embedding_heatmap.png").is_file()
        sim = result["embeddings"]["similarity"]
        # one row per instance of the checkpoint vocabulary (the whole taxonomy)
        assert len(sim) == len(result["embeddings"]["grippers"]) == len(default_taxonomy().instance_names)
    if tokenizer == "padding":
        assert result["embeddings"]["type_clustering"] == pytest.approx(0.0, abs=1e-6)  # one shared sequence


def test_console_script_prints_time_and_accepts_choices(tmp_path, dataset):
    ckpt = save_checkpoint(tmp_path / "ckpt", dataset)
    out = tmp_path / "out"
    args = _args(
        ckpt,
        dataset,
        out,
        "--capd_grippers=[franka_hand,ur10/ur10_suction_cup]",
        "--fixed_gripper=ur10/ur10_suction_cup",
        "--probe_pool=all",
        "--dataset.episodes=[0,1,2,3,4,5,6,7]",
    )
    proc = subprocess.run(
        [sys.executable, "-m", "lerobot_gvla.analysis", *args], capture_output=True, text=True
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "wall time" in proc.stdout
    result = json.loads((out / "analysis.json").read_text())
    assert result["capd"]["grippers"] == ["franka_hand", "ur10/ur10_suction_cup"]
    assert result["probe"]["fixed_gripper"] == "ur10/ur10_suction_cup" and result["probe"]["pool"] == "all"
    assert result["timing"]["passes"] == 2 * (1 + 2 + 1)


def test_held_out_split_and_bad_input(tmp_path, dataset, capsys):
    ckpt = save_checkpoint(tmp_path / "ckpt", dataset)
    out = tmp_path / "out"
    assert main(_args(ckpt, dataset, out, "--dataset.heldout_fraction=0.5", "--max_samples=100")) == 0
    result = json.loads((out / "analysis.json").read_text())
    assert result["dataset"]["episodes"] == [4, 5, 6, 7] and result["samples"] == 24
    bad = [
        ("--probe_holdout=shadow_hand", "no frame of that instance"),
        ("--probe_holdout=my_gripper", "known instances: franka_hand"),
        ("--capd_grippers=[nope]", "not in the checkpoint's vocabulary"),
        ("--dataset.episodes=[99]", "not in the dataset"),
        ("--probe_pool=middle", "valid: observation, all"),
    ]
    for flag, message in bad:
        assert main(_args(ckpt, dataset, out, flag)) == 2, flag
        assert message in capsys.readouterr().err, flag
    assert main(_args(tmp_path / "missing", dataset, out)) == 2
    assert "no such checkpoint folder" in capsys.readouterr().err


@pytest.mark.parametrize("mode", ["MEAN_STD", "MIN_MAX"])
def test_the_normaliser_is_the_one_the_checkpoint_postprocessor_undoes(tmp_path, dataset, mode):
    import torch
    from lerobot.datasets import LeRobotDatasetMetadata

    from lerobot_gvla.analysis.normalization import ActionNormalizer
    from lerobot_gvla.analysis.runner import load_checkpoint, read_checkpoint_config

    mapping = {"VISUAL": "IDENTITY", "STATE": mode, "ACTION": mode}
    ckpt = save_checkpoint(tmp_path / "ckpt", dataset, normalization_mapping=mapping)
    meta = LeRobotDatasetMetadata(REPO_ID, root=dataset.root)
    cfg = read_checkpoint_config(ckpt, "cpu")
    _, pre, post = load_checkpoint(cfg, ckpt, meta)
    normalize = ActionNormalizer.from_pipelines(pre, post)
    assert normalize.mode.value == mode and normalize.source == "postprocessor unnormalizer_processor"
    # the policy's own output space: raw = post(chunk), and the normaliser maps it back to chunk
    chunk = torch.randn(3, 4, 7, generator=torch.Generator().manual_seed(0))
    raw = post(chunk.clone())
    assert not torch.allclose(raw, chunk)
    assert torch.allclose(torch.from_numpy(normalize(raw)).float(), chunk, atol=1e-4)
    assert sorted(normalize.describe()["stats"]) == (
        ["mean", "std"] if mode == "MEAN_STD" else ["max", "min"]
    )
    # the pipeline's own step is left as it was (the normaliser works on a private copy)
    assert torch.allclose(post(chunk.clone()), raw)
