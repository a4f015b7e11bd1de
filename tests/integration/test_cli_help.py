"""Every command the project ships, and LeRobot's commands with our plugin types, print their help.

argparse %-formats each help string, so a config comment with a stray ``%`` (``80 %)``,
``0.5 % of``) crashes ``--help`` with a TypeError / ValueError instead of printing it.
"""

from __future__ import annotations

import tomllib
from importlib.metadata import entry_points
from pathlib import Path

import pytest

from cli_testlib import run_console_script

PYPROJECT = Path(__file__).resolve().parents[2] / "pyproject.toml"
OUR_SCRIPTS = sorted(tomllib.loads(PYPROJECT.read_text())["project"]["scripts"])


def test_every_project_script_is_installed():
    installed = {ep.name for ep in entry_points(group="console_scripts")}
    missing = [name for name in OUR_SCRIPTS if name not in installed]
    assert not missing, f"console scripts in pyproject.toml but not installed: {missing}"


@pytest.mark.parametrize("name", OUR_SCRIPTS)
def test_project_script_help(name: str):
    # a subprocess, as a user runs it: a main called in-process configures the root logger and
    # would change what later tests' caplog sees
    out = run_console_script(name, "--help", timeout=300)
    assert "usage:" in out and "--help" in out


@pytest.mark.parametrize(
    ("command", "args", "expected_flag"),
    [
        ("lerobot-train", ("--policy.type=gvla",), "--policy.gripper_tokenizer"),
        ("lerobot-eval", ("--env.type=miga", "--policy.type=gvla"), "--env.grippers"),
    ],
)
def test_lerobot_help_with_our_types(command: str, args: tuple[str, ...], expected_flag: str):
    out = run_console_script(command, *args, "--help", timeout=300)
    assert expected_flag in out
