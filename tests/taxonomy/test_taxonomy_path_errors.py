"""A bad ``MIGA_TAXONOMY_PATH`` is one line naming the variable, its value, what is wrong and what
would be valid, wherever the taxonomy is read, and it ends LeRobot's commands at the plugin import.

Before, a directory said only "Is a directory" (an ``OSError`` naming no variable), and under
``lerobot-train`` / ``lerobot-eval`` bad TOML or an entry with missing fields ended in a 14-23 frame
traceback: LeRobot's plugin discovery swallows a plugin's exception, and the taxonomy was first read
while draccus built the config. The real console script is run in ``tests/integration``.
"""

from __future__ import annotations

import importlib
import os
import re
import sys
from pathlib import Path

import pytest
from lerobot.utils.import_utils import register_third_party_plugins

from miga_taxonomy import TaxonomyError, default_taxonomy
from miga_taxonomy.registry import ENV_VAR

VALID_ENV = f"valid: the path of a TOML taxonomy file, or several separated by {os.pathsep!r}"
INSTANCE = (
    'type = "parallel_jaw"\nfinger_count = 2\ndof = 1\nmax_aperture_m = 0.08\nmass_kg = 0.7\n'
    'max_force_n = 70.0\ncontact = "friction"\n'
)


def _cases(tmp: Path) -> dict[str, tuple[str, str]]:
    """Case -> (MIGA_TAXONOMY_PATH value, what the message says after ``MIGA_TAXONOMY_PATH=<value>: ``)."""
    files = {
        "bad.toml": "[gripper_instance.x\n",
        "missing.toml": '[gripper_instance.my_jaw]\ntype = "parallel_jaw"\n',
        "scalar.toml": "[gripper_instance]\nmy_jaw = 3\n",
        "dangling.toml": f"[gripper_instance.my_jaw]\n{INSTANCE.replace('parallel_jaw', 'magnetic')}",
        "dup.toml": "[platform.ur10]\ndof = 6\npayload_kg = 10.0\nreach_m = 1.3\n",
        "good.toml": f"[gripper_instance.my_jaw]\n{INSTANCE}",
    }
    for name, text in files.items():
        (tmp / name).write_text(text)
    (tmp / "binary.toml").write_bytes(b"\xff\xfe\x00[platform]")
    (tmp / "folder").mkdir()
    return {
        "bad TOML": (
            f"{tmp}/bad.toml",
            r"not a valid TOML registry \(.*line 1.*\); valid: a TOML file of \[platform",
        ),
        "missing fields": (
            f"{tmp}/missing.toml",
            r"\[gripper_instance\.my_jaw\] is missing field\(s\) \['contact', 'dof', .*\]; required fields: \[",
        ),
        "entry not a table": (
            f"{tmp}/scalar.toml",
            r"\[gripper_instance\.my_jaw\] must be a table of fields, got 3; valid fields: \[",
        ),
        "dangling type": (
            f"{tmp}/dangling.toml",
            r"gripper instance 'my_jaw' has dangling type 'magnetic'; known",
        ),
        "duplicate name": (f"{tmp}/dup.toml", r"duplicate platform name 'ur10'"),
        "not text": (f"{tmp}/binary.toml", rf"not a text file \(.*\); {VALID_ENV}"),
        "directory": (f"{tmp}/folder", rf"is a directory, not a TOML file; {VALID_ENV}"),
        "missing file": (f"{tmp}/nope.toml", rf"the taxonomy registry file does not exist; {VALID_ENV}"),
        # several files: the message names the variable as set and the entry at fault
        "second of two": (
            f"{tmp}/good.toml{os.pathsep}{tmp}/folder",
            rf"\(its entry {tmp}/folder\): is a directory, not a TOML file; {VALID_ENV}",
        ),
    }


CASES = (
    "bad TOML",
    "missing fields",
    "entry not a table",
    "dangling type",
    "duplicate name",
    "not text",
    "directory",
    "missing file",
    "second of two",
)


@pytest.mark.parametrize("case", CASES)
def test_bad_value_is_one_line_naming_the_variable(case, tmp_path, monkeypatch):
    cases = _cases(tmp_path)
    assert set(cases) == set(CASES)
    value, expected = cases[case]
    monkeypatch.setenv(ENV_VAR, value)
    with pytest.raises(TaxonomyError) as err:
        default_taxonomy()
    text = str(err.value)
    prefix = f"{ENV_VAR}={value}"
    assert text.startswith(prefix) and "\n" not in text, text
    # what is wrong follows the value (a pattern, so `expected` may name parts of the message)
    assert re.match(re.escape(prefix) + "(: | )" + expected, text), text


@pytest.fixture
def bad_path(tmp_path, monkeypatch) -> str:
    folder = tmp_path / "folder"
    folder.mkdir()
    monkeypatch.setenv(ENV_VAR, str(folder))
    monkeypatch.delenv("GVLA_TRACEBACK", raising=False)
    # import the discovery shim afresh (the import system restores the module after the test)
    monkeypatch.delitem(sys.modules, "lerobot_policy_gvla", raising=False)
    return str(folder)


def test_lerobot_discovery_import_exits_with_the_line(bad_path):
    """What lerobot-train / lerobot-eval run first (``register_third_party_plugins``): it catches any
    Exception of a plugin, so the shim exits with the line instead."""
    with pytest.raises(SystemExit) as err:
        register_third_party_plugins()
    assert err.value.code == (
        f"error: {ENV_VAR}={bad_path}: is a directory, not a TOML file; {VALID_ENV}, e.g. "
        f"{ENV_VAR}=my_grippers.toml"
    )


def test_plain_import_raises_the_taxonomy_error(bad_path):
    """``import lerobot_policy_gvla`` in Python (the README's way) gets the exception, not an exit."""
    with pytest.raises(TaxonomyError, match=f"^{ENV_VAR}={bad_path}: is a directory"):
        importlib.import_module("lerobot_policy_gvla")


def test_traceback_variable_leaves_the_error_to_lerobot(bad_path, monkeypatch):
    monkeypatch.setenv("GVLA_TRACEBACK", "1")
    register_third_party_plugins()  # LeRobot logs the plugin's traceback and goes on
    assert "lerobot_policy_gvla" not in sys.modules


def test_a_good_file_still_imports_through_the_discovery(tmp_path, monkeypatch):
    good = tmp_path / "good.toml"
    good.write_text(f"[gripper_instance.my_jaw]\n{INSTANCE}")
    monkeypatch.setenv(ENV_VAR, str(good))
    monkeypatch.delitem(sys.modules, "lerobot_policy_gvla", raising=False)
    register_third_party_plugins()
    assert "lerobot_policy_gvla" in sys.modules
    assert "my_jaw" in default_taxonomy().instance_names
