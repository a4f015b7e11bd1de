"""One way to write a command-line tool: a draccus dataclass config per command (``miga_cli``).

Checks that no user-facing script under src/, bench/, experiments/ or scripts/ parses with argparse,
that each converted tool's ``--help`` lists every field with its help line, that every command line
the docs show (README.md, docs/, scripts/*.sh, the tools' own docstrings) parses through the tool's
config, and the forms :func:`miga_cli.parse` keeps from the argparse era. Parsing only: no
tool's body runs here.
"""

from __future__ import annotations

import ast
import importlib
import importlib.util
import re
import shlex
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from types import ModuleType

import pytest
from draccus.wrappers.docstring import get_attribute_docstring, get_preferred_help_text

from miga_cli import ConfigError, Names, flag_kinds, normalize_args, parse, parse_config

ROOT = Path(__file__).resolve().parents[2]

#: scripts that still parse with argparse; their owners convert them and then delete the entry
#: (the test below fails on an entry whose file no longer imports argparse, so the list only shrinks)
ALLOWED_ARGPARSE = {
    "bench/bench_policy.py",  # owned by the policy-benchmark work, converted separately
}


def _imports_argparse(path: Path) -> bool:
    tree = ast.parse(path.read_text(), filename=str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import) and any(a.name.split(".")[0] == "argparse" for a in node.names):
            return True
        if isinstance(node, ast.ImportFrom) and (node.module or "").split(".")[0] == "argparse":
            return True
    return False


def test_no_user_facing_script_parses_with_argparse():
    files = [p for top in ("src", "bench", "experiments", "scripts") for p in (ROOT / top).rglob("*.py")]
    assert len(files) > 50  # the scan saw the tree
    offenders = sorted(
        rel
        for p in files
        if (rel := p.relative_to(ROOT).as_posix()) not in ALLOWED_ARGPARSE and _imports_argparse(p)
    )
    assert not offenders, f"parse a draccus dataclass config with miga_cli.parse instead: {offenders}"
    stale = sorted(rel for rel in ALLOWED_ARGPARSE if not _imports_argparse(ROOT / rel))
    assert not stale, f"these no longer import argparse: delete them from ALLOWED_ARGPARSE: {stale}"


# --- the converted tools ---------------------------------------------------------------------------


def _load_file(rel: str) -> ModuleType:
    """A script that is not a package module (bench/, scripts/), imported once under its file name."""
    path = ROOT / rel
    name = path.stem
    if name in sys.modules:
        return sys.modules[name]
    sys.path.insert(0, str(path.parent))  # bench scripts import their neighbours
    try:
        spec = importlib.util.spec_from_file_location(name, path)
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        spec.loader.exec_module(module)
    finally:
        sys.path.remove(str(path.parent))
    return module


@dataclass
class Tool:
    #: the pattern that finds the tool in a documented command line
    pattern: str
    #: loads the tool's module
    load: Callable[[], ModuleType]
    #: the name of its config class in that module (experiments.common's for the plain drivers)
    config: str

    def module(self) -> ModuleType:
        return self.load()

    def config_class(self) -> type:
        mod = self.module()
        return getattr(mod, self.config, None) or getattr(
            importlib.import_module("experiments.common"), self.config
        )

    def parse(self, argv: list[str]):
        """The tool's own parse step, as its main calls it (raises ConfigError / ExperimentError)."""
        mod = self.module()
        if mod.__name__.startswith("experiments."):
            from experiments import common

            return common.parse_args(mod.NAME, mod.__doc__, argv, self.config_class())
        return parse_config(self.config_class(), argv, prog="test")


def _pkg(name: str) -> Callable[[], ModuleType]:
    return lambda: importlib.import_module(name)


def _file(rel: str) -> Callable[[], ModuleType]:
    return lambda: _load_file(rel)


TOOLS = {
    "miga-gallery": Tool(
        r"(?:miga-gallery|-m miga_envs\.gallery)", _pkg("miga_envs.gallery"), "GalleryConfig"
    ),
    "report": Tool(
        r"-m lerobot_gvla\.benchmark\.report", _pkg("lerobot_gvla.benchmark.report"), "ReportConfig"
    ),
    "table2": Tool(r"-m experiments\.table2", _pkg("experiments.table2"), "Table2Config"),
    **{
        n: Tool(rf"-m experiments\.{n}", _pkg(f"experiments.{n}"), "DriverConfig")
        for n in ("table3", "table4", "probing", "adaptation")
    },
    "bench_cross_strategy": Tool(
        r"bench_cross_strategy\.py", _file("bench/bench_cross_strategy.py"), "CrossStrategyConfig"
    ),
    "bench_env_steps": Tool(r"bench_env_steps\.py", _file("bench/bench_env_steps.py"), "EnvStepsConfig"),
    "bench_eval_envs": Tool(r"bench_eval_envs\.py", _file("bench/bench_eval_envs.py"), "EvalEnvsConfig"),
    "bench_expert_success": Tool(
        r"bench_expert_success\.py", _file("bench/bench_expert_success.py"), "ExpertSuccessConfig"
    ),
    "make_strategy_strips": Tool(
        r"make_strategy_strips\.py", _file("bench/make_strategy_strips.py"), "StripsConfig"
    ),
    "task_table": Tool(r"scripts/task_table\.py", _file("scripts/task_table.py"), "TaskTableConfig"),
    "behaviour_digest": Tool(
        r"scripts/behaviour_digest\.py", _file("scripts/behaviour_digest.py"), "DigestConfig"
    ),
    "bench_train_throughput": Tool(
        r"bench_train_throughput\.py", _file("bench/bench_train_throughput.py"), "ThroughputConfig"
    ),
    "gpu_check": Tool(r"gpu_check\.py", _file("bench/gpu_check.py"), "GPUCheckConfig"),
    "bench_eval_startup": Tool(
        r"bench_eval_startup\.py", _file("bench/bench_eval_startup.py"), "EvalStartupConfig"
    ),
}


@pytest.mark.parametrize("name", sorted(TOOLS))
def test_help_lists_every_field_with_its_help_line(name: str, capsys):
    tool = TOOLS[name]
    cls = tool.config_class()
    with pytest.raises(SystemExit) as done:
        tool.module().main(["--help"])  # the tool's own entry point reaches its config's --help
    assert done.value.code == 0
    # argparse wraps help text at any space (and after hyphens): compare without whitespace
    out = "".join(capsys.readouterr().out.split())
    for flag in flag_kinds(cls):
        text = get_preferred_help_text(get_attribute_docstring(cls, flag))
        assert text, f"{name}: --{flag} has no help line (a comment above the field)"
        assert f"--{flag}" in out and "".join(text.split()) in out, f"{name}: --help misses --{flag}: {text}"


def _code_snippets(text: str) -> list[str]:
    """Command-line candidates of a page: fenced-block lines (continuations joined), inline spans."""
    snippets = []
    for block in re.findall(r"```[^\n]*\n(.*?)```", text, flags=re.S):
        snippets += block.replace("\\\n", " ").splitlines()
    snippets += re.findall(r"`([^`]+)`", re.sub(r"```.*?```", "", text, flags=re.S))
    return snippets


def _docstring_snippets(doc: str) -> list[str]:
    """A docstring's example lines: the indented ones (its prose names tools and flags in passing)."""
    return [line for line in doc.replace("\\\n", " ").splitlines() if line.startswith("    ")]


def _argv(rest: str) -> list[str]:
    """The flags after a tool's name: up to a shell operator or a comment; ``[--x]`` is optional."""
    rest = re.sub(r"\[(--[^\]]*)\]", r"\1", rest.split(" #")[0])
    words = shlex.split(rest)
    for i, w in enumerate(words):
        if w in ("|", "&&", ";", ">", "2>&1") or not (w.startswith("-") or i > 0):
            return words[:i]
    return words


def documented_commands() -> list[tuple[str, str, list[str]]]:
    """(where, tool, argv) for each command line of a converted tool in the docs and scripts."""
    sources: list[tuple[str, list[str]]] = []
    for page in [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]:
        sources.append((page.relative_to(ROOT).as_posix(), _code_snippets(page.read_text())))
    for sh in sorted((ROOT / "scripts").glob("*.sh")):
        sources.append((sh.relative_to(ROOT).as_posix(), sh.read_text().replace("\\\n", " ").splitlines()))
    for name, tool in TOOLS.items():
        sources.append((f"{name} docstring", _docstring_snippets(tool.module().__doc__ or "")))
    found = []
    for where, snippets in sources:
        for snippet in snippets:
            for name, tool in TOOLS.items():
                for m in re.finditer(tool.pattern, snippet):
                    argv = _argv(snippet[m.end() :])
                    kinds = flag_kinds(tool.config_class())
                    if len(argv) == 1 and "=" not in argv[0] and kinds.get(argv[0][2:]) != "bool":
                        continue  # "`tool.py --tasks`": the prose names a flag, it runs nothing
                    if "--help" in argv or "-h" in argv:
                        continue  # the help test runs it
                    found.append((where, name, argv))
    return found


def test_every_documented_command_line_parses_through_its_tool_config():
    commands = documented_commands()
    assert {name for _, name, _ in commands} == set(TOOLS), "a tool whose command lines the docs never show"
    assert sum(bool(argv) for _, _, argv in commands) > 40  # the scan found the flag lines
    bad = []
    for where, name, argv in commands:
        try:
            TOOLS[name].parse(argv)
        except (SystemExit, Exception) as err:  # every failure at once, not only the first
            bad.append(f"{where}: {name} {shlex.join(argv)}: {err!r}")
    assert not bad, "\n".join(bad)


def test_documented_command_lines_mean_what_they_meant():
    t2 = TOOLS["table2"].parse(
        shlex.split("--scale=mini --seeds=0 --backbones=pi05 --steps=3000 --learning_curve")
    )
    assert (t2.scale, t2.seeds, t2.backbones, t2.steps, t2.learning_curve) == (
        "mini",
        [0],
        ["pi05"],
        3000,
        True,
    )
    assert TOOLS["table3"].parse(["--scale=smoke", "--seeds=0-2", "--dry_run"]).seeds == [0, 1, 2]
    # scripts/main.sh's report line: several run names after one flag, notes with ", " and ": "
    sh = (ROOT / "scripts" / "main.sh").read_text().replace("\\\n", " ")
    line = next(x for x in sh.splitlines() if "benchmark.report" in x)
    report = TOOLS["report"].parse(_argv(line.split("benchmark.report", 1)[1]))
    assert report.runs == ["gvla", "baseline"]
    assert [n.split()[0] for n in report.note] == ["task", "tiny", "evaluation:"]
    assert report.note[2].startswith("evaluation: $EVAL_EPISODES episodes per cell")
    ex = TOOLS["bench_expert_success"].parse(
        shlex.split(
            "--tasks flat,stacked --platforms franka_panda --grippers franka_hand,ur10_suction_cup "
            "--episodes 5 --out /tmp/table.md"
        )
    )
    assert (ex.tasks, ex.platforms, ex.grippers, ex.episodes, ex.out) == (
        ["flat", "stacked"],
        ["franka_panda"],
        ["franka_hand", "ur10_suction_cup"],
        5,
        "/tmp/table.md",
    )
    strips = TOOLS["make_strategy_strips"].parse(
        shlex.split("--tasks WallSlot --seed 3 --out-dir /tmp/strips")
    )
    assert (strips.tasks, strips.seed, strips.out_dir) == (["WallSlot"], 3, "/tmp/strips")
    gallery = TOOLS["miga-gallery"].parse(["--out", "x.png", "--platforms", "franka_panda", "ur5"])
    assert (gallery.out, gallery.platforms, gallery.grippers) == ("x.png", ["franka_panda", "ur5"], None)


@pytest.mark.parametrize(
    ("name", "argv", "message"),
    [
        ("bench_expert_success", ["--episodes=many"], "--episodes: Couldn't parse 'many' into an int"),
        ("bench_expert_success", ["--workers=0"], "--workers=0: give a positive number"),
        ("make_strategy_strips", ["--only=round"], "--only='round': valid: flat, stacked"),
        ("miga-gallery", ["--size=0"], "--size=0: give a positive number of pixels"),
        ("report", ["--out=o"], "--runs is required: the run names, e.g. --runs=gvla,baseline"),
        ("table2", ["--seeds=a,b"], "--seeds='a,b': give comma-separated integers (0,1,2) or a range (0-2)"),
    ],
)
def test_a_bad_value_is_one_line_naming_the_flag(name: str, argv: list[str], message: str):
    from experiments.common import ExperimentError

    with pytest.raises((ConfigError, ExperimentError)) as err:
        TOOLS[name].parse(argv)
    assert str(err.value) == message or str(err.value).startswith(message), str(err.value)
    assert "\n" not in str(err.value)


# --- the forms miga_cli.parse keeps ------------------------------------------------------------


@dataclass
class _Demo:
    """A config exercising each kind of flag."""

    # a count
    episodes: int = 3
    # a switch
    dry_run: bool = False
    # names
    tasks: Names | None = None
    # free-text lines
    note: list[str] = field(default_factory=list)
    # a folder
    out_dir: str = "out"

    def __post_init__(self) -> None:
        if self.episodes < 1:
            raise ValueError(f"--episodes={self.episodes}: give a positive number of episodes")


@pytest.mark.parametrize(
    ("argv", "expected"),
    [
        (["--dry_run"], {"dry_run": True}),  # a bare switch
        (["--dry_run", "--episodes", "4"], {"dry_run": True, "episodes": 4}),
        (["--dry_run", "false"], {"dry_run": False}),
        (["--dry_run=true"], {"dry_run": True}),
        (["--tasks=flat,stacked"], {"tasks": ["flat", "stacked"]}),
        (["--tasks=[flat, stacked]"], {"tasks": ["flat", "stacked"]}),  # draccus's list form
        (["--tasks", "flat", "stacked", "--episodes=2"], {"tasks": ["flat", "stacked"], "episodes": 2}),
        (["--tasks=flat", "--tasks", "WallSlot,stacked"], {"tasks": ["flat", "WallSlot", "stacked"]}),
        (
            ["--note", "evaluation: 20 episodes, 64 px", "--note", "[draft] b"],
            {"note": ["evaluation: 20 episodes, 64 px", "[draft] b"]},
        ),  # not read as YAML
        (["--out-dir", "/tmp/x"], {"out_dir": "/tmp/x"}),
    ],
)
def test_argparse_era_forms_parse(argv: list[str], expected: dict):
    cfg = parse_config(_Demo, argv, prog="demo")
    for key, value in expected.items():
        assert getattr(cfg, key) == value, (argv, key, getattr(cfg, key))
    if "tasks" in expected:
        assert isinstance(cfg.tasks, Names)


def test_plain_flags_pass_through_unchanged():
    argv = ["--episodes=2", "--out_dir", "a b", "--config_path=x.yaml", "--unknown=1"]
    assert normalize_args(_Demo, argv) == argv


def test_config_path_reads_the_same_fields(tmp_path: Path):
    cfg_file = tmp_path / "demo.yaml"
    cfg_file.write_text("episodes: 7\ntasks: [flat, stacked]\nnote: ['a: b']\n")
    cfg = parse_config(_Demo, [f"--config_path={cfg_file}", "--episodes=8"], prog="demo")
    assert (cfg.episodes, cfg.tasks, cfg.note) == (8, ["flat", "stacked"], ["a: b"])  # the flag wins
    with pytest.raises(ConfigError, match=r"--config_path=.*missing\.yaml: No such file"):
        parse_config(_Demo, [f"--config_path={tmp_path / 'missing.yaml'}"], prog="demo")


def test_bad_values_end_in_one_line_and_exit_2(capsys):
    for argv, line in [
        (["--episodes=abc"], "demo: error: --episodes: Couldn't parse 'abc' into an int"),
        (["--episodes=0"], "demo: error: --episodes=0: give a positive number of episodes"),
        (["--dry_run=maybe"], "demo: error: --dry_run: Couldn't parse 'maybe' into a bool"),
    ]:
        with pytest.raises(SystemExit) as done:
            parse(_Demo, argv, prog="demo")
        assert done.value.code == 2
        assert capsys.readouterr().err.strip() == line
    with pytest.raises(SystemExit) as done:  # argparse's own refusal: usage, then its one error line
        parse(_Demo, ["--nope=1"], prog="demo")
    assert done.value.code == 2
    assert capsys.readouterr().err.strip().splitlines()[-1] == "demo: error: unrecognized arguments: --nope=1"
