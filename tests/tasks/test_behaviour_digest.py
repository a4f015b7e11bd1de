"""scripts/behaviour_digest.py: the seeded-episode digest that shows a refactor changed nothing."""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def tool():
    spec = importlib.util.spec_from_file_location(
        "behaviour_digest", ROOT / "scripts" / "behaviour_digest.py"
    )
    module = importlib.util.module_from_spec(spec)
    sys.modules["behaviour_digest"] = module  # dataclasses look their module up by name
    spec.loader.exec_module(module)
    return module


def test_cells_cover_every_supported_instance_in_every_mode(tool):
    cells = tool.episode_cells(["FlatCase", "Minimal"])
    assert {c[0] for c in cells} == {"FlatCase", "Minimal"}
    assert {c[3] for c in cells} == set(tool.MODES)
    flatcase = {c[1] for c in cells if c[0] == "FlatCase"}
    assert (
        "cobot_pump" in flatcase and "franka_hand" in flatcase and "soft_2f" not in flatcase
    )  # soft refused
    assert all(p != "so101" for t, _, p, _, _ in cells if t == "FlatCase")  # not within its reach


def test_an_episode_digest_is_deterministic_and_sees_the_actions(tool, monkeypatch):
    cell = ("Minimal", "franka_hand", "franka_panda", "noisy", 3)
    name, first = tool.digest_episode(cell)
    assert name == "Minimal franka_hand franka_panda noisy 3"
    assert tool.digest_episode(cell)[1] == first  # same seed, same episode, same digest
    assert tool.digest_episode((*cell[:4], 4))[1] != first  # another seed
    # an expert that moves 1 % slower writes another digest: the digest reads what was done
    import miga_envs.experts.base as experts

    step = experts.MoveTo.step

    def slower(self, ex):
        action, done = step(self, ex)
        return action * 0.99, done

    monkeypatch.setattr(experts.MoveTo, "step", slower)
    assert tool.digest_episode(cell)[1] != first


def test_compare_names_what_differs_and_the_cli_exit_status(tool, tmp_path, capsys):
    a = {"x": "True 10 aa", "y": "False 5 bb", "z": "True 3 cc"}
    b = {"x": "True 10 aa", "y": "False 5 bd", "w": "True 1 dd"}
    assert tool.compare(a, b) == [
        "y: False 5 bb != False 5 bd",
        "z: only in the first",
        "w: only in the second",
    ]
    (tmp_path / "a.json").write_text(json.dumps(a))
    (tmp_path / "b.json").write_text(json.dumps(b))
    assert tool.main([f"--compare=[{tmp_path / 'a.json'},{tmp_path / 'a.json'}]"]) == 0
    assert "identical: 3 entries" in capsys.readouterr().out
    assert tool.main([f"--compare=[{tmp_path / 'a.json'},{tmp_path / 'b.json'}]"]) == 1
    assert "y: False 5 bb != False 5 bd" in capsys.readouterr().out


def test_an_unknown_task_is_refused_before_any_episode(tool, capsys):
    assert tool.main(["--tasks=[FlatCase,NoSuchTask]"]) == 2
    err = capsys.readouterr().err
    assert "--tasks: unknown task(s) NoSuchTask" in err and "FlatCase" in err
