"""Gripper vocabularies of the ``gvla`` policy: where a batch's indices come from and what they mean.

One home for every rule that turns gripper indices into names and back:

* :func:`read_dataset_vocabulary`: the vocabulary a dataset's frame ids index into, read from the
  ``names`` of its ``observation.gripper.*`` features (where LeRobot keeps them through all its
  tools); types, descriptors and descriptions of names outside the taxonomy come from the dataset's
  ``meta/miga.json``. A dataset whose features carry gripper ids but no vocabulary is refused.
* :func:`resolve_vocabulary`: the checkpoint (model) vocabulary of a config: the package taxonomy,
  the dataset's extra names, then ``adapt_instances``.
* :func:`check_ids_in_range`, :func:`check_dataset_ids`: the one range check of gripper ids.
* :func:`fixed_gripper_ids`: the ``fixed_gripper`` fallback (a robot whose batches carry no ids).
* :func:`adapt_instance_specs`, :func:`adaptation_sources`: which prompt rows an adapted instance
  starts from.

No function here ever assumes an order: a vocabulary is always declared by its source (a
dataset's features, a checkpoint's config, an environment's ``gripper_vocabulary``).
"""

from __future__ import annotations

import logging
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import torch

from miga_taxonomy import (
    DESCRIPTOR_FIELDS,
    GRIPPER_KEYS,
    GRIPPER_LEVELS,
    TaxonomyError,
    VocabularyLayoutError,
    default_taxonomy,
    feature_vocabulary,
)

if TYPE_CHECKING:
    from .configuration_gvla import GVLAConfig

logger = logging.getLogger(__name__)

#: where a live batch declares its vocabulary: ``transition[TransitionKey.INFO][DECLARED_VOCABULARY_KEY]``
#: (LeRobot's batch <-> transition converters carry ``info`` from the env pipeline to the policy's)
DECLARED_VOCABULARY_KEY = "gripper_vocabulary"

#: prefix of a gripper type's description in ``GVLAConfig.gripper_descriptions``
TYPE_DESCRIPTION_PREFIX = "type:"

REPAIR_HINT = "repair it with `miga-repair --repo_id=<repo_id> --root=<dataset folder>`"


class GripperVocabularyError(TaxonomyError):
    """A gripper name, index or vocabulary that does not fit (the message lists what is valid)."""


@dataclass
class DatasetGripperInfo:
    """What a dataset declares about its grippers."""

    label: str  # "dataset 'user/repo' at /path", for messages
    vocabulary: dict[str, list[str]]  # level -> names, in index order (from the features)
    instance_types: dict[str, str] = field(default_factory=dict)
    descriptors: dict[str, list[float]] = field(default_factory=dict)
    descriptions: dict[str, str] = field(default_factory=dict)  # instance names and "type:<name>"


def dataset_label(dataset_meta: Any) -> str:
    """``dataset 'repo_id' at root`` for error messages."""
    repo_id = getattr(dataset_meta, "repo_id", None)
    root = getattr(dataset_meta, "root", None)
    return f"dataset {repo_id!r}" + (f" at {root}" if root is not None else "")


def check_vocabulary_layout(vocab: Any, what: str) -> dict[str, list[str]]:
    """``vocab`` as level -> list of names; an error naming ``what`` when it is not one."""
    if not isinstance(vocab, Mapping) or set(vocab) != set(GRIPPER_LEVELS):
        got = sorted(vocab) if isinstance(vocab, Mapping) else type(vocab).__name__
        raise GripperVocabularyError(
            f"{what}: a gripper vocabulary needs exactly the levels {list(GRIPPER_LEVELS)}, got {got}"
        )
    out = {}
    for level in GRIPPER_LEVELS:
        names = vocab[level]
        if not isinstance(names, list | tuple) or not all(isinstance(n, str) for n in names):
            raise GripperVocabularyError(
                f"{what}: the {level} vocabulary must be a list of names, got {names!r}"
            )
        out[level] = list(names)
    return out


def read_dataset_vocabulary(dataset_meta: Any) -> DatasetGripperInfo | None:
    """The gripper vocabulary a dataset's frame ids index into, or None when it has no gripper ids.

    Read from the dataset's features (``feature_vocabulary``); never guessed. Names outside the
    package taxonomy take their type, descriptor and description from the dataset's
    ``meta/miga.json``; a name found in neither is an error naming it.
    """
    label = dataset_label(dataset_meta)
    features = getattr(dataset_meta, "features", None) or {}
    try:
        vocab = feature_vocabulary(features)
    except VocabularyLayoutError as err:
        raise GripperVocabularyError(
            f"{label}: its frames carry gripper ids but no readable vocabulary: {err}. GVLA never guesses "
            f"what the ids mean; {REPAIR_HINT}"
        ) from None
    if vocab is None:
        return None
    info = DatasetGripperInfo(label=label, vocabulary=vocab)
    taxonomy = default_taxonomy()
    known = {
        "platform": set(taxonomy.platform_names),
        "type": set(taxonomy.type_names),
        "instance": set(taxonomy.instance_names),
    }
    outside = {level: [n for n in vocab[level] if n not in known[level]] for level in GRIPPER_LEVELS}
    if not any(outside.values()):
        return info
    miga = _read_miga_extras(dataset_meta, label, outside)
    for level, names in outside.items():
        table = {"platform": miga.platforms, "type": miga.gripper_types, "instance": miga.gripper_instances}[
            level
        ]
        missing = [n for n in names if n not in table]
        if missing:
            raise GripperVocabularyError(
                f"{label}: {level} name(s) {missing} are neither in the gripper taxonomy nor described in the "
                "dataset's meta/miga.json; add them to a taxonomy file (MIGA_TAXONOMY_PATH) or "
                f"{REPAIR_HINT}"
            )
    for name in outside["instance"]:
        entry = miga.gripper_instances[name]
        if not entry.get("type"):
            raise GripperVocabularyError(
                f"{label}: gripper instance {name!r} is not in the taxonomy and meta/miga.json gives no type "
                "for it; add it to a taxonomy file (MIGA_TAXONOMY_PATH) or give it a 'type' in miga.json"
            )
        info.instance_types[name] = str(entry["type"])
        vec = entry.get("descriptor")
        if vec is None and all(f in entry for f in DESCRIPTOR_FIELDS):
            vec = [entry[f] for f in DESCRIPTOR_FIELDS]
        if vec is not None:
            info.descriptors[name] = [float(v) for v in vec]
        if entry.get("description"):
            info.descriptions[name] = str(entry["description"])
    for name in outside["type"]:
        entry = miga.gripper_types[name]
        if isinstance(entry, Mapping) and entry.get("description"):
            info.descriptions[TYPE_DESCRIPTION_PREFIX + name] = str(entry["description"])
    return info


def _read_miga_extras(dataset_meta: Any, label: str, outside: dict[str, list[str]]):
    from lerobot_gvla.miga.metadata import read_miga_info
    from lerobot_gvla.miga.schema import MigaFormatError

    root = getattr(dataset_meta, "root", None)
    names = [n for level in GRIPPER_LEVELS for n in outside[level]]
    if root is None:
        raise GripperVocabularyError(
            f"{label}: names {names} are not in the taxonomy and the dataset has no root"
        )
    try:
        return read_miga_info(Path(root))
    except MigaFormatError as err:
        raise GripperVocabularyError(
            f"{label}: names {names} are not in the gripper taxonomy and meta/miga.json cannot describe them "
            f"({err}); add them to a taxonomy file (MIGA_TAXONOMY_PATH) or {REPAIR_HINT}"
        ) from None


def check_dataset_ids(dataset_meta: Any, vocab: dict[str, list[str]]) -> None:
    """Refuse a dataset whose recorded gripper ids (its stats' min / max) fall outside its vocabulary."""
    stats = getattr(dataset_meta, "stats", None) or {}
    for level in GRIPPER_LEVELS:
        entry = stats.get(GRIPPER_KEYS[level])
        if not isinstance(entry, Mapping) or "min" not in entry or "max" not in entry:
            continue
        low = float(torch.as_tensor(entry["min"]).min())
        high = float(torch.as_tensor(entry["max"]).max())
        if low < 0 or high >= len(vocab[level]):
            raise GripperVocabularyError(
                f"{dataset_label(dataset_meta)}: feature {GRIPPER_KEYS[level]!r} holds ids in [{low:g}, {high:g}] "
                f"but its vocabulary has {len(vocab[level])} {level}s ({', '.join(vocab[level])}); "
                f"{REPAIR_HINT}"
            )


def check_ids_in_range(key: str, idx: torch.Tensor, names: Sequence[str], origin: str) -> None:
    """Every index of ``idx`` must point into ``names`` (the vocabulary of ``origin``)."""
    if idx.numel() == 0:
        return
    low, high = int(idx.min()), int(idx.max())
    if low < 0 or high >= len(names):
        raise GripperVocabularyError(
            f"{key} holds index {idx.tolist()} outside the {origin} vocabulary "
            f"({len(names)} names: {', '.join(names)})"
        )


def check_known(source: Mapping[str, Sequence[str]], target: Mapping[str, Sequence[str]], what: str) -> None:
    """Every name of ``source`` must be in ``target``; else a clear error listing the known names."""
    for level in GRIPPER_LEVELS:
        unknown = [n for n in source.get(level, []) if n not in target[level]]
        if unknown:
            hint = (
                " To adapt a trained checkpoint to a new gripper instance of a known type, start a run "
                "with --policy.type=gvla --policy.init_from=<checkpoint> --policy.adapt_instances=[name]."
                if level == "instance"
                else ""
            )
            raise GripperVocabularyError(
                f"{what} uses {level} name(s) {unknown} that the checkpoint does not know; known "
                f"{level}s: {', '.join(target[level])}.{hint}"
            )


def check_fixed_gripper_keys(fixed: Any) -> None:
    """A ``fixed_gripper`` spec names exactly one platform, type and instance."""
    if not isinstance(fixed, Mapping) or set(fixed) != set(GRIPPER_LEVELS):
        got = sorted(fixed) if isinstance(fixed, Mapping) else repr(fixed)
        raise GripperVocabularyError(
            f"fixed_gripper needs exactly the keys {list(GRIPPER_LEVELS)}, got {got}"
        )


def fixed_gripper_ids(fixed: Mapping[str, str], vocab: Mapping[str, Sequence[str]]) -> dict[str, int]:
    """The checkpoint indices of a ``fixed_gripper`` spec ({"platform", "type", "instance"} names)."""
    check_fixed_gripper_keys(fixed)
    out = {}
    for level in GRIPPER_LEVELS:
        name = fixed[level]
        if name not in vocab[level]:
            raise GripperVocabularyError(
                f"fixed_gripper {level} {name!r} is not in the checkpoint vocabulary; known {level}s: "
                f"{', '.join(vocab[level])}"
            )
        out[level] = list(vocab[level]).index(name)
    return out


def adapt_instance_specs(entries: Sequence[str]) -> list[tuple[str, str | None]]:
    """``adapt_instances`` entries (``"name"`` or ``"name:type"``) as (name, explicit type or None)."""
    out = []
    for entry in entries:
        name, _, type_name = str(entry).partition(":")
        if not name.strip():
            raise GripperVocabularyError(f"adapt_instances: empty gripper name in {entry!r}")
        out.append((name.strip(), type_name.strip() or None))
    return out


def resolve_vocabulary(config: GVLAConfig, dataset_meta: Any | None = None) -> None:
    """Fill ``config``'s model vocabulary and the vocabulary of the dataset it trains on.

    A fresh config takes the package taxonomy, extended with any names the dataset adds; then the
    ``adapt_instances`` are added (or, when already known, checked against their type). Every
    dataset name must be known to the result; a dataset with gripper ids and no vocabulary is an
    error before anything is built.
    """
    reads_ids = config.uses_gripper_identity or config.gripper_tokenizer == "language"
    info = read_dataset_vocabulary(dataset_meta) if dataset_meta is not None and reads_ids else None
    if info is not None:
        check_dataset_ids(dataset_meta, info.vocabulary)
        config.dataset_gripper_vocabulary = info.vocabulary
    if config.gripper_vocabulary is None:
        _taxonomy_vocabulary(config, info)
    _apply_adapt_instances(config, info)
    _check_model_vocabulary(config)
    if config.dataset_gripper_vocabulary is not None:
        check_vocabulary_layout(config.dataset_gripper_vocabulary, "dataset_gripper_vocabulary")
        check_known(
            config.dataset_gripper_vocabulary,
            config.gripper_vocabulary,
            info.label if info else "the dataset",
        )
    if config.fixed_gripper is not None:
        fixed_gripper_ids(config.fixed_gripper, config.gripper_vocabulary)


def _taxonomy_vocabulary(config: GVLAConfig, info: DatasetGripperInfo | None) -> None:
    taxonomy = default_taxonomy()
    vocab = taxonomy.vocabulary()
    types = {n: taxonomy.type_of(n) for n in vocab["instance"]}
    descriptors = {n: list(taxonomy.instance(n).descriptor()) for n in vocab["instance"]}
    descriptions = {n: taxonomy.instance(n).description for n in vocab["instance"]}
    descriptions.update(
        {TYPE_DESCRIPTION_PREFIX + n: t.description for n, t in taxonomy.gripper_types.items()}
    )
    if info is not None:
        for level in GRIPPER_LEVELS:
            vocab[level] += [n for n in info.vocabulary[level] if n not in vocab[level]]
        for name in info.vocabulary["instance"]:
            if name not in types:
                types[name] = info.instance_types[name]
                if types[name] not in vocab["type"]:
                    vocab["type"].append(types[name])
            if name not in descriptors and name in info.descriptors:
                descriptors[name] = list(info.descriptors[name])
        for name, text in info.descriptions.items():
            descriptions.setdefault(name, text)
    config.gripper_vocabulary = vocab
    config.gripper_instance_types = types
    config.gripper_descriptors = descriptors
    config.gripper_descriptions = descriptions


def _apply_adapt_instances(config: GVLAConfig, info: DatasetGripperInfo | None) -> None:
    vocab = config.gripper_vocabulary
    config.gripper_instance_types = config.gripper_instance_types or {}
    config.gripper_descriptors = config.gripper_descriptors or {}
    config.gripper_descriptions = config.gripper_descriptions or {}
    taxonomy = default_taxonomy()
    for name, type_name in adapt_instance_specs(config.adapt_instances):
        if name in vocab["instance"]:
            known_type = config.gripper_instance_types.get(name)
            if type_name is not None and type_name != known_type:
                raise GripperVocabularyError(
                    f"adapt_instances: {name!r} is already in the vocabulary with type {known_type!r}, not "
                    f"{type_name!r}; write it as {name!r} or '{name}:{known_type}'"
                )
            continue
        if type_name is None and info is not None:
            type_name = info.instance_types.get(name)
        if type_name is None and name in taxonomy.gripper_instances:
            type_name = taxonomy.type_of(name)
        if type_name is None:
            raise GripperVocabularyError(
                f"adapt_instances: the type of new gripper instance {name!r} is unknown; write it as "
                f"'{name}:<type>' with one of the known types: {', '.join(vocab['type'])}"
            )
        if type_name not in vocab["type"]:
            raise GripperVocabularyError(
                f"adapt_instances: {name!r} has type {type_name!r}, which the checkpoint does not know; "
                f"adaptation supports known types only: {', '.join(vocab['type'])}"
            )
        vocab["instance"].append(name)
        config.gripper_instance_types[name] = type_name
        descriptor = info.descriptors.get(name) if info is not None else None
        if info is not None and name in info.descriptions:
            config.gripper_descriptions.setdefault(name, info.descriptions[name])
        if name in taxonomy.gripper_instances:
            config.gripper_descriptions.setdefault(name, taxonomy.instance(name).description)
            if descriptor is None:
                descriptor = list(taxonomy.instance(name).descriptor())
        if descriptor is not None:
            config.gripper_descriptors[name] = list(descriptor)


def _check_model_vocabulary(config: GVLAConfig) -> None:
    vocab = check_vocabulary_layout(config.gripper_vocabulary, "gripper_vocabulary")
    for name in vocab["instance"]:
        t = (config.gripper_instance_types or {}).get(name)
        if t not in vocab["type"]:
            raise GripperVocabularyError(
                f"gripper instance {name!r} has type {t!r}, not one of {', '.join(vocab['type'])}"
            )
    if config.gripper_tokenizer in ("mlp", "vqvae"):
        missing = [n for n in vocab["instance"] if n not in (config.gripper_descriptors or {})]
        if missing:
            raise GripperVocabularyError(
                f"gripper_tokenizer={config.gripper_tokenizer!r} needs a numeric descriptor "
                f"({', '.join(DESCRIPTOR_FIELDS)}) for every instance; missing: {missing}"
            )


def adaptation_sources(config: GVLAConfig, known_instances: int | None = None) -> dict[int, list[int]]:
    """For each adapted instance's row, the rows its instance prompt starts from (their mean).

    The sources are the other instances of the same type that are not adapted themselves (and,
    with ``known_instances``, were in the source checkpoint: rows below that count). This holds
    whether or not the adapted instance was already in the vocabulary. An adapted instance whose
    type has no such instance starts from every non-adapted known instance (with a warning).
    """
    names = config.gripper_vocabulary["instance"]
    types = config.gripper_instance_types
    adapted = {name for name, _ in adapt_instance_specs(config.adapt_instances)}
    limit = len(names) if known_instances is None else known_instances
    candidates = [j for j in range(min(limit, len(names))) if names[j] not in adapted]
    out = {}
    for name in adapted:
        i = names.index(name)
        same = [j for j in candidates if types[names[j]] == types[name]]
        if not same:
            logger.warning(
                "GVLA: adapted gripper %r has no other instance of type %r in the checkpoint; its prompt "
                "starts from the mean of all known instances",
                name,
                types[name],
            )
            same = list(candidates)
        if not same:
            raise GripperVocabularyError(
                f"adapt_instances: no known gripper instance to initialise {name!r} from"
            )
        out[i] = same
    return out


def check_checkpoint_fits(config: GVLAConfig, dataset_meta: Any | None) -> None:
    """Before building anything: a checkpoint reused as is must fit the dataset it meets."""
    new = [
        name
        for name, _ in adapt_instance_specs(config.adapt_instances)
        if name not in config.gripper_vocabulary["instance"]
    ]
    if new:
        raise GripperVocabularyError(
            f"adapt_instances {new} are not in this checkpoint; adding a gripper changes the network and its "
            "processors, so start a new run: --policy.type=gvla --policy.init_from=<checkpoint> "
            f"--policy.adapt_instances={new}"
        )
    if dataset_meta is None or config.gripper_vocabulary is None:
        return
    if not (config.uses_gripper_identity or config.gripper_tokenizer == "language"):
        return
    info = read_dataset_vocabulary(dataset_meta)
    theirs = info.vocabulary if info is not None else None
    ours = config.dataset_gripper_vocabulary
    if theirs is not None and theirs != ours:
        raise GripperVocabularyError(
            f"{dataset_label(dataset_meta)}: its gripper vocabulary (the names of its observation.gripper.* "
            f"features) differs from the one the checkpoint's processor maps from ({theirs} vs {ours}); to "
            "fine-tune on it, start a new run with --policy.type=gvla --policy.init_from=<checkpoint>, which "
            "rebuilds the processors"
        )
    if theirs is not None:
        check_dataset_ids(dataset_meta, theirs)
        check_known(theirs, config.gripper_vocabulary, dataset_label(dataset_meta))
