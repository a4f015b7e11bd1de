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
  starts from (the trained rows of its type).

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
    from miga_dataset.metadata import read_miga_info
    from miga_dataset.schema import MigaFormatError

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


def check_known(
    source: Mapping[str, Sequence[str]],
    target: Mapping[str, Sequence[str]],
    what: str,
    origin: str = "the checkpoint's vocabulary",
) -> None:
    """Every name of ``source`` must be in ``target`` (``origin``); else an error listing the known names."""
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
                f"{what} uses {level} name(s) {unknown} that are not in {origin}; known "
                f"{level}s: {', '.join(target[level])}.{hint}"
            )


def check_fixed_gripper_keys(fixed: Any) -> None:
    """A ``fixed_gripper`` spec names exactly one platform, type and instance."""
    if not isinstance(fixed, Mapping) or set(fixed) != set(GRIPPER_LEVELS):
        got = sorted(fixed) if isinstance(fixed, Mapping) else repr(fixed)
        raise GripperVocabularyError(
            f"fixed_gripper needs exactly the keys {list(GRIPPER_LEVELS)}, got {got}"
        )


def vocabulary_origin(config: GVLAConfig) -> str:
    """Whose gripper vocabulary ``config`` holds, for messages: a checkpoint's or a fresh run's."""
    if config.init_from:
        return f"the vocabulary of checkpoint {config.init_from}"
    if config.pretrained_path:
        return f"the vocabulary of checkpoint {config.pretrained_path}"
    return "this run's gripper vocabulary (the gripper taxonomy, MIGA_TAXONOMY_PATH files included, and the dataset's names)"


def check_fixed_gripper_type(fixed: Mapping[str, str], instance_types: Mapping[str, str] | None) -> None:
    """A ``fixed_gripper`` whose type contradicts its instance's type is an error naming both."""
    known = (instance_types or {}).get(fixed["instance"])
    if known is not None and known != fixed["type"]:
        raise GripperVocabularyError(
            f"fixed_gripper: instance {fixed['instance']!r} is a {known!r} gripper, not {fixed['type']!r}; "
            f"write type: {known} (or name an instance of type {fixed['type']!r})"
        )


def fixed_gripper_ids(
    fixed: Mapping[str, str],
    vocab: Mapping[str, Sequence[str]],
    instance_types: Mapping[str, str] | None = None,
    origin: str = "the checkpoint's vocabulary",
) -> dict[str, int]:
    """The indices in ``vocab`` of a ``fixed_gripper`` spec ({"platform", "type", "instance"} names).

    Every name must be in ``vocab`` (whose vocabulary it is: ``origin``) and, with
    ``instance_types``, the type must be the instance's.
    """
    check_fixed_gripper_keys(fixed)
    out = {}
    for level in GRIPPER_LEVELS:
        name = fixed[level]
        if name not in vocab[level]:
            raise GripperVocabularyError(
                f"fixed_gripper {level} {name!r} is not in {origin}; known {level}s: {', '.join(vocab[level])}"
            )
        out[level] = list(vocab[level]).index(name)
    check_fixed_gripper_type(fixed, instance_types)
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
            vocabulary_origin(config),
        )
    if config.fixed_gripper is not None:
        fixed_gripper_ids(
            config.fixed_gripper,
            config.gripper_vocabulary,
            config.gripper_instance_types,
            vocabulary_origin(config),
        )
    if dataset_meta is not None and reads_ids:
        if info is not None:
            check_dataset_consistency(dataset_meta, info, config.gripper_instance_types)
            seen = [dict(zip(GRIPPER_LEVELS, t, strict=True)) for t in dataset_grippers(dataset_meta, info)]
            _fixed_gripper_from_dataset(config, seen)
        elif config.fixed_gripper is not None:
            seen = [{level: config.fixed_gripper[level] for level in GRIPPER_LEVELS}]
        else:
            raise GripperVocabularyError(
                f"{dataset_label(dataset_meta)} has no observation.gripper.* features, and gripper_tokenizer="
                f"{config.gripper_tokenizer!r} reads the gripper of every frame; set the gripper of its robot with "
                "--policy.fixed_gripper='{platform: ..., type: ..., instance: ...}', or train the plain backbone "
                "with --policy.gripper_tokenizer=none"
            )
        config.trained_grippers = merge_grippers(config.trained_grippers, seen)
    if dataset_meta is not None:
        _record_hide_gripper(config, dataset_meta)


def _record_hide_gripper(config: GVLAConfig, dataset_meta: Any) -> None:
    """``trained_hide_gripper`` from the training dataset's ``meta/miga.json`` (blind-gripper data).

    A checkpoint trained on blind data and one trained on sighted data see different images and
    state dims; evaluation refuses the other mode, so the run records which it trained on.
    """
    import json

    root = getattr(dataset_meta, "root", None)
    path = Path(root) / MIGA_JSON if root is not None else None
    if path is None or not path.is_file():
        return
    try:
        hidden = bool(json.loads(path.read_text()).get("hide_gripper", False))
    except (OSError, ValueError, AttributeError):
        return  # an unreadable miga.json is reported by check_dataset_consistency
    if config.trained_hide_gripper is not None and config.trained_hide_gripper != hidden:
        raise GripperVocabularyError(
            f"{dataset_label(dataset_meta)} was recorded with hide_gripper={str(hidden).lower()} but this "
            f"checkpoint was trained with hide_gripper={str(config.trained_hide_gripper).lower()}: blind-gripper "
            "and sighted data see different images and state; train on data of one mode"
        )
    config.trained_hide_gripper = hidden


def _fixed_gripper_from_dataset(config: GVLAConfig, seen: list[dict[str, str]]) -> None:
    """A single-gripper training dataset is the gripper a robot without gripper keys runs as.

    Only when the user set no ``fixed_gripper`` (or it came from an earlier dataset, e.g. the
    checkpoint this run fine-tunes): with one (platform, type, instance) in the data it becomes
    ``fixed_gripper``; with several, a dataset-given one is cleared.
    """
    if config.fixed_gripper is not None and not config.fixed_gripper_from_dataset:
        return
    if len(seen) == 1:
        config.fixed_gripper = dict(seen[0])
        config.fixed_gripper_from_dataset = True
    elif config.fixed_gripper_from_dataset:
        config.fixed_gripper, config.fixed_gripper_from_dataset = None, False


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


def adaptation_sources(
    config: GVLAConfig,
    known_instances: int | None = None,
    trained_grippers: Sequence[Mapping[str, str]] | None = None,
    source: str | None = None,
) -> dict[int, list[int]]:
    """For each adapted instance's row, the rows its instance prompt starts from (their mean).

    A row is a candidate when its instance is not adapted itself and (with ``known_instances``) was
    in the source checkpoint: rows below that count. With the source's ``trained_grippers`` (the
    grippers its training data held) the sources are exactly the candidates of the adapted
    instance's type that were trained: a vocabulary is the whole taxonomy by default, and the rows
    of the instances that never saw data are still their random initialisation, so averaging them
    in would start the new gripper from noise. When no trained row of its type exists, every
    trained candidate (any type) is used, with a warning; when none is trained at all, the
    adaptation is refused. With ``trained_grippers=None`` (a checkpoint saved before they were
    recorded) which rows saw data is unknown: every candidate of the type is used, with a warning.
    The choice is logged per adapted instance. ``source`` names the checkpoint in the messages.
    """
    names = config.gripper_vocabulary["instance"]
    types = config.gripper_instance_types
    adapted = list(dict.fromkeys(name for name, _ in adapt_instance_specs(config.adapt_instances)))
    limit = len(names) if known_instances is None else known_instances
    candidates = [j for j in range(min(limit, len(names))) if names[j] not in adapted]
    where = f"checkpoint {source}" if source else "this run's vocabulary"
    trained = None if trained_grippers is None else {str(g.get("instance")) for g in trained_grippers}
    out = {}
    for name in adapted:
        gtype = types[name]
        same_type = [j for j in candidates if types[names[j]] == gtype]
        if trained is None:
            rows = _unrecorded_sources(name, gtype, same_type, candidates, names, source)
        else:
            rows = _trained_sources(name, gtype, same_type, candidates, names, trained, adapted, where)
        out[names.index(name)] = rows
    return out


def _trained_sources(
    name: str,
    gtype: str,
    same_type: list[int],
    candidates: list[int],
    names: Sequence[str],
    trained: set[str],
    adapted: list[str],
    where: str,
) -> list[int]:
    """The trained rows an adapted instance starts from (see :func:`adaptation_sources`)."""
    rows = [j for j in same_type if names[j] in trained]
    untrained = [names[j] for j in same_type if names[j] not in trained]
    if rows:
        logger.info(
            "GVLA: adapted gripper instance %r (%s) starts from the mean of the trained %s instance rows %s "
            "of %s; untrained rows left out: %s",
            name,
            gtype,
            gtype,
            [names[j] for j in rows],
            where,
            untrained or "none",
        )
        return rows
    rows = [j for j in candidates if names[j] in trained]
    if not rows:
        known = sorted(n for n in trained if n in names)
        # every trained instance is itself adapted here (else a candidate would have been found)
        also = f"; {', '.join(n for n in known if n in adapted)} adapted in this run too" if known else ""
        raise GripperVocabularyError(
            f"adapt_instances: no trained gripper instance to initialise {name!r} ({gtype}) from: {where} "
            f"trained on the instances {known or 'none'} (its trained_grippers{also}), and the "
            f"rows of its other instances ({', '.join(names[j] for j in candidates) or 'none'}) never saw "
            "data; start from a checkpoint trained on at least one other gripper instance"
        )
    logger.warning(
        "GVLA: adapted gripper instance %r: %s trained no other %r instance (its %s rows %s are untrained); "
        "its prompt starts from the mean of every trained instance row, of any type: %s",
        name,
        where,
        gtype,
        gtype,
        untrained or "none",
        [names[j] for j in rows],
    )
    return rows


def _unrecorded_sources(
    name: str,
    gtype: str,
    same_type: list[int],
    candidates: list[int],
    names: Sequence[str],
    source: str | None,
) -> list[int]:
    """The rows of an adapted instance when which rows were trained is not known."""
    rows = same_type or list(candidates)
    if not rows:
        raise GripperVocabularyError(
            f"adapt_instances: no known gripper instance to initialise {name!r} from"
        )
    why = (
        f"checkpoint {source} records no trained_grippers (saved before they were recorded), so which of "
        "its rows saw data is unknown"
        if source
        else "this run has no --policy.init_from, so no row was trained"
    )
    which = f"its {gtype} instance rows" if same_type else f"every instance row (it has no other {gtype})"
    logger.warning(
        "GVLA: %s: adapted gripper instance %r (%s) starts from the mean of %s %s, trained or not",
        why,
        name,
        gtype,
        which,
        [names[j] for j in rows],
    )
    return rows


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


# --------------------------------------------------------------------------------------------------
# A dataset's own records must agree with each other before it is trained on
# --------------------------------------------------------------------------------------------------
MIGA_JSON = "meta/miga.json"


def check_dataset_consistency(
    dataset_meta: Any, info: DatasetGripperInfo, instance_types: Mapping[str, str] | None
) -> None:
    """Refuse a dataset whose records contradict each other on what its gripper ids mean.

    The features' names are the vocabulary of record. When ``meta/miga.json`` exists (a LeRobot
    tool may have dropped it: then there is nothing to contradict), its cached vocabulary must equal
    the features' and the type it gives each taxonomy instance must be the taxonomy's. Each episode's
    ``miga/type`` (where the episodes table has it) and each frame's type id must be the type of its
    instance (``instance_types``: the policy's vocabulary).
    """
    label = info.label
    root = getattr(dataset_meta, "root", None)
    path = Path(root) / MIGA_JSON if root is not None else None
    if path is not None and path.is_file():
        _check_miga_json(path, info, label)
    types = dict(instance_types or {})
    _check_episode_types(dataset_meta, types, label)
    _check_frames_match_episodes(dataset_meta, info, label)
    for (_, gtype, instance), count in dataset_gripper_counts(dataset_meta, info).items():
        expected = types.get(instance)
        if expected is not None and gtype != expected:
            raise GripperVocabularyError(
                f"{label}: {count} frame(s) give gripper instance {instance!r} the type {gtype!r} "
                f"(observation.gripper.type), but {instance!r} is a {expected!r} gripper; the frames would be "
                f"routed into the {gtype!r} adapter pool. Fix the frames' type ids, or {REPAIR_HINT}"
            )


def _check_miga_json(path: Path, info: DatasetGripperInfo, label: str) -> None:
    import json

    try:
        raw = json.loads(path.read_text())
    except (OSError, ValueError) as err:
        raise GripperVocabularyError(f"{label}: {MIGA_JSON} cannot be read ({err}); {REPAIR_HINT}") from None
    if not isinstance(raw, Mapping):
        raise GripperVocabularyError(f"{label}: {MIGA_JSON} is not a JSON object; {REPAIR_HINT}")
    cached = raw.get("vocabulary")
    if isinstance(cached, Mapping):
        cached = {level: cached.get(level) for level in GRIPPER_LEVELS}
        if cached != info.vocabulary:
            diff = [lv for lv in GRIPPER_LEVELS if cached[lv] != info.vocabulary[lv]]
            level = diff[0]
            raise GripperVocabularyError(
                f"{label}: the gripper vocabulary cached in {MIGA_JSON} differs from the one its features' names "
                f"hold (the vocabulary of record): {level}s {cached[level]} vs {info.vocabulary[level]}; the "
                f"cache is stale, {REPAIR_HINT}"
            )
    taxonomy = default_taxonomy()
    entries = raw.get("gripper_instances")
    for name, entry in entries.items() if isinstance(entries, Mapping) else []:
        gtype = entry.get("type") if isinstance(entry, Mapping) else None
        if gtype and name in taxonomy.gripper_instances and taxonomy.type_of(name) != gtype:
            raise GripperVocabularyError(
                f"{label}: {MIGA_JSON} gives gripper instance {name!r} the type {gtype!r}, but the gripper "
                f"taxonomy says {taxonomy.type_of(name)!r}; {REPAIR_HINT}"
            )


def _check_episode_types(dataset_meta: Any, types: Mapping[str, str], label: str) -> None:
    from miga_taxonomy import EPISODE_COLUMNS

    episodes = getattr(dataset_meta, "episodes", None)
    inst_col, type_col = EPISODE_COLUMNS["instance"], EPISODE_COLUMNS["type"]
    if episodes is None or not {inst_col, type_col} <= set(getattr(episodes, "column_names", None) or []):
        return
    data = episodes.select_columns(["episode_index", inst_col, type_col]).to_dict()
    for ep, instance, gtype in zip(data["episode_index"], data[inst_col], data[type_col], strict=True):
        expected = types.get(instance)
        if instance and gtype and expected is not None and gtype != expected:
            raise GripperVocabularyError(
                f"{label}: episode {ep} of meta/episodes says gripper instance {instance!r} is of type {gtype!r}, "
                f"but it is a {expected!r} gripper; {REPAIR_HINT}"
            )


def dataset_gripper_counts(dataset_meta: Any, info: DatasetGripperInfo) -> dict[tuple[str, str, str], int]:
    """(platform, type, instance) names of a dataset's frames -> number of frames.

    Read from the id columns of its data files (the frames themselves, not a summary); ids outside
    the vocabulary are refused by :func:`check_dataset_ids` first.
    """
    root = getattr(dataset_meta, "root", None)
    files = sorted((Path(root) / "data").rglob("*.parquet")) if root is not None else []
    if not files:
        return {}
    signature = tuple((str(f), f.stat().st_size, f.stat().st_mtime_ns) for f in files)
    rows = _id_rows(signature)
    vocab = info.vocabulary
    out: dict[tuple[str, str, str], int] = {}
    for (p, t, i), count in rows.items():
        if (
            max(p, t, i) < 0
            or p >= len(vocab["platform"])
            or t >= len(vocab["type"])
            or i >= len(vocab["instance"])
        ):
            raise GripperVocabularyError(
                f"{info.label}: frames hold gripper ids (platform {p}, type {t}, instance {i}) outside the "
                f"vocabulary of its features; {REPAIR_HINT}"
            )
        key = (vocab["platform"][p], vocab["type"][t], vocab["instance"][i])
        out[key] = out.get(key, 0) + count
    return out


def dataset_grippers(dataset_meta: Any, info: DatasetGripperInfo) -> list[tuple[str, str, str]]:
    """The sorted (platform, type, instance) names a dataset's frames carry."""
    return sorted(dataset_gripper_counts(dataset_meta, info))


_ID_ROWS_CACHE: dict[tuple, dict[tuple[int, int, int], int]] = {}


def _id_rows(signature: tuple) -> dict[tuple[int, int, int], int]:
    out: dict[tuple[int, int, int], int] = {}
    for (_, p, t, i), n in _episode_id_rows(signature).items():
        out[(p, t, i)] = out.get((p, t, i), 0) + n
    return out


def _episode_id_rows(signature: tuple) -> dict[tuple[int, int, int, int], int]:
    """(episode, platform id, type id, instance id) -> number of frames, read from the data files."""
    if signature not in _ID_ROWS_CACHE:
        import numpy as np
        import pyarrow.parquet as pq

        columns = ["episode_index"] + [GRIPPER_KEYS[level] for level in GRIPPER_LEVELS]
        parts = []
        for path, _, _ in signature:
            table = pq.read_table(path, columns=columns)
            parts.append(np.stack([_int_column(table.column(c)) for c in columns], axis=1))
        ids = np.concatenate(parts) if parts else np.zeros((0, 4), dtype=np.int64)
        unique, counts = np.unique(ids, axis=0, return_counts=True)
        _ID_ROWS_CACHE.clear()  # one dataset at a time
        _ID_ROWS_CACHE[signature] = {
            tuple(int(v) for v in row): int(n) for row, n in zip(unique, counts, strict=True)
        }
    return _ID_ROWS_CACHE[signature]


def _check_frames_match_episodes(dataset_meta: Any, info: DatasetGripperInfo, label: str) -> None:
    """Each episode's frames carry the gripper its ``meta/episodes`` row names.

    The frames' id columns are what the model is conditioned on; the episodes table is what
    miga-validate, miga-info and the per-gripper reports read. Where they disagree the run would
    train on one gripper's prompts while every report names another (the gripper accuracy then
    reads 0 with no word).
    """
    from miga_taxonomy import EPISODE_COLUMNS

    episodes = getattr(dataset_meta, "episodes", None)
    names = getattr(episodes, "column_names", None) or []
    levels = [lv for lv in GRIPPER_LEVELS if EPISODE_COLUMNS[lv] in names]
    root = getattr(dataset_meta, "root", None)
    files = sorted((Path(root) / "data").rglob("*.parquet")) if root is not None else []
    if not levels or not files:
        return
    data = episodes.select_columns(["episode_index", *(EPISODE_COLUMNS[lv] for lv in levels)]).to_dict()
    said = {
        int(ep): {lv: data[EPISODE_COLUMNS[lv]][row] for lv in levels}
        for row, ep in enumerate(data["episode_index"])
    }
    signature = tuple((str(f), f.stat().st_size, f.stat().st_mtime_ns) for f in files)
    vocab = info.vocabulary
    for (ep, *ids), count in _episode_id_rows(signature).items():
        row = said.get(ep)
        if row is None:
            continue
        for level, index in zip(GRIPPER_LEVELS, ids, strict=True):
            expected = row.get(level)
            got = vocab[level][index] if 0 <= index < len(vocab[level]) else None
            if expected and got is not None and got != expected:
                raise GripperVocabularyError(
                    f"{label}: {count} frame(s) of episode {ep} carry the gripper {level} {got!r} "
                    f"({GRIPPER_KEYS[level]}), but meta/episodes says episode {ep} used {expected!r} "
                    f"({EPISODE_COLUMNS[level]}); the frames' ids and the episodes table contradict each "
                    "other (miga-validate lists every such episode); correct whichever is wrong, the frames' "
                    "id columns or the episodes table's miga/* columns (miga-repair cannot tell which)"
                )


def _int_column(column: Any):
    import numpy as np
    import pyarrow as pa

    column = column.combine_chunks()
    while pa.types.is_list(column.type) or pa.types.is_fixed_size_list(column.type):
        column = column.flatten()
    return np.asarray(column.to_numpy(zero_copy_only=False), dtype=np.int64)


def merge_grippers(
    known: Sequence[Mapping[str, str]] | None, new: Sequence[Mapping[str, str]]
) -> list[dict[str, str]]:
    """The union of two lists of {"platform", "type", "instance"} names, sorted."""
    triples = {tuple(g[level] for level in GRIPPER_LEVELS) for g in [*(known or []), *new]}
    return [dict(zip(GRIPPER_LEVELS, t, strict=True)) for t in sorted(triples)]


# --------------------------------------------------------------------------------------------------
# A checkpoint's files must agree with each other
# --------------------------------------------------------------------------------------------------
GRIPPER_STEP_NAME = "gvla_gripper_processor"
#: weights whose first dimension counts one vocabulary level
LEVEL_TENSORS = (
    ("gripper_conditioner.platform_prompts", "platform"),
    ("gripper_conditioner.type_prompts", "type"),
    ("gripper_conditioner.instance_prompts", "instance"),
    ("gripper_head.weight", "type"),
    (".platform_adapters.down_weight", "platform"),
    (".gripper_adapters.down_weight", "type"),
)


def _vocabulary_difference(
    ours: Mapping[str, Sequence[str]], theirs: Mapping[str, Sequence[str]], names: tuple[str, str]
) -> str:
    for level in GRIPPER_LEVELS:
        a, b = list(ours.get(level) or []), list(theirs.get(level) or [])
        if a == b:
            continue
        only_a, only_b = [n for n in a if n not in b], [n for n in b if n not in a]
        parts = []
        if only_b:
            parts.append(f"{level}(s) {only_b} missing from {names[0]}")
        if only_a:
            parts.append(f"{level}(s) {only_a} missing from {names[1]}")
        if not parts:
            parts.append(f"the {level}s are in another order ({a} vs {b})")
        return "; ".join(parts)
    return "no difference"


def _check_train_config_vocabulary(vocab: dict[str, list[str]], cfg_file: Path, train_file: Path) -> None:
    """A training checkpoint's ``train_config.json`` keeps the vocabulary the run trained with.

    Two names swapped in both ``config.json`` and ``policy_preprocessor.json`` agree with each other,
    but would hand one gripper another's trained rows: the third copy, which LeRobot writes beside
    them, tells.
    """
    import json

    if not train_file.is_file():
        return  # a checkpoint saved outside lerobot-train (save_pretrained) has no third copy
    try:
        saved = ((json.loads(train_file.read_text()).get("policy") or {}).get("gripper_vocabulary")) or None
    except (OSError, ValueError) as err:
        raise GripperVocabularyError(f"{train_file} cannot be read ({err})") from None
    if saved is None:
        return
    saved = {lv: list(saved.get(lv) or []) for lv in GRIPPER_LEVELS}
    if saved != {lv: list(vocab.get(lv) or []) for lv in GRIPPER_LEVELS}:
        raise GripperVocabularyError(
            f"{cfg_file} (gripper_vocabulary) and {train_file} (policy.gripper_vocabulary, the order the "
            f"run trained with) disagree: {_vocabulary_difference(vocab, saved, ('config.json', train_file.name))}; "
            "config.json was edited: restore its gripper_vocabulary (and policy_preprocessor.json's "
            "model_vocabulary) from train_config.json"
        )


def check_checkpoint_files(config: GVLAConfig, folder: Path) -> None:
    """Cross-check a local checkpoint's ``config.json``, ``policy_preprocessor.json`` and weights.

    The config's ``gripper_vocabulary`` must be the saved processor's ``model_vocabulary`` (the
    indices the processor hands the model), name for name and in order, and every weight table
    indexed by a vocabulary level must have one row per name. A file edited on its own (a reordered
    or dropped entry) is an error naming the files and the entries.
    """
    vocab = config.gripper_vocabulary
    if vocab is None:
        return
    import json

    cfg_file = folder / "config.json"
    pre_file = folder / "policy_preprocessor.json"
    if pre_file.is_file():
        try:
            steps = json.loads(pre_file.read_text()).get("steps") or []
        except (OSError, ValueError) as err:
            raise GripperVocabularyError(f"{pre_file} cannot be read ({err})") from None
        for step in steps:
            if isinstance(step, Mapping) and step.get("registry_name") == GRIPPER_STEP_NAME:
                saved = (step.get("config") or {}).get("model_vocabulary")
                if saved is not None and {lv: list(saved.get(lv) or []) for lv in GRIPPER_LEVELS} != vocab:
                    raise GripperVocabularyError(
                        f"{cfg_file} (gripper_vocabulary) and {pre_file} ({GRIPPER_STEP_NAME} model_vocabulary) "
                        f"disagree: {_vocabulary_difference(vocab, saved, ('config.json', pre_file.name))}; one of them was edited, restore it "
                        "(the processor maps ids into the processor file's order, the weights follow the config's)"
                    )
    _check_train_config_vocabulary(vocab, cfg_file, folder / "train_config.json")
    weights = folder / "model.safetensors"
    if not weights.is_file():
        return
    from safetensors import safe_open

    with safe_open(str(weights), framework="pt") as f:
        for key in f.keys():  # noqa: SIM118  (safe_open handles have keys() only)
            level = next((lv for suffix, lv in LEVEL_TENSORS if key.endswith(suffix)), None)
            if level is None:
                continue
            rows = f.get_slice(key).get_shape()[0]
            if rows != len(vocab[level]):
                raise GripperVocabularyError(
                    f"{weights} holds {rows} {level} rows ({key}) but {cfg_file} lists {len(vocab[level])} "
                    f"{level}s in gripper_vocabulary ({', '.join(vocab[level])}); an entry was dropped or added "
                    "by hand: restore the checkpoint's config.json"
                )
