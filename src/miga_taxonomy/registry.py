"""Loading and querying the gripper taxonomy registry."""

from __future__ import annotations

import functools
import os
import tomllib
from collections.abc import Iterable, Sequence
from dataclasses import MISSING, dataclass, fields
from pathlib import Path

DEFAULT_REGISTRY = Path(__file__).with_name("taxonomy.toml")
ENV_VAR = "MIGA_TAXONOMY_PATH"

CONTACT_MECHANISMS = ("friction", "suction", "compliant")

# Order of the numeric gripper descriptor fed to the MLP / VQ-VAE baseline tokenizers.
DESCRIPTOR_FIELDS = (
    "finger_count",
    "dof",
    "max_aperture_m",
    "mass_kg",
    "max_force_n",
    *(f"contact_{m}" for m in CONTACT_MECHANISMS),
)


class TaxonomyError(ValueError):
    """A registry file or a name lookup that does not fit the taxonomy."""


@dataclass(frozen=True)
class Platform:
    name: str
    dof: int
    reach_m: float
    payload_kg: float
    description: str = ""


@dataclass(frozen=True)
class GripperType:
    name: str
    description: str = ""


@dataclass(frozen=True)
class Substep:
    """One label of the sub-step vocabulary (what ``substep_index`` frames index into)."""

    name: str
    description: str


@dataclass(frozen=True)
class GripperInstance:
    name: str
    type: str
    finger_count: int
    dof: int
    max_aperture_m: float
    mass_kg: float
    max_force_n: float
    contact: str
    description: str = ""

    def descriptor(self) -> tuple[float, ...]:
        """Numeric descriptor in the order of :data:`DESCRIPTOR_FIELDS`."""
        one_hot = tuple(1.0 if self.contact == m else 0.0 for m in CONTACT_MECHANISMS)
        return (
            float(self.finger_count),
            float(self.dof),
            float(self.max_aperture_m),
            float(self.mass_kg),
            float(self.max_force_n),
            *one_hot,
        )


_SECTIONS = {
    "platform": Platform,
    "gripper_type": GripperType,
    "gripper_instance": GripperInstance,
    "substep": Substep,
}
_POSITIVE = {"dof", "reach_m", "payload_kg", "finger_count", "max_aperture_m", "mass_kg", "max_force_n"}


def _unknown(kind: str, name: str, known: Iterable[str]) -> TaxonomyError:
    return TaxonomyError(f"unknown {kind} {name!r}; known {kind}s: {', '.join(sorted(known))}")


def _parse_entry(section: str, name: str, entry: object, source: str):
    """One ``[section.name]`` table of a registry file as its dataclass (``source`` names the file)."""
    cls = _SECTIONS[section]
    table = f"[{section}.{name}]"
    allowed = {f.name for f in fields(cls)} - {"name"}
    required = {f.name for f in fields(cls) if f.default is MISSING} - {"name"}
    if not isinstance(entry, dict):
        raise TaxonomyError(
            f"{source}: {table} must be a table of fields, got {entry!r}; valid fields: {sorted(allowed)}"
        )
    extra = set(entry) - allowed
    if extra:
        raise TaxonomyError(
            f"{source}: {table} has unknown field(s) {sorted(extra)}; valid fields: {sorted(allowed)}"
        )
    missing = required - set(entry)
    if missing:
        raise TaxonomyError(
            f"{source}: {table} is missing field(s) {sorted(missing)}; required fields: {sorted(required)}"
        )
    for key, value in entry.items():
        if key in _POSITIVE and (not isinstance(value, int | float) or isinstance(value, bool) or value <= 0):
            raise TaxonomyError(f"{source}: {table}.{key} must be a positive number, got {value!r}")
    if cls is GripperInstance and entry["contact"] not in CONTACT_MECHANISMS:
        raise TaxonomyError(
            f"{source}: gripper instance {name!r} has contact {entry['contact']!r}; "
            f"valid: {', '.join(CONTACT_MECHANISMS)}"
        )
    return cls(name=name, **entry)


class Taxonomy:
    """An ordered registry of platforms, gripper types and gripper instances."""

    def __init__(
        self,
        platforms: Sequence[Platform],
        gripper_types: Sequence[GripperType],
        gripper_instances: Sequence[GripperInstance],
        substeps: Sequence[Substep] = (),
    ) -> None:
        self.platforms = {p.name: p for p in platforms}
        self.substeps = {s.name: s for s in substeps}
        self.gripper_types = {t.name: t for t in gripper_types}
        self.gripper_instances = {g.name: g for g in gripper_instances}
        for kind, items, table in (
            ("platform", platforms, self.platforms),
            ("gripper type", gripper_types, self.gripper_types),
            ("gripper instance", gripper_instances, self.gripper_instances),
            ("sub-step", substeps, self.substeps),
        ):
            if len(items) != len(table):
                seen: set[str] = set()
                dup = next(i.name for i in items if i.name in seen or seen.add(i.name))
                raise TaxonomyError(f"duplicate {kind} name {dup!r}")
        for inst in gripper_instances:
            if inst.type not in self.gripper_types:
                raise TaxonomyError(
                    f"gripper instance {inst.name!r} has dangling type {inst.type!r}; "
                    f"known gripper types: {', '.join(self.gripper_types)}"
                )

    # --- names ---------------------------------------------------------------------------------
    @property
    def platform_names(self) -> tuple[str, ...]:
        return tuple(self.platforms)

    @property
    def type_names(self) -> tuple[str, ...]:
        return tuple(self.gripper_types)

    @property
    def instance_names(self) -> tuple[str, ...]:
        return tuple(self.gripper_instances)

    def vocabulary(self) -> dict[str, list[str]]:
        """Names by level, in index order: what an artifact stores to stay self-describing."""
        return {
            "platform": list(self.platform_names),
            "type": list(self.type_names),
            "instance": list(self.instance_names),
        }

    def substep_vocabulary(self) -> list[str]:
        """Sub-step labels in index order: the default vocabulary of ``substep_index``."""
        return list(self.substeps)

    def substep_descriptions(self) -> dict[str, str]:
        return {name: s.description for name, s in self.substeps.items()}

    # --- lookups -------------------------------------------------------------------------------
    def platform(self, name: str) -> Platform:
        if name not in self.platforms:
            raise _unknown("platform", name, self.platforms)
        return self.platforms[name]

    def gripper_type(self, name: str) -> GripperType:
        if name not in self.gripper_types:
            raise _unknown("gripper type", name, self.gripper_types)
        return self.gripper_types[name]

    def instance(self, name: str) -> GripperInstance:
        if name not in self.gripper_instances:
            raise _unknown("gripper instance", name, self.gripper_instances)
        return self.gripper_instances[name]

    def platform_index(self, name: str) -> int:
        self.platform(name)
        return self.platform_names.index(name)

    def type_index(self, name: str) -> int:
        self.gripper_type(name)
        return self.type_names.index(name)

    def instance_index(self, name: str) -> int:
        self.instance(name)
        return self.instance_names.index(name)

    def type_of(self, instance: str) -> str:
        return self.instance(instance).type

    def instances_of_type(self, type_name: str) -> tuple[str, ...]:
        self.gripper_type(type_name)
        return tuple(n for n, g in self.gripper_instances.items() if g.type == type_name)

    def __repr__(self) -> str:
        return (
            f"Taxonomy({len(self.platforms)} platforms, {len(self.gripper_types)} gripper types, "
            f"{len(self.gripper_instances)} gripper instances, {len(self.substeps)} sub-steps)"
        )


#: what a registry file may hold (named by the refusal of one that is not a registry)
_VALID_FILE = (
    "valid: a TOML file of [platform.<name>], [gripper_type.<name>], [gripper_instance.<name>] or "
    "[substep.<name>] tables, like the package's taxonomy.toml"
)
#: what MIGA_TAXONOMY_PATH may hold
_VALID_ENV = (
    f"valid: the path of a TOML taxonomy file, or several separated by {os.pathsep!r}, e.g. "
    f"{ENV_VAR}=my_grippers.toml"
)


def _read_file(path: Path, where: str | None = None, valid: str = _VALID_FILE) -> dict[str, list]:
    """The entries of one registry file; ``where`` names it in errors (default: its path).

    Every way a file can be unusable (missing, a folder, unreadable, not UTF-8, not TOML, not a
    registry) is a one-line :class:`TaxonomyError`, never an ``OSError``: the tools that read
    ``MIGA_TAXONOMY_PATH`` print our errors as one line.
    """
    where = where or str(path)
    try:
        raw = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise TaxonomyError(f"{where}: the taxonomy registry file does not exist; {valid}") from None
    except IsADirectoryError:
        raise TaxonomyError(f"{where}: is a directory, not a TOML file; {valid}") from None
    except UnicodeDecodeError as err:
        raise TaxonomyError(f"{where}: not a text file ({err.reason} at byte {err.start}); {valid}") from None
    except OSError as err:  # permission denied, an unreadable device, ...
        raise TaxonomyError(f"{where}: cannot be read ({err.strerror or err}); {valid}") from None
    except tomllib.TOMLDecodeError as err:  # includes duplicate keys inside one file
        raise TaxonomyError(f"{where}: not a valid TOML registry ({err}); {_VALID_FILE}") from None
    extra = set(raw) - set(_SECTIONS)
    if extra:
        raise TaxonomyError(f"{where}: unknown table(s) {sorted(extra)}; valid tables: {sorted(_SECTIONS)}")
    out: dict[str, list] = {}
    for section in _SECTIONS:
        table = raw.get(section, {})
        if not isinstance(table, dict):
            raise TaxonomyError(f"{where}: [{section}] must be a table of named entries")
        out[section] = [_parse_entry(section, name, entry, where) for name, entry in table.items()]
    return out


def _sources(extra_files: Iterable[str | os.PathLike], include_default: bool, use_env: bool) -> list[tuple]:
    """(path, how errors name it, what would be valid) of every file to load, in order."""
    sources: list[tuple[Path, str, str]] = []
    if include_default:
        sources.append((DEFAULT_REGISTRY, str(DEFAULT_REGISTRY), _VALID_FILE))
    value = os.environ.get(ENV_VAR, "") if use_env else ""
    parts = [p for p in value.split(os.pathsep) if p]
    for part in parts:
        # errors name the variable as it was set, so a user sees which setting to fix
        where = f"{ENV_VAR}={value}" if len(parts) == 1 else f"{ENV_VAR}={value} (its entry {part})"
        sources.append((Path(part), where, _VALID_ENV))
    sources += [(Path(p), str(p), _VALID_FILE) for p in extra_files]
    return sources


def load_taxonomy(
    extra_files: Iterable[str | os.PathLike] = (),
    *,
    include_default: bool = True,
    use_env: bool = True,
) -> Taxonomy:
    """Load the package registry, then user registry files, in order.

    Extra files may only add names: redefining an existing name is a duplicate error, so a user
    file can never silently change what an index meant in an existing artifact. An error in a file
    that ``MIGA_TAXONOMY_PATH`` names starts with ``MIGA_TAXONOMY_PATH=<value>:``.
    """
    merged: dict[str, list] = {s: [] for s in _SECTIONS}
    origin: dict[str, str] = {}  # gripper instance -> how errors name its file
    for path, where, valid in _sources(extra_files, include_default, use_env):
        for section, entries in _read_file(path, where, valid).items():
            known = {e.name for e in merged[section]}
            for entry in entries:
                if entry.name in known:
                    raise TaxonomyError(f"{where}: duplicate {section.replace('_', ' ')} name {entry.name!r}")
                if section == "gripper_instance":
                    origin[entry.name] = where
            merged[section] += entries
    types = {t.name for t in merged["gripper_type"]}
    for inst in merged["gripper_instance"]:  # checked here too, to name the file the entry is in
        if inst.type not in types:
            raise TaxonomyError(
                f"{origin[inst.name]}: gripper instance {inst.name!r} has dangling type {inst.type!r}; "
                f"known gripper types: {', '.join(t.name for t in merged['gripper_type'])}"
            )
    return Taxonomy(merged["platform"], merged["gripper_type"], merged["gripper_instance"], merged["substep"])


@functools.cache
def _cached_default(env_value: str | None) -> Taxonomy:
    return load_taxonomy()


def default_taxonomy() -> Taxonomy:
    """The package taxonomy plus any files in ``MIGA_TAXONOMY_PATH`` (cached per value)."""
    return _cached_default(os.environ.get(ENV_VAR))


def index_map(source: Sequence[str], target: Sequence[str], kind: str = "name") -> list[int]:
    """For each name in ``source`` (index order), its index in ``target``.

    Used wherever indices cross an artifact boundary, e.g. dataset vocabulary -> checkpoint
    vocabulary. A source name missing from the target is an error that lists the target names.
    """
    position = {name: i for i, name in enumerate(target)}
    missing = [n for n in source if n not in position]
    if missing:
        raise TaxonomyError(
            f"{kind}(s) {missing} are not in the target vocabulary; known {kind}s: {', '.join(target)}"
        )
    return [position[n] for n in source]
