"""Typed access to a MiGA dataset's metadata: ``meta/miga.json`` and the per-episode columns.

``MigaInfo`` is the dataset-level record (format version, vocabularies, sub-step descriptions,
gripper descriptors); ``MigaEpisode`` one row of per-episode metadata; ``MigaMetadata`` ties both
to a dataset folder next to LeRobot's own ``LeRobotDatasetMetadata``::

    from miga_dataset import MigaMetadata
    meta = MigaMetadata("user/miga_flat", root="data/miga_flat")
    meta.vocabulary["instance"]                # the instance names frames index into
    meta.episodes[0].instance, meta.episodes[0].success
    LeRobotDataset(meta.repo_id, root=meta.root, episodes=meta.select(success=True, type="suction"))
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from miga_dataset.atomic import atomic_write_text
from miga_dataset.schema import (
    ACTION_LAYOUT,
    EPISODE_COLUMNS,
    FORMAT_VERSION,
    GRIPPER_KEYS,
    GRIPPER_LEVELS,
    MIGA_INFO_PATH,
    REPAIR_COMMAND,
    STATE_LAYOUT,
    SUBSTEP_KEY,
    MigaFormatError,
    check_format_version,
    check_vocabulary,
)
from miga_taxonomy import (
    DESCRIPTOR_FIELDS,
    Taxonomy,
    TaxonomyError,
    VocabularyLayoutError,
    default_taxonomy,
    feature_vocabulary,
    vocabulary_names,
)

__all__ = [
    "MigaEpisode",
    "MigaInfo",
    "MigaMetadata",
    "canonical_order",
    "dataset_vocabularies",
    "gripper_entries",
    "load_miga_json",
    "read_features",
    "read_miga_info",
    "write_miga_info",
]


def _package_version() -> str:
    try:
        from lerobot_gvla import __version__

        return __version__
    except Exception:  # pragma: no cover - only during odd installs
        return "unknown"


@dataclass
class MigaInfo:
    """The content of ``meta/miga.json``.

    ``vocabulary`` and ``substep_vocabulary`` are a cached copy: the vocabularies of record are
    the ``names`` of the ``observation.gripper.<level>`` and ``substep_index`` features in
    ``meta/info.json``, and :func:`read_miga_info` fills them from there.
    """

    format_version: str = FORMAT_VERSION
    #: names by level, in index order: frame column ``observation.gripper.<level>`` indexes into it
    vocabulary: dict[str, list[str]] = field(default_factory=lambda: {lvl: [] for lvl in GRIPPER_LEVELS})
    #: sub-step names in index order: frame column ``substep_index`` indexes into it
    substep_vocabulary: list[str] = field(default_factory=list)
    substep_descriptions: dict[str, str] = field(default_factory=dict)
    #: order of the numeric gripper descriptor
    descriptor_fields: list[str] = field(default_factory=lambda: list(DESCRIPTOR_FIELDS))
    #: every instance of the vocabulary: its taxonomy entry and numeric ``descriptor``
    gripper_instances: dict[str, dict[str, Any]] = field(default_factory=dict)
    gripper_types: dict[str, dict[str, Any]] = field(default_factory=dict)
    platforms: dict[str, dict[str, Any]] = field(default_factory=dict)
    cameras: list[str] = field(default_factory=list)
    depth_cameras: list[str] = field(default_factory=list)
    #: ``miga_eef8`` / ``miga_eef_delta7`` (the MiGA eef layouts), ``joint_pos`` (LeRobot's
    #: ``<joint>.pos`` layout; the names are those of the ``observation.state`` / ``action``
    #: features) or ``native`` (a tagged recording's own)
    state_layout: str = STATE_LAYOUT
    action_layout: str = ACTION_LAYOUT
    #: True when the observations were recorded in the simulator's blind-gripper mode (the gripper
    #: drawn by no camera, one wrist-camera pose, gripper-agnostic state dims): a policy trained on
    #: them is evaluated with ``--env.hide_gripper=true``
    hide_gripper: bool = False
    #: task name -> valid length of ``observation.environment_state`` (zero-padded to the longest)
    environment_state_dims: dict[str, int] = field(default_factory=dict)
    #: per-episode field -> column of LeRobot's episodes table
    episode_columns: dict[str, str] = field(default_factory=lambda: dict(EPISODE_COLUMNS))
    created_by: str = field(default_factory=lambda: f"lerobot_gvla {_package_version()}")
    #: free-form provenance (generation plan, import source, tag history, repairs)
    provenance: dict[str, Any] = field(default_factory=dict)

    # --- (de)serialisation ---------------------------------------------------------------------
    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, raw: dict[str, Any], where: str = MIGA_INFO_PATH) -> MigaInfo:
        if not isinstance(raw, dict):
            raise MigaFormatError(f"{where}: expected a JSON object, got {type(raw).__name__}")
        if "format_version" not in raw:
            raise MigaFormatError(f"{where}: missing 'format_version'")
        check_format_version(raw["format_version"], where)
        if not isinstance(raw.get("vocabulary"), dict):
            raise MigaFormatError(f"{where}: missing 'vocabulary' object with levels {list(GRIPPER_LEVELS)}")
        known = {f for f in cls.__dataclass_fields__}
        kwargs = {k: v for k, v in raw.items() if k in known}
        info = cls(**kwargs)
        extra = {k: v for k, v in raw.items() if k not in known}
        if extra:  # keep fields written by a newer minor version
            info.provenance = {**info.provenance, "_unknown_fields": extra}
        return info

    @classmethod
    def for_vocabulary(
        cls,
        vocabulary: Mapping[str, Sequence[str]] | None = None,
        substep_vocabulary: Sequence[str] | None = None,
        taxonomy: Taxonomy | None = None,
        known: MigaInfo | None = None,
    ) -> MigaInfo:
        """A record describing every name of the vocabularies (default: the whole taxonomy's).

        Entries come from ``known`` (a dataset's own record, e.g. of a gripper the local taxonomy
        lacks) first, then from ``taxonomy``; a name described by neither is an error.
        """
        taxonomy = taxonomy or default_taxonomy()
        vocab = check_vocabulary(taxonomy.vocabulary() if vocabulary is None else vocabulary)
        subs = list(taxonomy.substep_vocabulary() if substep_vocabulary is None else substep_vocabulary)
        info = cls(vocabulary=vocab, substep_vocabulary=subs)
        info.describe(taxonomy, known)
        return info

    def describe(self, taxonomy: Taxonomy | None = None, known: MigaInfo | None = None) -> None:
        """Fill the entries of every vocabulary name (platforms, types, instances, sub-steps)."""
        taxonomy = taxonomy or default_taxonomy()
        tables = (
            ("platform", "platforms", taxonomy.platforms),
            ("type", "gripper_types", taxonomy.gripper_types),
            ("instance", "gripper_instances", taxonomy.gripper_instances),
        )
        for _level, attr, _ in tables:
            setattr(self, attr, {})
        for level, attr, tax_table in tables:
            dst = getattr(self, attr)
            src = getattr(known, attr) if known is not None else {}
            for name in self.vocabulary[level]:
                if name in src:
                    dst[name] = dict(src[name])
                elif name in tax_table:
                    dst[name] = _entry(level, tax_table[name])
                else:
                    raise MigaFormatError(
                        f"{level} {name!r} of the dataset's vocabulary is neither in the taxonomy nor described "
                        f"by the dataset itself; add it to a taxonomy file (MIGA_TAXONOMY_PATH)"
                    )
        tax_desc = taxonomy.substep_descriptions()
        own = dict(known.substep_descriptions) if known is not None else {}
        self.substep_descriptions = {
            name: own.get(name) or tax_desc.get(name) or name.replace("_", " ")
            for name in self.substep_vocabulary
        }

    # --- lookups -------------------------------------------------------------------------------
    def index(self, level: str, name: str) -> int:
        names = self.vocabulary.get(level, [])
        if name not in names:
            raise MigaFormatError(
                f"{level} {name!r} is not in this dataset's vocabulary; known: {', '.join(names) or '(none)'} "
                "(a new gripper needs a taxonomy entry: MIGA_TAXONOMY_PATH)"
            )
        return names.index(name)

    def substep_index(self, name: str) -> int:
        if name not in self.substep_vocabulary:
            raise MigaFormatError(
                f"sub-step label {name!r} is not in the sub-step vocabulary "
                f"[{', '.join(self.substep_vocabulary) or '(none)'}]; add it to the taxonomy's "
                "[substep.<label>] section (append at the end) or emit a known label"
            )
        return self.substep_vocabulary.index(name)

    def descriptor(self, instance: str) -> list[float]:
        if instance not in self.gripper_instances:
            raise MigaFormatError(
                f"no descriptor for gripper instance {instance!r}; known: {', '.join(self.gripper_instances)}"
            )
        return [float(v) for v in self.gripper_instances[instance]["descriptor"]]

    def type_of(self, instance: str) -> str:
        if instance not in self.gripper_instances:
            raise MigaFormatError(
                f"unknown gripper instance {instance!r}; known: {', '.join(self.gripper_instances)}"
            )
        return self.gripper_instances[instance]["type"]

    def description_of(self, instance: str) -> str:
        """The gripper-specific text of an instance (its taxonomy description, else its name)."""
        entry = self.gripper_instances.get(instance) or {}
        return str(entry.get("description") or instance.replace("_", " "))

    def add_substep(self, name: str, description: str | None = None) -> int:
        """The index of sub-step ``name``; an error naming the label and the vocabulary when it is
        not in it. ``description`` fills a missing description only."""
        if not isinstance(name, str) or not name:
            raise MigaFormatError(f"a sub-step label must be a non-empty string, got {name!r}")
        index = self.substep_index(name)
        if description and not self.substep_descriptions.get(name):
            self.substep_descriptions[name] = description
        return index


def _entry(level: str, obj: Any) -> dict[str, Any]:
    entry = {k: v for k, v in asdict(obj).items() if k != "name"}
    if level == "instance":
        entry["descriptor"] = list(obj.descriptor())
    return entry


def canonical_order(names: Iterable[str], reference: Sequence[str]) -> list[str]:
    """``names`` without duplicates: those in ``reference`` in its order, then the rest as met."""
    seen: list[str] = []
    for n in names:
        if n not in seen:
            seen.append(n)
    known = [n for n in reference if n in seen]
    return known + [n for n in seen if n not in reference]


def gripper_entries(
    taxonomy: Taxonomy, platforms: Iterable[str], instances: Iterable[str]
) -> tuple[dict[str, dict], dict[str, dict], dict[str, dict]]:
    """Self-describing taxonomy entries (platform, type, instance dicts) for a dataset's miga.json."""
    plats: dict[str, dict] = {}
    types: dict[str, dict] = {}
    insts: dict[str, dict] = {}
    try:
        for name in platforms:
            plats[name] = _entry("platform", taxonomy.platform(name))
        for name in instances:
            g = taxonomy.instance(name)
            insts[name] = _entry("instance", g)
            types[g.type] = _entry("type", taxonomy.gripper_type(g.type))
    except TaxonomyError as err:
        raise MigaFormatError(str(err)) from None
    return plats, types, insts


# --- readers ------------------------------------------------------------------------------------
def read_features(root: str | os.PathLike) -> dict[str, dict]:
    """The ``features`` of ``<root>/meta/info.json`` (LeRobot's own record)."""
    path = Path(root) / "meta" / "info.json"
    if not path.is_file():
        raise MigaFormatError(f"{path} not found: {root} is not a LeRobotDataset")
    try:
        return dict(json.loads(path.read_text()).get("features") or {})
    except json.JSONDecodeError as err:
        raise MigaFormatError(f"{path}: not valid JSON ({err})") from None


def dataset_vocabularies(
    features: Mapping[str, Any], where: str = "meta/info.json"
) -> tuple[dict[str, list[str]] | None, list[str] | None]:
    """The gripper vocabulary (level -> names) and the sub-step vocabulary stored in ``features``.

    ``(None, None)`` parts where a dataset has no such feature at all; a :class:`MigaFormatError`
    naming the feature and the fix where a feature exists without a readable vocabulary.
    """
    try:
        vocab = feature_vocabulary(features)
    except VocabularyLayoutError as err:
        raise MigaFormatError(f"{where}: {err}") from None
    subs = None
    if SUBSTEP_KEY in features:
        subs = vocabulary_names(features[SUBSTEP_KEY])
        if subs is None:
            raise MigaFormatError(
                f"{where}: feature {SUBSTEP_KEY!r} has names {features[SUBSTEP_KEY].get('names')!r}, which "
                f"hold no sub-step vocabulary; upgrade the dataset with `{REPAIR_COMMAND}`"
            )
    return vocab, subs


def load_miga_json(root: str | os.PathLike) -> dict[str, Any]:
    """The raw JSON object of ``<root>/meta/miga.json``; a clear error when there is none."""
    path = Path(root) / MIGA_INFO_PATH
    if not path.is_file():
        if not (Path(root) / "meta" / "info.json").is_file():
            hint = "no LeRobotDataset there either (meta/info.json missing)"
        elif any(GRIPPER_KEYS[lv] in read_features(root) for lv in GRIPPER_LEVELS):
            hint = (
                "its features carry a gripper identity, so a LeRobot tool (aggregate_datasets, "
                "lerobot-edit-dataset) probably dropped the file; rebuild it with "
                f"`{REPAIR_COMMAND}`"
            )
        else:
            hint = "it is a LeRobotDataset without MiGA metadata; add it with `miga-tag`"
        raise MigaFormatError(f"{path} not found: {root} is not a MiGA dataset ({hint})")
    try:
        return json.loads(path.read_text())
    except json.JSONDecodeError as err:
        raise MigaFormatError(f"{path}: not valid JSON ({err})") from None


def read_miga_info(root: str | os.PathLike) -> MigaInfo:
    """Read ``<root>/meta/miga.json``, with the vocabularies of record (the features' ``names``).

    A clear error when the folder is not a MiGA dataset, when ``meta/miga.json`` was dropped (the
    fix is ``miga-repair``) and when the dataset is in an older format (``miga-repair`` upgrades it).
    """
    path = Path(root) / MIGA_INFO_PATH
    info = MigaInfo.from_dict(load_miga_json(root), where=str(path))
    vocab, subs = dataset_vocabularies(read_features(root), where=str(Path(root) / "meta" / "info.json"))
    if vocab is not None:
        info.vocabulary = vocab
    if subs is not None:
        info.substep_vocabulary = subs
    return info


def write_miga_info(root: str | os.PathLike, info: MigaInfo) -> Path:
    """Write ``meta/miga.json`` atomically (temporary file + rename; mode from the umask)."""
    path = Path(root) / MIGA_INFO_PATH
    path.parent.mkdir(parents=True, exist_ok=True)
    return atomic_write_text(path, json.dumps(info.to_dict(), indent=2) + "\n")


@dataclass(frozen=True)
class MigaEpisode:
    """Per-episode MiGA metadata (one row of LeRobot's episodes table)."""

    episode_index: int
    length: int
    task: str  # the LeRobot task: the objective only, the same for every gripper
    platform: str
    type: str
    instance: str
    task_name: str
    category: str
    strategy: str
    success: bool
    failure_mode: str
    origin: str
    seed: int
    #: the gripper-specific description (read only by the ``language`` baseline)
    gripper_description: str | None = None


class MigaMetadata:
    """LeRobot's ``LeRobotDatasetMetadata`` plus the MiGA records of the same folder.

    ``repo_id`` / ``root`` work as in LeRobot; ``root`` may be omitted for ``$HF_LEROBOT_HOME``.
    """

    def __init__(self, repo_id: str, root: str | os.PathLike | None = None, **lerobot_kwargs: Any) -> None:
        from lerobot.datasets import LeRobotDatasetMetadata

        self.lerobot = LeRobotDatasetMetadata(repo_id, root=root, **lerobot_kwargs)
        self.repo_id = repo_id
        self.root = Path(self.lerobot.root)
        self.info = read_miga_info(self.root)
        vocab, subs = dataset_vocabularies(self.lerobot.features, where=str(self.root / "meta" / "info.json"))
        if vocab is None or subs is None:
            raise MigaFormatError(
                f"{self.root}: the features carry no gripper identity / sub-step index; tag it with `miga-tag`"
            )
        self._vocabulary, self._substep_vocabulary = vocab, subs
        from miga_dataset.episodes import read_episode_table

        self._table = read_episode_table(self.root)
        self.episodes = [self._row_to_episode(row) for row in self._table]

    @staticmethod
    def _row_to_episode(row: dict[str, Any]) -> MigaEpisode:
        tasks = row.get("tasks") or [""]
        return MigaEpisode(
            episode_index=int(row["episode_index"]),
            length=int(row["length"]),
            task=str(tasks[0]),
            **{f: row.get(col) for f, col in EPISODE_COLUMNS.items()},
        )

    # --- convenience ---------------------------------------------------------------------------
    @property
    def fps(self) -> int:
        return self.lerobot.fps

    @property
    def vocabulary(self) -> dict[str, list[str]]:
        """The gripper vocabulary of record: the ``names`` of the ``observation.gripper.*`` features."""
        return self._vocabulary

    @property
    def substep_vocabulary(self) -> list[str]:
        """The sub-step vocabulary of record: the ``names`` of the ``substep_index`` feature."""
        return self._substep_vocabulary

    def select(self, **criteria: Any) -> list[int]:
        """Episode indices whose fields equal every given value, e.g. ``select(success=True)``;
        a list or tuple value matches any of its items."""
        fields_ = set(MigaEpisode.__dataclass_fields__)
        bad = set(criteria) - fields_
        if bad:
            raise MigaFormatError(f"unknown episode field(s) {sorted(bad)}; valid: {sorted(fields_)}")

        def ok(ep: MigaEpisode) -> bool:
            for k, v in criteria.items():
                val = getattr(ep, k)
                if isinstance(v, list | tuple | set):
                    if val not in v:
                        return False
                elif val != v:
                    return False
            return True

        return [ep.episode_index for ep in self.episodes if ok(ep)]

    def substep_segments(self, episode_index: int) -> list[tuple[str, int, int]]:
        """The sub-step timeline of an episode: ``(name, first_frame, last_frame_exclusive)``."""
        from miga_dataset.episodes import read_frame_columns
        from miga_dataset.schema import SUBSTEP_KEY

        cols = read_frame_columns(self.root, [SUBSTEP_KEY], episodes=[episode_index])
        values = cols[SUBSTEP_KEY]
        segments: list[tuple[str, int, int]] = []
        start = 0
        for i in range(1, len(values) + 1):
            if i == len(values) or values[i] != values[start]:
                segments.append((self.substep_vocabulary[int(values[start])], start, i))
                start = i
        return segments

    def __repr__(self) -> str:
        return (
            f"MigaMetadata({self.repo_id!r}, {len(self.episodes)} episodes, "
            f"format {self.info.format_version}, {len(self.vocabulary['instance'])} instances in the vocabulary)"
        )
