"""How the project's command-line tools read their flags: one draccus dataclass config per command.

Every user-facing command declares its flags as the fields of a dataclass, with a comment above
each field as its ``--help`` line, and parses them with draccus, as LeRobot's own commands do:
``--field=value`` (or ``--field value``), and ``--config_path=<file>`` for a YAML / JSON / TOML file
of the same fields (flags on the command line override it). :func:`parse` adds, for every config:

* a bare boolean flag means true: ``--dry_run`` is ``--dry_run=true``;
* a list takes comma-separated values (``--tasks=flat,stacked``), draccus's ``[flat,stacked]``,
  several values after the flag (``--runs gvla baseline``) or the flag repeated
  (``--note a --note b``): the forms the tools' argparse parsers took before;
* dashes may stand for underscores in a flag's name (``--out-dir`` is ``--out_dir``).

A value the config cannot take ends in one line on stderr, ``<prog>: error: --field: why``, and exit
code 2, as argparse does for an unknown flag. A config checks its own values in ``__post_init__``
by raising ``ValueError`` with a message that names the flag and what would be valid.

It is a package of its own, importing draccus and the standard library only (no torch, no
LeRobot, no MuJoCo), so that the simulator's tools and the dataset format's tools, which must not
import each other's heavy dependencies, share it.
"""

from __future__ import annotations

import dataclasses
import json
import sys
import types
import typing
from collections.abc import Sequence
from typing import Any

import draccus
from draccus.argparsing import ArgumentParser
from draccus.utils import DecodingError, ParsingError


class ConfigError(ValueError):
    """A command line a config cannot take; the message is one line that names the flag."""


class Names(list[str]):
    """A list of names, given as ``a,b,c``, ``[a,b,c]`` or several values; blanks are dropped."""


def _decode_names(raw: Any, path: Sequence[str]) -> Names:
    items = raw if isinstance(raw, list) else [raw]
    out = Names()
    for item in items:
        if isinstance(item, (list, dict)):
            raise DecodingError(path, f"{item!r} is not a name; give names as a,b,c or [a,b,c]")
        out.extend(part.strip() for part in str(item).split(",") if part.strip())
    return out


draccus.decode.register(Names, _decode_names)
draccus.encode.register(Names, lambda value: list(value))


# --- the argparse-era forms -------------------------------------------------------------------------


def _strip_optional(tp: Any) -> Any:
    if typing.get_origin(tp) in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        if len(args) == 1:
            return args[0]
    return tp


def _is_list(tp: Any) -> bool:
    origin = typing.get_origin(tp) or tp
    return isinstance(origin, type) and issubclass(origin, list)


def flag_kinds(config_class: type) -> dict[str, str]:
    """Every flag of ``config_class`` (dotted for nested configs) -> ``bool``, ``list`` or ``value``."""
    kinds: dict[str, str] = {}

    def walk(cls: type, prefix: str) -> None:
        hints = typing.get_type_hints(cls)
        for f in dataclasses.fields(cls):
            if not f.init:
                continue
            tp = _strip_optional(hints.get(f.name, f.type))
            name = prefix + f.name
            if dataclasses.is_dataclass(tp) and isinstance(tp, type):
                walk(tp, name + ".")
            else:
                kinds[name] = "bool" if tp is bool else "list" if _is_list(tp) else "value"

    walk(config_class, "")
    return kinds


def _is_value(token: str) -> bool:
    """A token that is a flag's value, not the next flag (negative numbers are values)."""
    if not token.startswith("-"):
        return True
    try:
        float(token)
    except ValueError:
        return False
    return True


def _list_items(raw: str) -> list[str]:
    """One value of a list flag as strings: draccus's ``[a, b]`` is read as a list, else kept whole."""
    if raw.startswith("["):
        try:
            parsed = draccus.cfgparsing.parse_string(raw)
        except Exception:  # not YAML ("[WIP] first run" as a note): the text itself
            parsed = None
        if isinstance(parsed, list):
            return ["" if v is None else str(v) for v in parsed]
    return [raw]


def normalize_args(config_class: type, args: Sequence[str]) -> list[str]:
    """Rewrite the argparse-era forms (see the module docstring) into plain ``--field=value`` flags."""
    args = list(args)
    if "-h" in args or "--help" in args:
        return args  # help prints the flags as they are declared
    kinds = flag_kinds(config_class)
    out: list[str | tuple[str]] = []  # a 1-tuple holds the place of a list flag's one combined value
    lists: dict[str, list[str]] = {}  # list flag -> its values, emitted once where it first appeared
    i = 0
    while i < len(args):
        token = args[i]
        i += 1
        if not token.startswith("--") or token == "--":
            out.append(token)
            continue
        name, eq, value = token[2:].partition("=")
        if name not in kinds and name.replace("-", "_") in kinds:
            name = name.replace("-", "_")
        kind = kinds.get(name)
        if kind is None:
            out.append(token)  # draccus names what it does not know (--config_path among others)
            continue
        if kind == "list":
            values = [value] if eq else []
            while not eq and i < len(args) and _is_value(args[i]):
                values.append(args[i])
                i += 1
            if not values:
                out.append(f"--{name}")  # no value: draccus says "expected one argument"
                continue
            if name not in lists:
                lists[name] = []
                out.append((name,))
            for v in values:
                lists[name].extend(_list_items(v))
            continue
        if kind == "bool" and not eq and (i >= len(args) or not _is_value(args[i])):
            out.append(f"--{name}=true")
            continue
        out.append(f"--{name}{eq}{value}" if eq else f"--{name}")
    # JSON strings are YAML strings: each item reaches the field's decoder as the text typed
    return [t if isinstance(t, str) else f"--{t[0]}={json.dumps(lists[t[0]])}" for t in out]


# --- parsing ----------------------------------------------------------------------------------------


def _innermost_decoding_error(err: BaseException) -> DecodingError | None:
    found = err if isinstance(err, DecodingError) else None
    cause = err.__cause__
    while cause is not None:
        if isinstance(cause, DecodingError):
            found = cause
        cause = cause.__cause__
    return found


def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def error_line(err: BaseException) -> str:
    """One line for an exception raised while parsing a command line."""
    decoding = _innermost_decoding_error(err)
    if decoding is not None:
        message = _one_line(decoding.message)
        key = ".".join(decoding.key_path)
        return message if not key or message.startswith("--") else f"--{key}: {message}"
    if isinstance(err, ParsingError) and err.__cause__ is not None:
        return _one_line(err.__cause__)  # e.g. a ValueError of the config's __post_init__
    if isinstance(err, OSError) and err.filename:
        return f"--config_path={err.filename}: {err.strerror or _one_line(err)}"
    return _one_line(err)


def parse_config[T](
    config_class: type[T],
    argv: Sequence[str] | None = None,
    *,
    prog: str,
    description: str | None = None,
    argparse_forms: bool = True,
) -> T:
    """Parse ``argv`` (default: ``sys.argv[1:]``) into ``config_class``.

    ``--help`` and flags argparse itself refuses (an unknown flag, a flag without its value) exit
    as argparse does (code 0 / 2); a value the config cannot take raises :class:`ConfigError`.
    ``argparse_forms=False`` reads the flags exactly as draccus does (a repeated flag overrides the
    earlier one, as in LeRobot's commands), for the tools that never had an argparse parser.
    """
    args = list(sys.argv[1:] if argv is None else argv)
    if argparse_forms:
        args = normalize_args(config_class, args)
    parser = ArgumentParser(config_class=config_class, prog=prog, description=description)
    try:
        return parser.parse_args(args)
    except (ParsingError, ValueError, OSError) as err:
        raise ConfigError(error_line(err)) from err
    except Exception as err:
        if type(err).__module__.startswith("yaml"):  # a value draccus reads as YAML, e.g. "[a"
            raise ConfigError(f"a flag's value is not valid YAML ({_one_line(err)})") from err
        raise


def parse[T](
    config_class: type[T],
    argv: Sequence[str] | None = None,
    *,
    prog: str,
    description: str | None = None,
    argparse_forms: bool = True,
) -> T:
    """:func:`parse_config`, ending a bad value in ``<prog>: error: <one line>`` and exit code 2."""
    try:
        return parse_config(
            config_class, argv, prog=prog, description=description, argparse_forms=argparse_forms
        )
    except ConfigError as err:
        print(f"{prog}: error: {err}", file=sys.stderr)
        raise SystemExit(2) from None
