"""Misuse of the env's step API is a clear error raised before the simulation moves: stepping
before ``reset()`` and actions that are not 7 finite real numbers (complex, strings, objects,
bools, ragged or wrong shapes). Valid inputs (float / int arrays of any width, Python lists and
tuples) keep working, and ``miga_envs.__all__`` lists what the README teaches."""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from envs_testlib import make_env

import miga_envs
from miga_envs import MigaEnvError

README = Path(__file__).resolve().parents[2] / "README.md"
STEP = [0.01, -0.01, 0.01, 0.05, 0.0, -0.05, 1.0]


def _snapshot(env) -> dict:
    d = env.data
    return {
        "qpos": d.qpos.copy(),
        "qvel": d.qvel.copy(),
        "ctrl": d.ctrl.copy(),
        "time": float(d.time),
        "goal": env.controller.goal_pos.copy(),
        "steps": env.elapsed_steps,
    }


def _assert_unchanged(env, before: dict) -> None:
    after = _snapshot(env)
    for key in ("qpos", "qvel", "ctrl", "goal"):
        np.testing.assert_array_equal(after[key], before[key], err_msg=key)
    assert after["time"] == before["time"]
    assert after["steps"] == before["steps"]


@pytest.fixture(scope="module")
def env():
    e = make_env(obs_type="state")
    e.reset(seed=0)
    e.step(np.asarray(STEP, np.float32))
    yield e
    e.close()


# --- step before reset --------------------------------------------------------------------------
def test_step_before_reset_is_an_error_and_changes_nothing():
    wrapped = gym.make("miga/Minimal-v0", obs_type="state")
    env = wrapped.unwrapped
    before = _snapshot(env)
    with pytest.raises(MigaEnvError, match=r"step\(\) before reset\(\).*env\.reset\(") as err:
        env.step(np.zeros(7, np.float32))
    # gymnasium's own type for this misuse (what its OrderEnforcing wrapper raises) and a RuntimeError
    assert isinstance(err.value, gym.error.ResetNeeded)
    assert isinstance(err.value, RuntimeError)
    _assert_unchanged(env, before)
    # the same call is fine once reset
    env.reset(seed=0)
    obs, *_ = env.step(np.zeros(7, np.float32))
    assert obs["agent_pos"].shape == (8,)
    wrapped.close()


# --- bad actions --------------------------------------------------------------------------------
BAD_ACTIONS = {
    "complex": (np.full(7, 0.01 + 0.5j), r"complex"),
    "complex_zero_imag": (np.zeros(7, complex), r"complex"),
    "numeric_strings": (np.array(["0.01"] * 7), r"string"),
    "string": ("forward", r"string"),
    "bytes": (np.array([b"0"] * 7), r"bytes"),
    "object_array": (np.array([0.01] * 7, dtype=object), r"object"),
    "list_with_none": ([0.0, 0.0, None, 0.0, 0.0, 0.0, 1.0], r"object"),
    "dict": ({"x": 0.01}, r"object"),
    "bool": (np.ones(7, bool), r"bool"),
    "bool_list": ([True] * 7, r"bool"),
    "ragged": ([0.0, [0.0, 0.0], 0.0, 0.0, 0.0, 0.0, 0.0], r"not an array"),
    "short": (np.zeros(6, np.float32), r"shape \(6,\)"),
    "long": (np.zeros(8, np.float32), r"shape \(8,\)"),
    "batched": (np.zeros((1, 7), np.float32), r"shape \(1, 7\)"),
    "scalar": (0.01, r"shape \(\)"),
    "nan": (np.array([0, 0, np.nan, 0, 0, 0, 0], np.float32), r"NaN or inf"),
    "inf": ([0, 0, 0, np.inf, 0, 0, 0], r"NaN or inf"),
}


@pytest.mark.parametrize("name", list(BAD_ACTIONS))
def test_bad_action_is_a_clear_error_before_the_simulation_moves(env, name):
    action, what = BAD_ACTIONS[name]
    before = _snapshot(env)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no numpy cast warning on the way to the error
        with pytest.raises(MigaEnvError, match=what) as err:
            env.step(action)
    msg = str(err.value)
    assert msg.startswith("action "), msg  # names the input
    assert "valid: 7 finite real numbers" in msg, msg  # says what would be valid
    assert "unchanged" in msg, msg
    assert isinstance(err.value, ValueError)  # callers catching ValueError keep working
    assert isinstance(err.value, gym.error.InvalidAction)
    _assert_unchanged(env, before)


@pytest.mark.parametrize(
    "action",
    [
        list(STEP),
        tuple(STEP),
        np.asarray(STEP, np.float16),
        np.asarray(STEP, np.longdouble),
        [0, 0, 0, 0, 0, 0, 1],
        np.array([0, 0, 0, 0, 0, 0, 1], np.uint8),
    ],
    ids=["list", "tuple", "float16", "longdouble", "int_list", "uint8"],
)
def test_valid_action_forms_step_like_a_float32_array(env, action):
    ref = np.asarray(action, np.float64).astype(np.float32)
    env.reset(seed=1)
    env.step(ref)
    expected = env.data.qpos.copy()
    env.reset(seed=1)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        env.step(action)
    np.testing.assert_allclose(env.data.qpos, expected, atol=1e-6)


def test_error_classes_are_exported_and_ordered():
    assert issubclass(miga_envs.MigaEnvError, gym.error.Error)
    assert issubclass(miga_envs.ResetNeededError, MigaEnvError)
    assert issubclass(miga_envs.InvalidActionError, MigaEnvError)
    from miga_envs.experts import ExpertError

    assert issubclass(ExpertError, MigaEnvError) and issubclass(ExpertError, ValueError)


# --- the public names -----------------------------------------------------------------------------
def test_all_lists_what_the_readme_teaches_and_every_name_resolves():
    taught = set(re.findall(r"\bmiga_envs\.([A-Za-z_]\w*)\s*\(", README.read_text()))
    assert {"make_expert", "list_tasks"} <= taught, taught  # the quick start's calls
    missing = taught - set(miga_envs.__all__)
    assert not missing, f"README uses miga_envs.{sorted(missing)} but __all__ lacks them"
    for name in ("MigaEnvError", "ResetNeededError", "InvalidActionError", "MigaEnv", "register_task"):
        assert name in miga_envs.__all__, name
    for name in miga_envs.__all__:
        assert getattr(miga_envs, name) is not None, name
    assert set(miga_envs.__all__) <= set(dir(miga_envs))
