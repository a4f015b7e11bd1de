"""Pre / post processors of the ``gvla`` policy and GVLA's registered processor steps.

The pipelines are pi0's / pi0.5's (LeRobot's own steps, in the same order) plus two GVLA steps:

* ``gvla_gripper_processor`` carries the gripper identity: it maps the batch's
  ``observation.gripper.{platform,type,instance}`` indices from the vocabulary their source
  declares (the training dataset's features, or the environment's ``gripper_vocabulary``) to the
  checkpoint's vocabulary *by name*; it never normalizes them and never assumes an order; when a
  batch has none (a real robot) it supplies the fixed gripper of the config; for the ``language``
  baseline (only) it writes the gripper-specific description into the task text.
* ``gvla_tokenizer_processor``: LeRobot's tokenizer step that also loads the tokenizer GVLA ships
  (``gvla-tiny``), offline.

Normalization statistics are made safe before they reach LeRobot's normalizer: a dimension whose
quantile (or min/max, std) range is degenerate, such as a binary suction command with q01 == q99,
would otherwise be divided by 1e-8.
"""

from __future__ import annotations

import functools
import logging
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import torch
from lerobot.configs import PipelineFeatureType, PolicyFeature
from lerobot.lerobot_types import EnvTransition, TransitionKey
from lerobot.policies.pi0.processor_pi0 import Pi0NewLineProcessor
from lerobot.policies.pi05.processor_pi05 import Pi05PrepareStateTokenizerProcessorStep
from lerobot.processor import (
    AbsoluteActionsProcessorStep,
    PolicyAction,
    PolicyProcessorPipeline,
    ProcessorStep,
    ProcessorStepRegistry,
    RelativeActionsProcessorStep,
    TokenizerProcessorStep,
    make_default_policy_processor_steps,
    make_policy_processor_pipelines,
)
from lerobot.utils.constants import (
    OBS_STATE,
    POLICY_POSTPROCESSOR_DEFAULT_NAME,
    POLICY_PREPROCESSOR_DEFAULT_NAME,
)

from miga_taxonomy import EPISODE_COLUMNS, GRIPPER_KEYS, GRIPPER_LEVELS

from .configuration_gvla import TINY_TOKENIZER, GVLAConfig
from .layouts import LAYOUT_KEYS, GVLALayoutCheckStep, describe, features_layout
from .vocabulary import (
    DECLARED_VOCABULARY_KEY,
    GripperVocabularyError,
    check_ids_in_range,
    check_vocabulary_layout,
    dataset_label,
    fixed_gripper_ids,
)

logger = logging.getLogger(__name__)

DEGENERATE_TOL = 1e-6


# --------------------------------------------------------------------------------------------------
# Statistics
# --------------------------------------------------------------------------------------------------
def sanitize_stats(
    stats: dict[str, dict[str, Any]] | None, keys: set[str] | None = None, inplace: bool = False
) -> dict | None:
    """Widen degenerate normalization ranges so that no input is divided by ~0.

    Per dimension: quantiles (q01/q99, q10/q90) with no spread fall back to min/max when those
    differ, else to value +- 1; min == max becomes value +- 1; std == 0 becomes 1. Other entries are
    untouched, so unnormalizing inverts normalizing exactly. ``keys`` limits the fix to the
    features that are normalized (default: all).
    """
    if stats is None:
        return None
    out = stats if inplace else {}
    for key, entry in stats.items():
        if not isinstance(entry, dict) or (keys is not None and key not in keys):
            out[key] = entry
            continue
        new = entry if inplace else dict(entry)
        arrays = {k: _as_array(v) for k, v in entry.items()}
        changed = []
        lo_all, hi_all = arrays.get("min"), arrays.get("max")
        for lo_name, hi_name in (("q01", "q99"), ("q10", "q90"), ("min", "max")):
            lo, hi = arrays.get(lo_name), arrays.get(hi_name)
            if lo is None or hi is None or lo.shape != hi.shape:
                continue
            bad = np.abs(hi - lo) <= DEGENERATE_TOL
            if not bad.any():
                continue
            lo, hi = lo.astype(np.float64).copy(), hi.astype(np.float64).copy()
            if lo_name != "min" and lo_all is not None and hi_all is not None and lo_all.shape == lo.shape:
                spread = (hi_all - lo_all) > DEGENERATE_TOL
                use = bad & spread
                lo[use], hi[use] = lo_all[use], hi_all[use]
                bad = bad & ~spread
            center = (lo + hi) / 2
            lo[bad], hi[bad] = center[bad] - 1.0, center[bad] + 1.0
            new[lo_name] = _like(entry[lo_name], lo)
            new[hi_name] = _like(entry[hi_name], hi)
            changed.append(lo_name)
        std = arrays.get("std")
        if std is not None and (std <= DEGENERATE_TOL).any():
            fixed = std.astype(np.float64).copy()
            fixed[fixed <= DEGENERATE_TOL] = 1.0
            new["std"] = _like(entry["std"], fixed)
            changed.append("std")
        if changed:
            logger.info("GVLA: widened degenerate normalization stats of %s (%s)", key, ", ".join(changed))
        out[key] = new
    return out


#: where a saved checkpoint keeps its normalizer statistics: (pipeline file, step registry name). The
#: preprocessor's normalizer holds every feature's; the postprocessor's unnormalizer (the actions)
#: fills in what the former lacks.
NORMALIZER_FILES = (
    (f"{POLICY_PREPROCESSOR_DEFAULT_NAME}.json", "normalizer_processor"),
    (f"{POLICY_POSTPROCESSOR_DEFAULT_NAME}.json", "unnormalizer_processor"),
)
RENORMALIZE_HINT = "pass --policy.renormalize=true to normalise with this dataset's statistics instead"


def checkpoint_normalizer_stats(source: str) -> tuple[dict[str, dict[str, np.ndarray]] | None, str]:
    """The normalizer statistics saved with the checkpoint ``source`` (local folder or hub id).

    Read from the state files of its saved ``policy_preprocessor`` normalizer and
    ``policy_postprocessor`` unnormalizer (the preprocessor's win where both have a feature).
    Returns (stats, where they came from), or (None, why there are none) when the checkpoint has
    no saved pipeline (one written by ``save_pretrained`` alone). A pipeline file that names a
    state file that cannot be read is an error: the checkpoint is broken, not merely older.
    """
    import json

    from safetensors.torch import load_file

    from .backbones import resolve_checkpoint_file
    from .checkpoints import CheckpointError

    out: dict[str, dict[str, np.ndarray]] = {}
    read, missing = [], []
    for config_name, registry_name in NORMALIZER_FILES:
        try:
            pipeline_file = resolve_checkpoint_file(source, config_name)
        except FileNotFoundError as err:
            # a local folder simply lacks it; for anything else say what the lookup met (hub, offline)
            missing.append(config_name if Path(source).is_dir() else str(err))
            continue
        try:
            steps = json.loads(pipeline_file.read_text()).get("steps") or []
        except (OSError, ValueError) as err:
            raise CheckpointError(
                f"--policy.init_from={source}: {config_name} cannot be read ({err}); {RENORMALIZE_HINT}"
            ) from None
        for step in steps:
            if not isinstance(step, dict) or step.get("registry_name") != registry_name:
                continue
            state_name = step.get("state_file")
            if not state_name:
                continue
            try:
                state = load_file(str(resolve_checkpoint_file(source, state_name)))
            except (FileNotFoundError, OSError, ValueError) as err:
                raise CheckpointError(
                    f"--policy.init_from={source}: {config_name} keeps its {registry_name} statistics in "
                    f"{state_name}, which cannot be read ({err}); restore it, or {RENORMALIZE_HINT}"
                ) from None
            found: dict[str, dict[str, np.ndarray]] = {}
            for flat_key, tensor in state.items():
                key, stat = flat_key.rsplit(".", 1)
                found.setdefault(key, {})[stat] = tensor.detach().cpu().numpy()
            for key, entry in found.items():
                out.setdefault(key, entry)  # the preprocessor's (read first) win
            read.append(state_name)
    if not read:
        why = f"no {' / '.join(missing)}" if missing else "no normalizer state in its saved pipelines"
        return None, why
    return out, ", ".join(read)


def init_from_stats(
    config: GVLAConfig, dataset_stats: dict[str, dict[str, Any]] | None, dataset_meta: Any | None
) -> dict[str, dict[str, Any]] | None:
    """The statistics an ``init_from`` run normalises with (``renormalize=False``).

    Every normalized feature that the source checkpoint saved statistics for keeps the source's:
    its weights (a frozen backbone above all) were trained on inputs and targets on that scale,
    and a small adaptation dataset's statistics would shift both. A feature the source lacks, or
    has in another shape or layout (``init_from`` may move to another layout), keeps this
    dataset's. Every other entry of ``dataset_stats`` is left as it is.
    """
    source = str(config.init_from)
    saved, origin = checkpoint_normalizer_stats(source)
    if saved is None:
        logger.warning(
            "GVLA: init_from=%s has no saved normalizer statistics (%s), so this run normalises with its "
            "dataset's statistics, a scale the source's weights were not trained on; pass "
            "--policy.renormalize=true to say that is meant",
            source,
            origin,
        )
        return dataset_stats
    out = dict(dataset_stats or {})
    moved = _layout_changes(config, source, dataset_meta)
    kept, own = [], []
    for key in sorted(_normalized_keys(config)):
        entry = saved.get(key)
        if entry is None:
            own.append(key)
            continue
        reason = moved.get(key) or _shape_change(entry, out.get(key))
        if reason is not None:
            logger.warning(
                "GVLA: init_from=%s: %s %s, so it is normalised with this dataset's statistics",
                source,
                key,
                reason,
            )
            own.append(key)
            continue
        out[key] = entry
        kept.append(key)
    logger.info(
        "GVLA: init_from=%s: the normalizer keeps the source checkpoint's statistics (%s) for %s; this "
        "dataset's for %s (--policy.renormalize=true takes every one from this dataset)",
        source,
        origin,
        kept or "no feature",
        own or "none",
    )
    return out


def _shape_change(saved: dict[str, Any], theirs: Any) -> str | None:
    """Why the source's statistics of a feature cannot stand for this dataset's (None: they can)."""
    if not isinstance(theirs, dict):
        return None
    for stat in sorted(set(saved) & set(theirs) - {"count"}):
        ours, other = np.shape(saved[stat]), np.shape(_as_array(theirs[stat]))
        if ours != other:
            return f"has {stat} of shape {ours} in the source checkpoint but {other} in this dataset"
    return None


def _layout_changes(config: GVLAConfig, source: str, dataset_meta: Any | None) -> dict[str, str]:
    """Feature key -> how this run's state / action layout differs from the source checkpoint's."""
    from .configuration_gvla import read_checkpoint_config

    theirs = read_checkpoint_config(source).get("trained_layout") or {}
    features = getattr(dataset_meta, "features", None)
    ours = features_layout(features) if isinstance(features, dict) else (config.trained_layout or {})
    out = {}
    for what, key in LAYOUT_KEYS.items():
        a, b = theirs.get(what), ours.get(what)
        if not a or not b:
            continue
        named = a.get("names") is not None and b.get("names") is not None
        if (
            a.get("dim") != b.get("dim")
            or a.get("layout") != b.get("layout")
            or (named and a["names"] != b["names"])
        ):
            out[key] = f"is in the layout {describe(b)} here, {describe(a)} in the source checkpoint"
    return out


def _as_array(value) -> np.ndarray | None:
    if isinstance(value, torch.Tensor):
        return value.detach().cpu().numpy()
    if isinstance(value, np.ndarray):
        return value
    if isinstance(value, list | tuple | float | int):
        try:
            return np.asarray(value, dtype=np.float64)
        except (TypeError, ValueError):
            return None
    return None


def _like(template, array: np.ndarray):
    if isinstance(template, torch.Tensor):
        return torch.as_tensor(array, dtype=template.dtype)
    if isinstance(template, np.ndarray):
        return array.astype(template.dtype)
    return array.tolist()


# --------------------------------------------------------------------------------------------------
# Tokenizer
# --------------------------------------------------------------------------------------------------
@functools.cache
def load_tiny_tokenizer():
    """The small instruction tokenizer shipped with the package (vocabulary <= 1024), offline."""
    from transformers import PreTrainedTokenizerFast

    path = resources.files("lerobot_gvla") / "assets" / "tiny_tokenizer" / "tokenizer.json"
    return PreTrainedTokenizerFast(
        tokenizer_file=str(path),
        bos_token="<bos>",
        eos_token="<eos>",
        unk_token="<unk>",
        pad_token="<pad>",
    )


@ProcessorStepRegistry.register(name="gvla_tokenizer_processor")
@dataclass
class GVLATokenizerProcessorStep(TokenizerProcessorStep):
    """LeRobot's tokenizer step; ``tokenizer_name="gvla-tiny"`` loads the shipped tokenizer."""

    def __post_init__(self):
        if self.tokenizer is None and self.tokenizer_name == TINY_TOKENIZER:
            self.input_tokenizer = load_tiny_tokenizer()
            return
        super().__post_init__()


# --------------------------------------------------------------------------------------------------
# Gripper identity
# --------------------------------------------------------------------------------------------------
@ProcessorStepRegistry.register(name="gvla_gripper_processor")
@dataclass
class GVLAGripperProcessorStep(ProcessorStep):
    """Carries the gripper identity into the policy, mapped by name to the checkpoint vocabulary.

    The step never assumes which vocabulary a batch's ``observation.gripper.*`` indices are in; the
    batch's source declares it:

    * a batch that declares its own (``transition[INFO]["gripper_vocabulary"]``, what the ``miga``
      env's processor adds from ``env.unwrapped.gripper_vocabulary``) is read in it;
    * a dataset batch (it carries LeRobotDataset's ``episode_index`` / ``index``) is read in
      ``source_vocabulary``, the training dataset's (the names of its features);
    * any other (live) batch in ``live_vocabulary``, which a deployment sets explicitly.

    A batch whose vocabulary is declared by none of these is refused with an error saying how to
    declare it. The ids are never normalized. A batch without gripper keys (a real robot) gets
    ``fixed_gripper``. For the ``language`` baseline (``language=True``) the gripper-specific
    description is written in front of the task text: the one the dataset's episodes give for the
    (task, instance) pair (``language_descriptions``), else the instance's description
    (``language_fallback``, with a warning).

    Attributes:
        model_vocabulary: the checkpoint's names by level (what the output indices refer to).
        source_vocabulary: vocabulary of dataset batches (None: dataset batches carry no ids).
        live_vocabulary: vocabulary of live batches that declare none (None: they must declare it).
        fixed_gripper: {"platform", "type", "instance"} names used when a batch has no gripper;
            None leaves such a batch as it is (the policy then uses ``--policy.fixed_gripper``).
        language: whether to put the gripper description into the task (``language`` baseline).
        language_descriptions: instance -> task -> gripper description, from the dataset's episodes.
        language_fallback: instance -> description for pairs the table does not have.
    """

    model_vocabulary: dict[str, list[str]] | None = None
    source_vocabulary: dict[str, list[str]] | None = None
    live_vocabulary: dict[str, list[str]] | None = None
    fixed_gripper: dict[str, str] | None = None
    language: bool = False
    language_descriptions: dict[str, dict[str, str]] | None = None
    language_fallback: dict[str, str] | None = None
    task_key: str = "task"
    instance_types: dict[str, str] | None = None
    trained_grippers: list[dict[str, str]] | None = None

    def __post_init__(self):
        if self.model_vocabulary is None:
            raise GripperVocabularyError("gvla_gripper_processor needs the checkpoint's model_vocabulary")
        self.model_vocabulary = check_vocabulary_layout(self.model_vocabulary, "model_vocabulary")
        self._tables: dict[tuple, dict[str, torch.Tensor]] = {}
        for what, vocab in (
            ("source_vocabulary", self.source_vocabulary),
            ("live_vocabulary", self.live_vocabulary),
        ):
            if vocab is not None:
                check_vocabulary_layout(vocab, what)
        self._fixed = (
            fixed_gripper_ids(self.fixed_gripper, self.model_vocabulary, self.instance_types)
            if self.fixed_gripper is not None
            else None
        )
        self._warned: set[tuple[str, str]] = set()
        types = self.model_vocabulary["type"]
        # instance index -> index of its type (-1: type unknown), to check every (type, instance) pair
        self._instance_type = (
            torch.tensor(
                [
                    types.index(self.instance_types[n]) if self.instance_types.get(n) in types else -1
                    for n in self.model_vocabulary["instance"]
                ],
                dtype=torch.long,
            )
            if self.instance_types
            else None
        )
        self._trained = (
            {tuple(g[level] for level in GRIPPER_LEVELS) for g in self.trained_grippers}
            if self.trained_grippers is not None
            else None
        )
        self._checked: set[tuple[int, int, int]] = set()

    def __call__(self, transition: EnvTransition) -> EnvTransition:
        transition = transition.copy()
        observation = dict(transition.get(TransitionKey.OBSERVATION) or {})
        present = [GRIPPER_KEYS[level] in observation for level in GRIPPER_LEVELS]
        if all(present):
            origin, vocab = self._batch_vocabulary(transition)
            tables = self._tables_for(vocab)
            for level in GRIPPER_LEVELS:
                key = GRIPPER_KEYS[level]
                observation[key] = self._map(origin, vocab, tables, level, observation[key])
            self._check_types(observation)
            if origin != "dataset":  # a dataset batch comes from the data the checkpoint trains on
                self._check_seen(observation)
        elif any(present):
            missing = [GRIPPER_KEYS[lv] for lv, p in zip(GRIPPER_LEVELS, present, strict=True) if not p]
            raise GripperVocabularyError(
                f"the batch has only part of the gripper identity; missing {missing}"
            )
        elif self._fixed is None:
            return transition  # no gripper, no fixed one here: the policy's --policy.fixed_gripper decides
        else:
            bsize, device = _batch_size_and_device(observation)
            for level in GRIPPER_LEVELS:
                observation[GRIPPER_KEYS[level]] = torch.full(
                    (bsize,), self._fixed[level], dtype=torch.long, device=device
                )
        transition[TransitionKey.OBSERVATION] = observation
        if self.language:
            transition = self._add_language(transition, observation[GRIPPER_KEYS["instance"]])
        return transition

    def _batch_vocabulary(self, transition: EnvTransition) -> tuple[str, dict[str, list[str]]]:
        info = transition.get(TransitionKey.INFO)
        declared = info.get(DECLARED_VOCABULARY_KEY) if isinstance(info, dict) else None
        if declared is not None:
            return "declared", check_vocabulary_layout(
                declared, f"the batch's info[{DECLARED_VOCABULARY_KEY!r}]"
            )
        comp = transition.get(TransitionKey.COMPLEMENTARY_DATA) or {}
        if "episode_index" in comp or "index" in comp:
            if self.source_vocabulary is None:
                raise GripperVocabularyError(
                    "a dataset batch carries observation.gripper.* ids but this processor was built without "
                    "a dataset vocabulary (the training dataset had none); rebuild the processors for this "
                    "dataset (a new run with --policy.init_from=<checkpoint>)"
                )
            return "dataset", self.source_vocabulary
        if self.live_vocabulary is None:
            raise GripperVocabularyError(
                "a live batch carries observation.gripper.* ids but declares no vocabulary; declare it in the "
                f"transition's info[{DECLARED_VOCABULARY_KEY!r}] (the miga env's processors do this from "
                "env.unwrapped.gripper_vocabulary), or set the step's live_vocabulary, e.g. "
                "preprocessor_overrides={'gvla_gripper_processor': {'live_vocabulary': {'platform': [...], "
                "'type': [...], 'instance': [...]}}}"
            )
        return "live", self.live_vocabulary

    def _tables_for(self, vocab: dict[str, list[str]]) -> dict[str, torch.Tensor]:
        key = tuple(tuple(vocab[level]) for level in GRIPPER_LEVELS)
        if key not in self._tables:
            self._tables[key] = {
                level: torch.tensor(
                    [
                        self.model_vocabulary[level].index(n) if n in self.model_vocabulary[level] else -1
                        for n in names
                    ],
                    dtype=torch.long,
                )
                for level, names in zip(GRIPPER_LEVELS, key, strict=True)
            }
        return self._tables[key]

    def _map(self, origin: str, vocab: dict, tables: dict, level: str, value) -> torch.Tensor:
        idx = torch.as_tensor(value)
        if idx.is_floating_point() and not torch.equal(idx, idx.round()):
            raise GripperVocabularyError(f"{GRIPPER_KEYS[level]} must hold integer indices, got {idx}")
        idx = idx.long().reshape(idx.shape[0] if idx.ndim else 1, -1)[:, 0]
        source = vocab[level]
        check_ids_in_range(GRIPPER_KEYS[level], idx, source, origin)
        mapped = tables[level].to(idx.device)[idx]
        if (mapped < 0).any():
            unknown = sorted({source[i] for i in idx[mapped < 0].tolist()})
            raise GripperVocabularyError(
                f"{level} name(s) {unknown} of the batch are not in the checkpoint vocabulary; known "
                f"{level}s: {', '.join(self.model_vocabulary[level])}"
            )
        return mapped

    def _check_types(self, observation: dict) -> None:
        """Every (type, instance) pair must agree with the instance's type in the model vocabulary."""
        if self._instance_type is None:
            return
        inst = observation[GRIPPER_KEYS["instance"]]
        gtype = observation[GRIPPER_KEYS["type"]]
        expected = self._instance_type.to(inst.device)[inst]
        bad = (expected >= 0) & (expected != gtype)
        if bad.any():
            j = int(bad.nonzero()[0, 0])
            vocab = self.model_vocabulary
            name = vocab["instance"][int(inst[j])]
            raise GripperVocabularyError(
                f"the batch gives gripper instance {name!r} the type {vocab['type'][int(gtype[j])]!r}, but it is a "
                f"{vocab['type'][int(expected[j])]!r} gripper (its type in the checkpoint's vocabulary)"
            )

    def _check_seen(self, observation: dict) -> None:
        """Warn once per gripper the checkpoint was never trained on (``trained_grippers``)."""
        if self._trained is None:
            return
        keys = [GRIPPER_KEYS[level] for level in GRIPPER_LEVELS]
        rows = torch.stack([observation[k].reshape(-1) for k in keys], dim=1).tolist()
        for row in {tuple(r) for r in rows} - self._checked:
            self._checked.add(row)
            names = tuple(self.model_vocabulary[lv][i] for lv, i in zip(GRIPPER_LEVELS, row, strict=True))
            if names not in self._trained:
                logger.warning("GVLA: %s", unseen_gripper_message(names, self._trained))

    def description(self, task: str, instance: str) -> str:
        """The gripper-specific text the ``language`` baseline puts in front of ``task``."""
        table = (self.language_descriptions or {}).get(instance) or {}
        if task in table:
            return table[task]
        text = (self.language_fallback or {}).get(instance) or instance.replace("_", " ")
        if (task, instance) not in self._warned:
            self._warned.add((task, instance))
            logger.warning(
                "GVLA language baseline: no gripper description recorded for (task %r, instance %r); using the "
                "instance's description %r",
                task,
                instance,
                text,
            )
        return text

    def _add_language(self, transition: EnvTransition, instance: torch.Tensor) -> EnvTransition:
        comp = dict(transition.get(TransitionKey.COMPLEMENTARY_DATA) or {})
        tasks = comp.get(self.task_key)
        if tasks is None:
            return transition
        single = isinstance(tasks, str)
        tasks = [tasks] if single else list(tasks)
        names = [self.model_vocabulary["instance"][i] for i in instance.reshape(-1).tolist()]
        if len(names) == 1 and len(tasks) > 1:
            names = names * len(tasks)
        new = [
            f"{self.description(t, n).strip().rstrip('.')}. {t}" for n, t in zip(names, tasks, strict=True)
        ]
        comp[self.task_key] = new[0] if single else new
        transition[TransitionKey.COMPLEMENTARY_DATA] = comp
        return transition

    def get_config(self) -> dict[str, Any]:
        return {
            "model_vocabulary": self.model_vocabulary,
            "source_vocabulary": self.source_vocabulary,
            "live_vocabulary": self.live_vocabulary,
            "fixed_gripper": self.fixed_gripper,
            "language": self.language,
            "language_descriptions": self.language_descriptions,
            "language_fallback": self.language_fallback,
            "task_key": self.task_key,
            "instance_types": self.instance_types,
            "trained_grippers": self.trained_grippers,
        }

    def transform_features(
        self, features: dict[PipelineFeatureType, dict[str, PolicyFeature]]
    ) -> dict[PipelineFeatureType, dict[str, PolicyFeature]]:
        return features


def unseen_gripper_message(names: tuple[str, str, str], trained: set[tuple[str, str, str]]) -> str:
    """What is unseen about the (platform, type, instance) ``names`` and what the policy will use."""
    platform, gtype, instance = names
    seen = {level: {t[i] for t in trained} for i, level in enumerate(GRIPPER_LEVELS)}
    same_type = sorted({t[2] for t in trained if t[1] == gtype})
    parts = []
    if instance not in seen["instance"]:
        if gtype in seen["type"]:
            uses = (
                f"it uses its type's prompt P(g) and the {gtype!r} adapter pool, trained on {same_type}; its "
                f"instance prompt P(u) is untrained (to adapt: --policy.init_from=<checkpoint> "
                f"--policy.adapt_instances=[{instance}])"
            )
        else:
            uses = f"its type {gtype!r} was never trained either: its P(g), P(u) and {gtype!r} adapter pool are untrained"
        parts.append(f"gripper instance {instance!r} (type {gtype!r}); {uses}")
    if platform not in seen["platform"]:
        parts.append(f"platform {platform!r}: its prompt P(r) and platform adapter pool are untrained")
    if not parts:
        parts.append(
            f"the pair (platform {platform!r}, instance {instance!r}), though it trained on each of them apart: "
            "it uses their trained prompts and adapter pools"
        )
    return "this checkpoint was never trained on " + "; nor on ".join(parts)


def _normalized_keys(config) -> set[str]:
    return set(config.input_features or {}) | set(config.output_features or {})


def _batch_size_and_device(observation: dict) -> tuple[int, torch.device]:
    state = observation.get(OBS_STATE)
    for value in [state, *observation.values()]:
        if isinstance(value, torch.Tensor) and value.ndim >= 1:
            return value.shape[0], value.device
    return 1, torch.device("cpu")


def episode_gripper_descriptions(dataset_meta: Any) -> dict[str, dict[str, str]]:
    """instance -> task -> gripper description, from a dataset's per-episode columns.

    Reads LeRobot's episodes table: each episode's ``tasks``, its ``miga/instance`` and its
    ``miga/gripper_description``. Empty (with a warning) when the dataset lacks those columns.
    """
    episodes = getattr(dataset_meta, "episodes", None)
    inst_col, desc_col = EPISODE_COLUMNS["instance"], EPISODE_COLUMNS["gripper_description"]
    columns = set(getattr(episodes, "column_names", None) or [])
    needed = {"tasks", inst_col, desc_col}
    if episodes is None or not needed <= columns:
        logger.warning(
            "GVLA language baseline: %s has no per-episode columns %s; the prompt falls back to each "
            "instance's taxonomy description",
            dataset_label(dataset_meta),
            sorted(needed - columns),
        )
        return {}
    data = episodes.select_columns(sorted(needed)).to_dict()
    out: dict[str, dict[str, str]] = {}
    for tasks, instance, text in zip(data["tasks"], data[inst_col], data[desc_col], strict=True):
        if not instance or not text:
            continue
        for task in [tasks] if isinstance(tasks, str) else list(tasks or []):
            out.setdefault(str(instance), {}).setdefault(str(task), str(text))
    return out


def language_fallback(config: GVLAConfig) -> dict[str, str]:
    """instance -> its description (the taxonomy's or the dataset's), for the ``language`` baseline."""
    descriptions = config.gripper_descriptions or {}
    return {
        name: descriptions.get(name) or name.replace("_", " ")
        for name in config.gripper_vocabulary["instance"]
    }


# --------------------------------------------------------------------------------------------------
# Pipelines
# --------------------------------------------------------------------------------------------------
def make_gvla_pre_post_processors(
    config: GVLAConfig,
    dataset_stats: dict[str, dict[str, torch.Tensor]] | None = None,
    dataset_meta: Any | None = None,
) -> tuple[
    PolicyProcessorPipeline[dict[str, Any], dict[str, Any]],
    PolicyProcessorPipeline[PolicyAction, PolicyAction],
]:
    """pi0 / pi0.5's pipelines (LeRobot's steps, same order) plus the GVLA gripper step."""
    if config.input_features:
        config.validate_features()  # keeps observation.gripper.* out of the normalizer
    if dataset_meta is None:  # lerobot-train builds the policy (with the dataset) before the processors
        dataset_meta = getattr(config, "_runtime_dataset_meta", None)
    if config.gripper_vocabulary is None or dataset_meta is not None:
        config.resolve_vocabulary(dataset_meta)
    language = config.gripper_tokenizer == "language"
    if config.init_from and not config.renormalize:
        # a new run from a checkpoint: lerobot-train hands this dataset's statistics, the weights
        # were trained on the source's
        dataset_stats = init_from_stats(config, dataset_stats, dataset_meta)
    elif config.init_from:
        logger.info(
            "GVLA: init_from=%s, renormalize=true: the normalizer takes this dataset's statistics",
            config.init_from,
        )
    stats = sanitize_stats(dataset_stats, keys=_normalized_keys(config))
    relative_step = RelativeActionsProcessorStep(
        enabled=config.use_relative_actions,
        exclude_joints=getattr(config, "relative_exclude_joints", []),
        action_names=getattr(config, "action_feature_names", None),
    )
    steps = make_default_policy_processor_steps(config, stats)
    gripper_step = GVLAGripperProcessorStep(
        model_vocabulary=config.gripper_vocabulary,
        source_vocabulary=config.dataset_gripper_vocabulary,
        fixed_gripper=config.fixed_gripper,
        language=language,
        language_descriptions=episode_gripper_descriptions(dataset_meta)
        if language and dataset_meta
        else None,
        language_fallback=language_fallback(config) if language else None,
        instance_types=config.gripper_instance_types,
        trained_grippers=config.trained_grippers,
    )
    tokenizer = GVLATokenizerProcessorStep(
        tokenizer_name=config.resolved_tokenizer_name,
        max_length=config.resolved_tokenizer_max_length,
        padding_side="right",
        padding="max_length",
    )
    # gripper_tokenizer=none reads no gripper: its pipeline is pi0's / pi0.5's (plus the layout check)
    gripper = [gripper_step] if config.uses_gripper_identity or language else []
    layout_step = GVLALayoutCheckStep(trained_layout=config.trained_layout)
    if config.backbone == "pi05":
        input_steps: list[ProcessorStep] = [
            steps.rename_observations,
            layout_step,  # a robot / env of another layout: a clear error, not the normalizer's shape error
            steps.add_batch_dim,
            relative_step,
            steps.normalize,  # before the state tokenizer, which discretizes the normalized state
            *gripper,
            Pi05PrepareStateTokenizerProcessorStep(max_state_dim=config.max_state_dim),
            tokenizer,
            steps.to_device,
        ]
    else:
        input_steps = [
            steps.rename_observations,
            layout_step,
            steps.add_batch_dim,
            *gripper,
            Pi0NewLineProcessor(),
            tokenizer,
            steps.to_device,
            relative_step,
            steps.normalize,
        ]
    output_steps: list[ProcessorStep] = [
        steps.unnormalize,
        AbsoluteActionsProcessorStep(enabled=config.use_relative_actions, relative_step=relative_step),
        steps.to_cpu,
    ]
    return make_policy_processor_pipelines(input_steps=input_steps, output_steps=output_steps)
