"""LeRobot's own dataset tools on a MiGA dataset: the identity survives, validate says what was
dropped, miga-repair restores it; a 1.x dataset is upgraded; LeRobot's readers of ``names`` cope."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from miga_testlib import tree_digest

from miga_dataset import repair as repair_mod
from miga_dataset.aggregate import remap_indices
from miga_dataset.metadata import MigaMetadata, read_miga_info
from miga_dataset.repair import repair_dataset
from miga_dataset.schema import GRIPPER_KEYS, GRIPPER_LEVELS, SUBSTEP_KEY, MigaFormatError
from miga_dataset.scripts.repair import main as repair_main
from miga_dataset.validate import validate_dataset
from miga_taxonomy import feature_vocabulary, vocabulary_names

LOST = ["task_name", "category", "strategy", "success", "failure_mode", "origin", "seed"]


def _frames(root: Path) -> list[tuple]:
    """(episode, platform, type, instance, sub-step, action[0]) per frame, with plain LeRobot only."""
    from lerobot.datasets import LeRobotDataset

    ds = LeRobotDataset("x/any", root=root, video_backend="pyav")
    vocab = feature_vocabulary(ds.meta.features)
    subs = vocabulary_names(ds.meta.features[SUBSTEP_KEY])
    out = []
    for row in ds.hf_dataset.with_format(None):
        ids = {k: int(np.asarray(row[k]).reshape(-1)[0]) for k in (*GRIPPER_KEYS.values(), SUBSTEP_KEY)}
        out.append(
            (
                int(row["episode_index"]),
                *(vocab[lv][ids[GRIPPER_KEYS[lv]]] for lv in GRIPPER_LEVELS),
                subs[ids[SUBSTEP_KEY]],
                round(float(row["action"][0]), 6),
            )
        )
    return out


def _by_episode(frames: list[tuple]) -> dict[int, list[tuple]]:
    out: dict[int, list[tuple]] = {}
    for f in frames:
        out.setdefault(f[0], []).append(f[1:])
    return out


def _edit(kind: str, root: Path, out: Path) -> tuple[Path, list[int]]:
    """Run a LeRobot tool; returns the result and, per result episode, the source episode."""
    from lerobot.datasets import LeRobotDataset
    from lerobot.datasets.dataset_tools import delete_episodes, merge_datasets, remove_feature, split_dataset

    ds = LeRobotDataset("test/miga_synth", root=root, video_backend="pyav")
    if kind == "delete_episodes":
        delete_episodes(ds, [0, 4], output_dir=out, repo_id="t/del")
        return out, [1, 2, 3, 5]
    if kind == "split":
        split_dataset(ds, {"train": [1, 3, 4], "val": [0, 2, 5]}, output_dir=out)
        return out / "train", [1, 3, 4]
    if kind == "remove_feature":
        remove_feature(ds, "observation.environment_state", output_dir=out, repo_id="t/rm")
        return out, list(range(6))
    assert kind == "merge"
    parts = split_dataset(ds, {"a": [3, 4, 5], "b": [0, 1, 2]}, output_dir=out.parent / "parts")
    merge_datasets([parts["a"], parts["b"]], "t/merge", output_dir=out)
    return out, [3, 4, 5, 0, 1, 2]


@pytest.mark.parametrize("kind", ["delete_episodes", "split", "remove_feature", "merge"])
def test_lerobot_edits_keep_identity_and_repair_restores(kind, synth_dataset, tmp_path, capsys):
    root, _ = synth_dataset
    src = _by_episode(_frames(root))
    src_meta = MigaMetadata("test/miga_synth", root=root)
    edited, origin = _edit(kind, root, tmp_path / "edited")
    # with no MiGA code: every frame carries its episode's gripper (and sub-steps) by name
    got = _by_episode(_frames(edited))
    assert [got[e] for e in range(len(origin))] == [src[o] for o in origin]
    # validate says exactly what was dropped, and names the fix
    problems = [str(p) for p in validate_dataset(edited)]
    columns_dropped = kind in ("delete_episodes", "split", "merge")
    assert len(problems) == 1 + columns_dropped, problems
    assert problems[0].startswith("meta/miga.json: missing") and "miga-repair" in problems[0]
    if columns_dropped:
        assert "missing per-episode column(s)" in problems[1] and "miga-repair" in problems[1]
        assert "'miga/success'" in problems[1] and "not restorable" in problems[1]
    # repair: the gripper columns come back from the frames, the rest is reported as lost
    assert repair_main(["--repo_id", "x/y", "--root", str(edited)]) == 0
    out = capsys.readouterr().out
    meta = MigaMetadata("x/y", root=edited)
    assert [(e.platform, e.type, e.instance) for e in meta.episodes] == [
        (src_meta.episodes[o].platform, src_meta.episodes[o].type, src_meta.episodes[o].instance)
        for o in origin
    ]
    report_lost = LOST if columns_dropped else []
    assert all(f"miga/{f}" in out for f in report_lost) and ("NOT restored" in out) == columns_dropped
    remaining = [str(p) for p in validate_dataset(edited)]
    if columns_dropped:  # only what repair reported as unrecoverable
        assert len(remaining) == 1 and all(f"'miga/{f}'" in remaining[0] for f in LOST)
        assert "miga/instance" not in remaining[0]
    else:
        assert remaining == []
        assert [e.success for e in meta.episodes] == [src_meta.episodes[o].success for o in origin]
    # with the dataset it came from, nothing is lost
    if columns_dropped:
        report = repair_dataset(edited, reference=root)
        assert report.changed and report.lost == []
        assert validate_dataset(edited) == []
        meta = MigaMetadata("x/y", root=edited)
        for ep, o in zip(meta.episodes, origin, strict=True):
            ref = src_meta.episodes[o]
            assert (ep.success, ep.failure_mode, ep.strategy, ep.seed, ep.gripper_description) == (
                ref.success,
                ref.failure_mode,
                ref.strategy,
                ref.seed,
                ref.gripper_description,
            )
        assert read_miga_info(edited).environment_state_dims == read_miga_info(root).environment_state_dims


def test_repair_of_a_valid_dataset_changes_nothing(synth_copy):
    before = tree_digest(synth_copy)
    assert not repair_dataset(synth_copy).changed
    assert tree_digest(synth_copy) == before


def test_repair_is_atomic_and_refuses_unusable_input(synth_copy, tmp_path, monkeypatch, capsys):
    from miga_testlib import make_plain_dataset

    (synth_copy / "meta" / "miga.json").unlink()
    before = tree_digest(synth_copy)

    def boom(*a, **k):
        raise OSError("disk full")

    monkeypatch.setattr(repair_mod, "write_miga_info", boom)
    with pytest.raises(OSError, match="disk full"):
        repair_dataset(synth_copy)
    assert tree_digest(synth_copy) == before and not (synth_copy / repair_mod.STAGING).exists()
    monkeypatch.undo()
    # a plain LeRobotDataset has nothing to repair: exit 2, one clear line, untouched
    plain = make_plain_dataset(tmp_path / "plain", "me/plain", n_episodes=1, length=3)
    plain_before = tree_digest(plain)
    assert repair_main(["--repo_id", "me/plain", "--root", str(plain)]) == 2
    assert "no gripper identity to repair" in capsys.readouterr().err
    assert tree_digest(plain) == plain_before
    # frames whose ids contradict the episode columns are refused, not guessed
    import pyarrow as pa
    import pyarrow.parquet as pq

    path = sorted(synth_copy.glob("data/*/*.parquet"))[0]
    t = pq.read_table(path)
    i = t.column_names.index(GRIPPER_KEYS["instance"])
    t = t.set_column(i, t.schema.field(i), pa.array([1] * t.num_rows, t.schema.field(i).type))
    pq.write_table(t, path)
    before = tree_digest(synth_copy)
    with pytest.raises(
        MigaFormatError, match="miga/instance says 'franka_hand' but its frames say 'robotiq_2f85'"
    ):
        repair_dataset(synth_copy)
    assert tree_digest(synth_copy) == before


def _make_v1(root: Path) -> dict[str, list[str]]:
    """Rewrite a dataset into the 1.x layout: a dataset-local vocabulary kept in miga.json only."""
    old = {
        "platform": ["franka_panda"],
        "type": ["suction", "parallel_jaw"],
        "instance": ["ur10_suction_cup", "franka_hand"],
    }
    info = read_miga_info(root)
    old_subs = ["lift", "grasp", "approach", "injected_drop"]
    maps = {
        GRIPPER_KEYS[lv]: np.array([old[lv].index(n) if n in old[lv] else -1 for n in info.vocabulary[lv]])
        for lv in GRIPPER_LEVELS
    }
    maps[SUBSTEP_KEY] = np.array(
        [old_subs.index(n) if n in old_subs else -1 for n in info.substep_vocabulary]
    )
    remap_indices(root, maps)
    lr = json.loads((root / "meta" / "info.json").read_text())
    for lv in GRIPPER_LEVELS:
        lr["features"][GRIPPER_KEYS[lv]]["names"] = [lv]
    lr["features"][SUBSTEP_KEY]["names"] = ["substep"]
    (root / "meta" / "info.json").write_text(json.dumps(lr, indent=4))
    raw = json.loads((root / "meta" / "miga.json").read_text())
    raw.update(format_version="1.0", vocabulary=old, substep_vocabulary=old_subs)
    (root / "meta" / "miga.json").write_text(json.dumps(raw))
    return old


def test_v1_dataset_is_refused_then_upgraded(synth_dataset, synth_copy):
    root, _ = synth_dataset
    expected = _frames(root)
    _make_v1(synth_copy)
    with pytest.raises(MigaFormatError, match="older MiGA layout.*miga-repair"):
        read_miga_info(synth_copy)
    problems = [str(p) for p in validate_dataset(synth_copy)]
    assert any("hold no vocabulary" in p and "miga-repair" in p for p in problems), problems
    report = repair_dataset(synth_copy)
    assert report.changed and any("upgraded format 1.0" in n for n in report.notes)
    assert validate_dataset(synth_copy) == []
    assert read_miga_info(synth_copy).format_version == "2.0"
    assert _frames(synth_copy) == expected  # every frame kept its names; indices moved
    assert (
        json.loads((synth_copy / "meta" / "info.json").read_text())["features"]
        == json.loads((root / "meta" / "info.json").read_text())["features"]
    )


def test_lerobot_readers_of_names(synth_dataset):
    """LeRobot's own readers of ``names`` against the vocabulary layout: none crashes or mislabels."""
    from lerobot.datasets import LeRobotDataset
    from lerobot.datasets.compute_stats import compute_episode_stats
    from lerobot.scripts.lerobot_dataset_viz import get_feature_names
    from lerobot.utils.feature_utils import dataset_to_policy_features
    from lerobot.utils.foxglove_visualization import _feature_dim_names

    root, plan = synth_dataset
    ds = LeRobotDataset(plan.repo_id, root=root, video_backend="pyav")
    for key in (*GRIPPER_KEYS.values(), SUBSTEP_KEY):
        ft = ds.meta.features[key]
        assert len(vocabulary_names(ft)) > 1
        # one dimension: viz falls back to the key, foxglove to no labels (never a vocabulary name)
        assert get_feature_names(ds, key) == [f"{key}_0"]
        assert _feature_dim_names(ft) is None
    assert get_feature_names(ds, "action")[0] == "eef_delta_pos_x"
    pf = dataset_to_policy_features(ds.meta.features)
    assert SUBSTEP_KEY not in pf
    assert all(tuple(pf[k].shape) == (1,) for k in GRIPPER_KEYS.values())
    n = 5
    episode = {k: np.arange(n, dtype=np.int64).reshape(n, 1) for k in (*GRIPPER_KEYS.values(), SUBSTEP_KEY)}
    feats = {k: ds.meta.features[k] for k in episode}
    stats = compute_episode_stats(episode, feats)
    assert stats[GRIPPER_KEYS["instance"]]["max"].tolist() == [n - 1]


def test_validate_names_the_lerobot_tool_when_columns_and_file_are_gone(synth_copy):
    """A frame that contradicts its episode column is flagged, read through the features."""
    import pyarrow.parquet as pq

    path = sorted(synth_copy.glob("meta/episodes/*/*.parquet"))[0]
    t = pq.read_table(path)
    i = t.column_names.index("miga/instance")
    import pyarrow as pa

    t = t.set_column(i, "miga/instance", pa.array(["ur10_suction_cup"] * t.num_rows))
    pq.write_table(t, path)
    problems = [str(p) for p in validate_dataset(synth_copy)]
    assert any(
        p.startswith("data episode 0:")
        and "reads 'franka_hand' in the features' vocabulary but the episode's miga/instance says 'ur10_suction_cup'"
        in p
        for p in problems
    ), problems
    shutil.rmtree(synth_copy / "data")  # nothing to read: validate still answers
    assert validate_dataset(synth_copy)
