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
    assert all(e["s_type"] >= 0 for e in layers.values())
    capd = result["capd"]
    if tokenizer == "none":
        # gripper-blind: no counterfactual pass, both metrics 0 by construction, with the reason
        assert capd["overall"] == 0.0 and "none" in capd["reason"]
        assert result["gcs"]["mean"] == 0.0 and result["probe"]["gcs_reason"]
        assert result["embeddings"]["similarity"] is None if "similarity" in result["embeddings"] else True
        assert result["embeddings"]["reason"] and not (out / "embedding_heatmap.png").exists()
        assert result["timing"]["passes"] == 2  # the true identity only, 2 batches
    elif tokenizer in ("noise", "padding"):
        # tokens that carry no gripper information: the same seed, the same chunk for every identity
        assert capd["overall"] == pytest.approx(0.0, abs=1e-7)
        assert all(e["gcs"] == pytest.approx(0.0, abs=1e-9) for e in layers.values())
    else:
        assert capd["overall"] > 1e-5, capd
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
