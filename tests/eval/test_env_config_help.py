"""``lerobot-eval --env.type=miga --help``: every ``--env.*`` flag has a help line, the section starts
with the config's own description, and every task, gripper, platform and flag that the config's
docstring, its help or the docs' ``--env.`` examples name exists.

The help is LeRobot's own (``lerobot.configs.parser.print_scoped_help``, what ``--help`` prints),
called in this process: the same text as the console script, without its start-up time.
"""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

import pytest
from lerobot.configs import parser
from lerobot.configs.eval import EvalPipelineConfig

import miga_envs
from lerobot_gvla import register  # noqa: F401  (the miga env type and the CLI hooks, as LeRobot loads them)
from lerobot_gvla.env_config import CATEGORY_SELECTORS, MigaEnvConfig
from miga_taxonomy import default_taxonomy

ROOT = Path(__file__).resolve().parents[2]
#: the pages whose ``--env.`` examples must name real things (docs/policy.md shows refused ones)
DOC_PAGES = ("docs/benchmark.md", "docs/simulation.md", "README.md")
FIELDS = {f.name for f in dataclasses.fields(MigaEnvConfig)}
#: CamelCase words of the docstring / help that are not task names
NOT_TASKS = {"LeRobot", "MuJoCo"}
#: snake_case words of the docstring / help that are neither grippers, platforms nor fields
NOT_NAMES = {"rgb_array", "list_tasks", "list_variants", "miga_envs", "agent_pos", "use_async_envs"}


def _help_text() -> str:
    import contextlib
    import io

    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        parser.print_scoped_help(EvalPipelineConfig, ["--env.type=miga"])
    return out.getvalue()


def _miga_section(text: str) -> str:
    start = text.index("MigaEnvConfig ['env']:")
    end = text.index("\n\n", text.index("  --env.", start))  # the blank line after the last flag
    return text[start:end]


def _flag_entries(section: str) -> dict[str, str]:
    """``{field: its help text without the flag, its metavar and the default}``."""
    entries = {}
    for match in re.finditer(r"^  --env\.(\w+)(.*?)(?=^  --env\.|\Z)", section, re.M | re.S):
        name, body = match.group(1), match.group(2)
        first, _, rest = body.partition("\n")
        # argparse puts the help on the flag's line after two spaces past the metavar, or below it
        own = [*re.split(r"\s{2,}", first.strip(), maxsplit=1)[1:], rest]
        help_text = " ".join(" ".join(own).split())
        entries[name] = re.sub(r"\(default: .*\)$", "", help_text).strip()
    return entries


def _valid_task_selectors() -> set[str]:
    tasks = miga_envs.list_tasks()
    return {"all", *CATEGORY_SELECTORS, *(t["name"] for t in tasks), *(t["id"] for t in tasks)}


def _names_problems(text: str, where: str) -> list[str]:
    """What ``text`` names that does not exist: ``--env.`` flags and their values, CamelCase task
    names and snake_case gripper / platform names."""
    tax = default_taxonomy()
    grippers, platforms = set(tax.instance_names), set(tax.platform_names)
    tasks = _valid_task_selectors()
    variants = {v for vs in miga_envs.list_variants().values() for v in vs}
    values = {
        "task": tasks,
        "grippers": grippers,
        "platforms": platforms,
        "obs_type": {"rgb", "state", "rgbd"},
        "variant": variants,
        "benchmark_seeds": {"true", "false"},
        "type": {"miga"},
    }
    problems = []
    for flags, value in re.findall(r"--env\.([\w/]+)(?:=([^\s`|)]+))?", text):
        for flag in flags.split("/"):
            if flag not in FIELDS | {"type"}:
                problems.append(f"{where}: --env.{flag} is no MigaEnvConfig field")
        if not value or "<" in value or flag not in values:
            continue
        for item in value.strip("'\"[]").split(","):
            if item and item not in values[flag]:
                problems.append(f"{where}: --env.{flag}={value}: {item!r} does not exist")
    return problems


def _prose_problems(text: str, where: str) -> list[str]:
    tax = default_taxonomy()
    known = set(tax.instance_names) | set(tax.platform_names) | FIELDS | NOT_NAMES
    tasks = _valid_task_selectors()
    problems = [
        f"{where}: {word!r} is no task (miga_envs.list_tasks())"
        for word in re.findall(r"\b[A-Z][a-z]+(?:[A-Z][a-z]+)+\b", text)
        if word not in tasks and word not in NOT_TASKS and not word.endswith(("Config", "Env", "Feature"))
    ]
    problems += [
        f"{where}: {word!r} is no gripper, platform or field"
        for word in re.findall(r"(?<![\w.-])[a-z0-9]+(?:_[a-z0-9]+)+(?![\w-])", text)
        if word not in known
    ]
    problems += [
        f"{where}: {item!r} in [{items}] is no gripper or platform"
        for items in re.findall(r"\[([\w,]+)\]", text)
        for item in items.split(",")
        if item not in set(tax.instance_names) | set(tax.platform_names)
    ]
    return problems


def _docstring_examples() -> list[dict[str, object]]:
    """The ``--env.*`` selections of the docstring's examples, as MigaEnvConfig keyword arguments."""
    examples = []
    for span in re.findall(r"``(--env\.[^`]+)``", MigaEnvConfig.__doc__ or ""):
        kwargs: dict[str, object] = {}
        for key, value in re.findall(r"--env\.(\w+)=(\S+)", span):
            kwargs[key] = value.strip("[]").split(",") if key in ("grippers", "platforms") else value
        if kwargs:
            examples.append(kwargs)
    return examples


@pytest.fixture(scope="module")
def help_section() -> str:
    return _miga_section(_help_text())


def test_every_env_flag_has_a_help_line(help_section):
    entries = _flag_entries(help_section)
    assert set(entries) == FIELDS, set(entries) ^ FIELDS
    bare = sorted(name for name, text in entries.items() if len(text.split()) < 4)
    assert not bare, f"--env.* flags without help text: {bare}"


def test_section_starts_with_the_configs_own_description(help_section):
    lines = [line.strip() for line in help_section.splitlines()[1:] if line.strip()]
    assert lines[0].startswith("MiGA MuJoCo tasks for lerobot-eval"), lines[:3]
    # not the comment LeRobot wrote above its `env` field, which is about the policy path
    assert "repo ID of a model" not in help_section.split("--env.")[0]


def test_docstring_help_and_docs_name_only_real_tasks_grippers_platforms_and_flags(help_section):
    doc = MigaEnvConfig.__doc__ or ""
    flag_help = "\n".join(_flag_entries(help_section).values())
    problems = _names_problems(doc, "MigaEnvConfig docstring") + _names_problems(flag_help, "--help")
    problems += _prose_problems(doc, "MigaEnvConfig docstring") + _prose_problems(flag_help, "--help")
    for page in DOC_PAGES:
        problems += _names_problems((ROOT / page).read_text(), page)
    assert not problems, "\n".join(problems)


def test_the_docstrings_example_selections_build():
    examples = _docstring_examples()
    assert len(examples) >= 2, examples
    for kwargs in examples:
        assert MigaEnvConfig(**kwargs).cells(), kwargs


def test_the_name_check_catches_a_task_that_does_not_exist():
    # the check itself: the task this docstring once named, a typo'd gripper and a flag
    assert _prose_problems("a task name (``FlatBoxEdge``)", "x")
    assert _names_problems("--env.task=FlatBoxEdge", "x")
    assert _names_problems("--env.grippers=[franka_hand,franka_hnd]", "x")
    assert _names_problems("--env.gripper=franka_hand", "x")
    assert _prose_problems("e.g. [franka_hand,robotiq_2f58]", "x")
    assert _prose_problems("e.g. [franka_panda,ur11]", "x")
    assert not _names_problems("--env.task=FlatCase --env.grippers=[franka_hand,cobot_pump]", "x")
