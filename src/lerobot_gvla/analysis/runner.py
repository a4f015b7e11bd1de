"""Run the analysis of one checkpoint on one MiGA dataset split: predictions, states, metrics.

The checkpoint is loaded the way ``lerobot-eval`` loads one (``make_policy(cfg, ds_meta=...)``
and ``make_pre_post_processors(cfg, pretrained_path=...)``): actions go through the checkpoint's
own pre- and post-processors. PE and CAPD are computed twice: in the policy's normalised action
space (the action normalisation the checkpoint's postprocessor undoes, applied with LeRobot's own
normaliser step, see :mod:`.normalization`: ``pe`` / ``capd``, the headline figures) and in dataset
units (``pe_raw`` / ``capd_raw``), each also per action dimension for PE. S_type is reported
normalised by the pooled within-type standard deviation (``s_type``) and raw (``s_type_raw``).

Every batch of samples is predicted several times with the same flow-matching noise and the same
torch seed (so the ``noise`` baseline draws the same tokens too), changing only the gripper
identity fed to the preprocessor: the true one (PE, LPA, S_type), each identity of the CAPD set
(CAPD), and one fixed identity for every sample (GCS). Identities are fed by name: the raw batch
carries checkpoint-vocabulary ids and declares that vocabulary (``info["gripper_vocabulary"]``),
so the ``language`` baseline's processor writes the counterfactual gripper's description too.
"""

from __future__ import annotations

import logging
import math
import time
from collections import Counter, defaultdict
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
from tqdm import tqdm
from tqdm.contrib.logging import logging_redirect_tqdm

from miga_taxonomy import GRIPPER_KEYS, GRIPPER_LEVELS

from ..vocabulary import DECLARED_VOCABULARY_KEY
from . import metrics
from .capture import HiddenStateCapture
from .data import (
    AnalysisError,
    Sample,
    collate,
    dataset_samples,
    dataset_vocabulary,
    episode_instances,
    select_episodes,
    trained_grippers,
)
from .encodings import gripper_encodings
from .grippers import GripperSpec, parse_gripper, parse_grippers
from .normalization import ActionNormalizer
from .settings import AnalysisSettings

logger = logging.getLogger(__name__)


@dataclass(kw_only=True)
class AnalysisOptions(AnalysisSettings):
    """What to analyse (the CLI's flags, without the plotting / output parts)."""

    policy_path: str
    repo_id: str
    root: str | None = None
    episodes: list[int] | None = None
    heldout_fraction: float | None = None
    device: str | None = None
    video_backend: str | None = None
    notes: list[str] = field(default_factory=list)


def read_checkpoint_config(path: Path, device: str | None):
    """The GVLA config of a checkpoint folder (cheap: no weights), checked to be a gvla one."""
    from lerobot.configs import PreTrainedConfig

    from .. import register  # noqa: F401  (what LeRobot's plugin discovery imports)

    if not (path / "config.json").is_file():
        raise AnalysisError(
            f"--policy.path={str(path)!r} is not a checkpoint folder (no config.json); give the "
            "pretrained_model folder lerobot-train writes, e.g. outputs/run/checkpoints/last/pretrained_model"
        )
    cfg = PreTrainedConfig.from_pretrained(path)
    if cfg.type != "gvla":
        raise AnalysisError(
            f"--policy.path={str(path)!r} is a {cfg.type!r} checkpoint; gvla-analyze reads gvla checkpoints "
            "(every gripper_tokenizer variant, including the gripper-agnostic none)"
        )
    if device:
        cfg.device = device
    cfg.pretrained_path = path
    return cfg


def load_checkpoint(cfg, path: Path, dataset_meta):
    """Policy and processors of a GVLA checkpoint folder, as lerobot-eval builds them."""
    from lerobot.policies.factory import make_policy, make_pre_post_processors

    policy = make_policy(cfg, ds_meta=dataset_meta)
    policy.eval()
    pre, post = make_pre_post_processors(
        cfg,
        pretrained_path=str(path),
        preprocessor_overrides={
            "device_processor": {"device": str(cfg.device)},
            "rename_observations_processor": {"rename_map": {}},
        },
    )
    return policy, pre, post


def _identity_names(cfg, spec: GripperSpec | None, sample: Sample) -> tuple[str, str, str]:
    if spec is None:
        return sample.platform, sample.type, sample.instance
    return spec.platform or sample.platform, cfg.gripper_instance_types[spec.instance], spec.instance


class _Predictor:
    """Predicts action chunks of one batch under chosen gripper identities, same noise each time."""

    def __init__(self, policy, pre, post, capture: HiddenStateCapture, seed: int):
        self.policy, self.pre, self.post, self.capture, self.seed = policy, pre, post, capture, seed
        self.vocab = policy.config.gripper_vocabulary
        self.passes = 0

    def __call__(
        self, raw: dict, samples: list[Sample], spec: GripperSpec | None, noise: torch.Tensor, step: int
    ):
        cfg = self.policy.config
        names = [_identity_names(cfg, spec, s) for s in samples]
        batch = dict(raw)
        for j, level in enumerate(GRIPPER_LEVELS):
            batch[GRIPPER_KEYS[level]] = torch.tensor([[self.vocab[level].index(n[j])] for n in names])
        batch["info"] = {DECLARED_VOCABULARY_KEY: self.vocab}
        processed = self.pre(batch)
        torch.manual_seed(self.seed + step)
        device = self.policy.model.action_in_proj.weight.device
        chunk = self.policy.predict_action_chunk(processed, noise=noise.to(device))
        self.passes += 1
        actions = self.post(chunk)
        return actions.detach().float().cpu(), self.capture.pop()


def _choose_probe_split(samples: list[Sample], opts: AnalysisOptions, vocab, instance_types) -> dict:
    """Train / test masks of the probe: a held-out instance, else held-out episodes."""
    if opts.probe_holdout is not None:
        spec = parse_gripper(opts.probe_holdout, vocab, "--probe_holdout")
        present = sorted({s.instance for s in samples})
        if spec.instance not in present:
            raise AnalysisError(
                f"--probe_holdout={opts.probe_holdout!r}: the analysed samples have no frame of that instance; "
                f"instances present: {', '.join(present)}"
            )
        holdout = spec.instance
    else:
        per_type: dict[str, set] = defaultdict(set)
        for s in samples:
            per_type[s.type].add(s.instance)
        candidates = [i for i in vocab["instance"] if any(i in v and len(v) >= 2 for v in per_type.values())]
        holdout = candidates[-1] if candidates else None
    if holdout is not None:
        test = np.array([s.instance == holdout for s in samples])
        return {
            "split": "instance",
            "holdout_instance": holdout,
            "holdout_type": instance_types[holdout],
            "test": test,
        }
    # no type with two instances: hold out the last third of each instance's episodes
    eps: dict[str, list[int]] = defaultdict(list)
    for s in samples:
        if s.episode not in eps[s.instance]:
            eps[s.instance].append(s.episode)
    held = set()
    for lst in eps.values():
        if len(lst) >= 2:
            held |= set(sorted(lst)[-max(1, math.ceil(len(lst) / 3)) :])
    test = np.array([s.episode in held for s in samples])
    return {"split": "episodes", "holdout_instance": None, "holdout_type": None, "test": test}


def _probe_layers(
    states: dict[str, np.ndarray], labels: list[str], split: dict, l2: float
) -> tuple[dict, str | None]:
    """LPA per layer ({"vlm.0": acc, ...}) or ({}, reason)."""
    test = split["test"]
    train_types = sorted({t for t, is_test in zip(labels, test, strict=True) if not is_test})
    if not test.any():
        return {}, "no sample left for the probe's test split"
    if len(train_types) < 2:
        return (
            {},
            f"the probe's training split has {len(train_types)} gripper type(s) ({train_types}); it needs 2",
        )
    if split["holdout_type"] is not None and split["holdout_type"] not in train_types:
        return {}, (
            f"the held-out instance's type {split['holdout_type']!r} has no other instance in the training split "
            f"(types {train_types}): the probe cannot be right"
        )
    y = np.array(labels, dtype=object)
    out = {}
    for stream, arr in states.items():
        for layer in range(arr.shape[0]):
            out[f"{stream}.{layer}"] = metrics.linear_probe_accuracy(
                arr[layer][~test], list(y[~test]), arr[layer][test], list(y[test]), l2=l2
            )
    return out, None


def _mean(values) -> float | None:
    v = np.asarray([x for x in values if x is not None and not np.isnan(x)], dtype=np.float64)
    return float(v.mean()) if v.size else None


def _grouped(values: np.ndarray, keys: list[str]) -> dict[str, float | None]:
    groups: dict[str, list[float]] = defaultdict(list)
    for k, v in zip(keys, values, strict=True):
        groups[k].append(float(v))
    return {k: _mean(v) for k, v in sorted(groups.items())}


def pe_summary(
    per_dim: np.ndarray, tasks: list[str], grippers: list[str], units: str, dims: list[str] | None = None
) -> dict[str, Any]:
    """The ``pe`` / ``pe_raw`` block of ``analysis.json`` from ``(N, D)`` per-sample, per-dim errors.

    ``per_dim`` is :func:`metrics.prediction_error_per_dim` in one space. A sample's PE is its mean
    over dimensions; ``overall`` the mean over samples; ``per_dim[d]`` the mean over the same samples
    of dimension ``d``, so ``mean(per_dim) == overall`` exactly, and ``per_dim_share[d] =
    per_dim[d] / sum(per_dim)`` is dimension ``d``'s share of the error (how much the gripper
    command outweighs the arm). Samples without a valid step are left out (``undefined_samples``).
    """
    per_dim = np.asarray(per_dim, dtype=np.float64)
    pe = per_dim.mean(axis=1)
    ok = ~np.isnan(pe)
    dim_means = per_dim[ok].mean(axis=0) if ok.any() else np.full(per_dim.shape[1], np.nan)
    total = float(np.sum(dim_means)) if ok.any() else 0.0
    return {
        "overall": _mean(pe),
        "per_task": _grouped(pe, tasks),
        "per_gripper": _grouped(pe, grippers),
        "per_dim": [None if np.isnan(v) else float(v) for v in dim_means],
        "per_dim_share": [float(v / total) for v in dim_means] if total > 0 else None,
        "dims": dims,
        "undefined_samples": int((~ok).sum()),
        "units": units,
    }


def capd_summary(values: np.ndarray, tasks: list[str], grippers: list[str]) -> dict[str, Any]:
    """Overall / per-task / per-gripper means of per-sample CAPD values (NaN samples left out)."""
    return {
        "overall": _mean(values),
        "per_task": _grouped(values, tasks),
        "per_gripper": _grouped(values, grippers),
        "undefined_samples": int(np.isnan(values).sum()),
    }


def _action_dim_names(meta, dim: int) -> list[str] | None:
    """The dataset's names of the action dimensions, when it has one per dimension."""
    names = (meta.features.get("action") or {}).get("names")
    if isinstance(names, dict):  # some datasets nest them, e.g. {"motors": [...]}
        names = next(iter(names.values()), None)
    if isinstance(names, list | tuple) and len(names) == dim and all(isinstance(n, str) for n in names):
        return list(names)
    return None


def run_analysis(opts: AnalysisOptions) -> dict[str, Any]:
    """Everything ``analysis.json`` holds (plus ``_arrays`` for the plots), timed."""
    from lerobot.datasets import LeRobotDataset, LeRobotDatasetMetadata
    from lerobot.datasets.factory import resolve_delta_timestamps

    t0 = time.perf_counter()
    ckpt = Path(opts.policy_path)
    if opts.batch_size < 1:
        raise AnalysisError(f"--batch_size must be >= 1, got {opts.batch_size}")
    if not ckpt.is_dir():
        raise AnalysisError(f"--policy.path={opts.policy_path!r}: no such checkpoint folder")
    root = Path(opts.root) if opts.root else None
    if root is not None and not (root / "meta" / "info.json").is_file():
        raise AnalysisError(
            f"--dataset.root={opts.root!r} is not a LeRobot dataset folder (no meta/info.json)"
        )
    meta = LeRobotDatasetMetadata(opts.repo_id, root=root)
    label = f"dataset {opts.repo_id!r}" + (f" at {root}" if root else "")
    ds_vocab = dataset_vocabulary(meta.features, label)
    cfg = read_checkpoint_config(ckpt, opts.device)
    if cfg.gripper_vocabulary is None:
        cfg.resolve_vocabulary(meta)
    kwargs = {"video_backend": opts.video_backend} if opts.video_backend else {}
    dataset = LeRobotDataset(
        opts.repo_id, root=root, delta_timestamps=resolve_delta_timestamps(cfg, meta), **kwargs
    )
    vocab, types_of = cfg.gripper_vocabulary, cfg.gripper_instance_types

    episodes = select_episodes(episode_instances(dataset, ds_vocab), opts.episodes, opts.heldout_fraction)
    samples = dataset_samples(dataset, ds_vocab, episodes, opts.max_samples, opts.frame_stride)
    if not samples:
        raise AnalysisError(f"{label}: the selected episodes {episodes} have no frame to analyse")
    for s in samples:
        for level in GRIPPER_LEVELS:
            if getattr(s, level) not in vocab[level]:
                raise AnalysisError(
                    f"{label}: {level} {getattr(s, level)!r} of episode {s.episode} is not in the checkpoint's "
                    f"vocabulary ({', '.join(vocab[level])})"
                )
    reads_gripper = cfg.gripper_tokenizer != "none"
    notes: list[str] = list(opts.notes)

    # --- the identities to feed --------------------------------------------------------------------------
    split = _choose_probe_split(samples, opts, vocab, types_of)
    pairs_seen = [p for p, _ in Counter((s.platform, s.instance) for s in samples).most_common()]
    if opts.capd_grippers:
        capd_specs = parse_grippers(opts.capd_grippers, vocab, "--capd_grippers")
        capd_source = "--capd_grippers"
    else:
        recorded = getattr(cfg, "trained_grippers", None)
        if recorded:
            trained, why = (
                [(g["platform"], g["instance"]) for g in recorded],
                "recorded in the checkpoint's config",
            )
        else:
            trained, why = trained_grippers(ckpt)
        if trained:
            capd_specs = list(dict.fromkeys(GripperSpec(i) for _, i in trained if i in vocab["instance"]))
            capd_source = f"trained grippers ({why})"
        else:
            held = split["holdout_instance"]
            capd_specs = list(dict.fromkeys(GripperSpec(i) for _, i in pairs_seen if i != held))
            capd_source = f"grippers of the analysed samples except the probe's held-out one ({why})"
    if opts.fixed_gripper:
        fixed = parse_gripper(opts.fixed_gripper, vocab, "--fixed_gripper")
        if fixed.platform is None:
            fixed = GripperSpec(
                fixed.instance, next((p for p, i in pairs_seen if i == fixed.instance), pairs_seen[0][0])
            )
    else:
        first = capd_specs[0].instance if capd_specs else pairs_seen[0][1]
        fixed = GripperSpec(first, next((p for p, i in pairs_seen if i == first), pairs_seen[0][0]))

    run_capd = reads_gripper and len(capd_specs) >= 2
    run_fixed = reads_gripper
    n_passes = 1 + (len(capd_specs) if run_capd else 0) + (1 if run_fixed else 0)

    policy, pre, post = load_checkpoint(cfg, ckpt, meta)
    cfg = policy.config
    normalize = ActionNormalizer.from_pipelines(pre, post)

    # --- predictions and hidden states ---------------------------------------------------------------------
    capture = HiddenStateCapture(policy, pool=opts.probe_pool)
    predictor = _Predictor(policy, pre, post, capture, opts.seed)
    # per-sample, per-dimension PE in both spaces; per-sample CAPD in both spaces
    pe_norm_dims, pe_raw_dims, capd_norm, capd_raw = [], [], [], []
    states_true: dict[str, list] = defaultdict(list)
    states_fixed: dict[str, list] = defaultdict(list)
    chunk, max_dim = cfg.chunk_size, cfg.max_action_dim
    batches = [samples[i : i + opts.batch_size] for i in range(0, len(samples), opts.batch_size)]
    bar = tqdm(total=len(batches) * n_passes, desc="gvla-analyze", unit="pass", disable=not opts.progress)
    t_pred = time.perf_counter()
    with capture, logging_redirect_tqdm():
        for step, group in enumerate(batches):
            raw = collate([dataset[s.index] for s in group])
            gt = raw.pop("action").float()
            pad = raw.pop("action_is_pad", None)
            gens = [torch.Generator().manual_seed(opts.seed * 1_000_003 + s.index) for s in group]
            noise = torch.stack([torch.randn(chunk, max_dim, generator=g) for g in gens])
            pred, st = predictor(raw, group, None, noise, step)
            bar.update()
            pe_raw_dims.append(metrics.prediction_error_per_dim(pred, gt, pad))
            pe_norm_dims.append(metrics.prediction_error_per_dim(normalize(pred), normalize(gt), pad))
            for stream, arr in st.items():
                states_true[stream].append(arr.numpy())
            if run_capd:
                chunks = []
                for spec in capd_specs:
                    out, _ = predictor(raw, group, spec, noise, step)
                    chunks.append(out.numpy())
                    bar.update()
                stacked = np.stack(chunks, axis=1)  # (B, K, H, D) in dataset units
                capd_raw.append(metrics.capd(stacked))
                capd_norm.append(metrics.capd(normalize(stacked)))
            if run_fixed:
                _, st_fixed = predictor(raw, group, fixed, noise, step)
                bar.update()
                for stream, arr in st_fixed.items():
                    states_fixed[stream].append(arr.numpy())
    bar.close()
    predict_s = time.perf_counter() - t_pred

    # --- metrics -------------------------------------------------------------------------------------------------
    tasks = [s.task for s in samples]
    instances = [s.instance for s in samples]
    types = [s.type for s in samples]
    result: dict[str, Any] = {
        "checkpoint": str(ckpt),
        "gripper_tokenizer": cfg.gripper_tokenizer,
        "ablation": getattr(cfg, "ablation", None),
        "backbone": f"{cfg.backbone} ({cfg.backbone_size})",
        "dataset": {"repo_id": opts.repo_id, "root": str(root) if root else None, "episodes": episodes},
        "samples": len(samples),
        "grippers": {
            inst: {
                "platform": Counter(s.platform for s in samples if s.instance == inst).most_common(1)[0][0],
                "type": types_of[inst],
                "samples": sum(1 for s in samples if s.instance == inst),
            }
            for inst in dict.fromkeys(instances)
        },
    }
    action_dim = pe_raw_dims[0].shape[1]
    dims = _action_dim_names(meta, action_dim)
    relative = bool(getattr(cfg, "use_relative_actions", False))
    norm_info = normalize.describe()
    norm_info["relative_actions"] = relative
    norm_info["note"] = (
        "PE / CAPD (normalised): the checkpoint's action normaliser applied to the dataset-unit actions "
        "(prediction after the postprocessor, ground truth as recorded)"
        + (
            "; use_relative_actions=true: the normaliser is applied to absolute actions, which leaves PE "
            "equal to the model's relative space (a per-dimension affine map; the offsets cancel) but not "
            "CAPD's denominator"
            if relative
            else ""
        )
        + ("; the checkpoint normalises no action, normalised == raw" if normalize.is_identity else "")
    )
    result["action_normalization"] = norm_info
    space = f"normalised ({normalize.mode.value}, {normalize.source}), mean |error| over valid chunk steps and dims"
    result["pe"] = pe_summary(np.concatenate(pe_norm_dims), tasks, instances, space, dims)
    result["pe_raw"] = pe_summary(
        np.concatenate(pe_raw_dims),
        tasks,
        instances,
        "dataset units (after the checkpoint's postprocessor), mean |error| over valid chunk steps and dims",
        dims,
    )
    capd_meta = {"grippers": [s.label() for s in capd_specs], "source": capd_source}
    if run_capd:
        result["capd"] = {**capd_summary(np.concatenate(capd_norm), tasks, instances), **capd_meta}
        result["capd"].update(units=f"normalised ({normalize.mode.value})", reason=None)
        result["capd_raw"] = {**capd_summary(np.concatenate(capd_raw), tasks, instances), **capd_meta}
        result["capd_raw"].update(units="dataset units", reason=None)
    else:
        reason = (
            "gripper_tokenizer=none reads no gripper identity: the chunk cannot change, CAPD is 0 by construction"
            if not reads_gripper
            else f"CAPD needs at least 2 gripper identities, the set has {[s.label() for s in capd_specs]} ({capd_source})"
        )
        for key, units in (("capd", f"normalised ({normalize.mode.value})"), ("capd_raw", "dataset units")):
            result[key] = {
                "overall": 0.0 if not reads_gripper else None,
                "per_task": {t: 0.0 for t in sorted(set(tasks))} if not reads_gripper else {},
                "per_gripper": {},
                **capd_meta,
                "units": units,
                "reason": reason,
            }

    true_states = {k: np.concatenate(v, axis=1) for k, v in states_true.items()}
    fixed_states = (
        {k: np.concatenate(v, axis=1) for k, v in states_fixed.items()} if run_fixed else true_states
    )
    lpa, lpa_reason = _probe_layers(true_states, types, split, opts.probe_l2)
    lpa_fixed, _ = _probe_layers(fixed_states, types, split, opts.probe_l2) if lpa else ({}, None)
    train_types = sorted({t for t, is_test in zip(types, split["test"], strict=True) if not is_test})
    gcs_reason = (
        None if run_fixed else "gripper_tokenizer=none reads no gripper identity: GCS is 0 by construction"
    )
    result["probe"] = {
        "split": split["split"],
        "holdout_instance": split["holdout_instance"],
        "holdout_type": split["holdout_type"],
        "train_types": train_types,
        "train_samples": int((~split["test"]).sum()),
        "test_samples": int(split["test"].sum()),
        "pool": opts.probe_pool,
        "fixed_gripper": f"{fixed.platform}/{fixed.instance}",
        "reason": lpa_reason,
        "gcs_reason": gcs_reason,
    }
    layers = []
    for stream, arr in true_states.items():
        for layer in range(arr.shape[0]):
            name = f"{stream}.{layer}"
            entry: dict[str, Any] = {"layer": name, "stream": stream, "index": layer}
            entry["lpa"] = lpa.get(name)
            entry["lpa_fixed"] = lpa_fixed.get(name)
            entry["gcs"] = metrics.gripper_contribution_score(entry["lpa"], entry["lpa_fixed"])
            # normalised by the pooled within-type std (scale-free across layers); raw kept beside it
            entry["s_type"] = metrics.type_sensitivity_normalized(arr[layer], types, instances)
            entry["s_type_raw"] = metrics.type_sensitivity(arr[layer], types, instances)
            entry["s_type_within_std"] = metrics.within_type_std(arr[layer], types, instances)
            layers.append(entry)
    result["layers"] = layers
    result["gcs"] = {
        "mean": _mean(e["gcs"] for e in layers),
        "mean_vlm": _mean(e["gcs"] for e in layers if e["stream"] == "vlm"),
        "mean_expert": _mean(e["gcs"] for e in layers if e["stream"] == "expert"),
    }
    result["s_type"] = {e["layer"]: e["s_type"] for e in layers if e["stream"] == "expert"}
    result["s_type_raw"] = {e["layer"]: e["s_type_raw"] for e in layers if e["stream"] == "expert"}
    if len(set(types)) < 2:
        notes.append(f"S_type is 0: the analysed samples have one gripper type ({types[0]})")
    elif any(e["s_type"] is None for e in layers):
        undefined = [e["layer"] for e in layers if e["s_type"] is None]
        notes.append(f"S_type (normalised) is undefined at {', '.join(undefined)}: no within-type spread")

    # --- embeddings ------------------------------------------------------------------------------------------------
    emb_grippers = [(p, i) for p, i in pairs_seen]
    seen = {i for _, i in emb_grippers}
    for inst in vocab["instance"]:
        if inst not in seen:
            emb_grippers.append((pairs_seen[0][0], inst))
    emb_grippers.sort(key=lambda pi: (vocab["type"].index(types_of[pi[1]]), vocab["instance"].index(pi[1])))
    text_tok = _text_tokenizer(pre) if cfg.gripper_tokenizer == "language" else None
    enc, enc_reason = gripper_encodings(policy, emb_grippers, seed=opts.seed, tokenizer=text_tok)
    emb: dict[str, Any] = {
        "tokenizer": cfg.gripper_tokenizer,
        "grippers": [f"{p}/{i}" for p, i in emb_grippers],
        "types": [types_of[i] for _, i in emb_grippers],
        "reason": enc_reason,
    }
    if enc is not None:
        sim = metrics.cosine_similarity_matrix(enc)
        emb["similarity"] = sim.round(6).tolist()
        emb["type_clustering"] = metrics.type_clustering(sim, emb["types"])
    result["embeddings"] = emb
    result["notes"] = notes
    wall = time.perf_counter() - t0
    result["timing"] = {
        "wall_s": round(wall, 3),
        "predict_s": round(predict_s, 3),
        "passes": predictor.passes,
        "passes_per_batch": n_passes,
        "device": str(cfg.device),
    }
    return result


def _text_tokenizer(pre):
    """The text tokenizer of the checkpoint's preprocessor (its tokenizer step)."""
    for step in getattr(pre, "steps", []):
        tok = getattr(step, "input_tokenizer", None)
        if tok is not None:
            return tok
    return None
