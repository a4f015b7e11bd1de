"""Every numeric constructor argument of the env is range-checked before anything is built.

A negative ``timestep`` / ``control_freq`` used to be accepted and fill every state with NaN after
one step, ``settle_steps=-5`` silently settled nothing, ``control_freq=0`` / ``timestep=0`` divided
by zero and ``control_freq=nan`` failed in a float-to-int conversion. Now each bad value is one
:class:`~miga_envs.errors.InvalidEnvArgumentError` line naming the argument and the valid range.
"""

from __future__ import annotations

import math
import re

import gymnasium as gym
import numpy as np
import pytest

import miga_envs  # noqa: F401  (registers the miga/* ids)
from miga_envs import MigaEnvError
from miga_envs import env as env_module
from miga_envs.control import IKConfig
from miga_envs.errors import InvalidEnvArgumentError

TIMESTEP_RANGE = (
    r"must be a finite number in \[0\.0001, 0\.0025\] \(seconds per physics step, e\.g\. 0\.002\)"
)
FREQ_RANGE = r"must be a finite number >= 1 \(control steps per second, e\.g\. 20; at most 1/timestep = 500 "
SETTLE_RANGE = (
    r"must be an integer in \[0, 1000\] \(zero-action control steps inside reset, e\.g\. 5\) or None"
)
SIZE_RANGE = r"must be an integer in \[16, 2048\] \(pixels per side of the square camera images, e\.g\. 128\)"

BAD = {
    # the case: the timestep is named first, with its range
    "negative timestep and control_freq": (
        {"timestep": -0.002, "control_freq": -500},
        rf"timestep=-0\.002: {TIMESTEP_RANGE}",
    ),
    "zero timestep": ({"timestep": 0}, rf"timestep=0: {TIMESTEP_RANGE}"),
    "nan timestep": ({"timestep": math.nan}, rf"timestep=nan: {TIMESTEP_RANGE}"),
    "inf timestep": ({"timestep": math.inf}, rf"timestep=inf: {TIMESTEP_RANGE}"),
    "timestep too long for the contacts": ({"timestep": 0.01}, rf"timestep=0\.01: {TIMESTEP_RANGE}"),
    "timestep too short": ({"timestep": 1e-9}, rf"timestep=1e-09: {TIMESTEP_RANGE}"),
    "string timestep": ({"timestep": "0.002"}, rf"timestep='0\.002': {TIMESTEP_RANGE}"),
    "negative control_freq": ({"control_freq": -500}, rf"control_freq=-500: {FREQ_RANGE}"),
    "zero control_freq": ({"control_freq": 0}, rf"control_freq=0: {FREQ_RANGE}"),
    "nan control_freq": ({"control_freq": math.nan}, rf"control_freq=nan: {FREQ_RANGE}"),
    "inf control_freq": ({"control_freq": math.inf}, rf"control_freq=inf: {FREQ_RANGE}"),
    "control_freq below 1 Hz": ({"control_freq": 0.5}, rf"control_freq=0\.5: {FREQ_RANGE}"),
    "bool control_freq": ({"control_freq": True}, rf"control_freq=True: {FREQ_RANGE}"),
    "numpy nan control_freq": ({"control_freq": np.float32("nan")}, rf"control_freq=nan: {FREQ_RANGE}"),
    "control period shorter than a physics step": (
        {"control_freq": 1000},
        r"control_freq=1000 with timestep=0\.002: the control period 0\.001 s is shorter than one physics "
        r"step; valid: control_freq <= 500 \(1/timestep\)",
    ),
    "control period not a whole number of physics steps": (
        {"control_freq": 30},
        r"control_freq=30 with timestep=0\.002: the control period is 16\.67 physics steps, not a whole "
        r"number; valid: .* control_freq=31\.25 \(16 steps\) or 29\.41176471 \(17 steps\)",
    ),
    "negative settle_steps": ({"settle_steps": -5}, rf"settle_steps=-5: {SETTLE_RANGE}"),
    "fractional settle_steps": ({"settle_steps": 2.5}, rf"settle_steps=2\.5: {SETTLE_RANGE}"),
    "huge settle_steps": ({"settle_steps": 10**6}, rf"settle_steps=1000000: {SETTLE_RANGE}"),
    "image_size too big": ({"image_size": 100000}, rf"image_size=100000: {SIZE_RANGE}"),
    "zero image_size": ({"image_size": 0}, rf"image_size=0: {SIZE_RANGE}"),
    "float image_size": ({"image_size": 64.0}, rf"image_size=64\.0: {SIZE_RANGE}"),
    "bool image_size": ({"image_size": True}, rf"image_size=True: {SIZE_RANGE}"),
    "zero IK damping": (
        {"ik_config": IKConfig(damping=0.0)},
        r"ik_config\.damping=0\.0: must be a finite number in \(0, 1\] \(damped-least-squares lambda",
    ),
    "zero IK iterations": (
        {"ik_config": IKConfig(iterations=0)},
        r"ik_config\.iterations=0: must be an integer in \[1, 100\]",
    ),
    "nan IK null-space gain": (
        {"ik_config": IKConfig(nullspace_gain=math.nan)},
        r"ik_config\.nullspace_gain=nan: must be a finite number in \[0, 1\]",
    ),
    "negative IK joint step": (
        {"ik_config": IKConfig(max_joint_step=-0.1)},
        r"ik_config\.max_joint_step=-0\.1: must be a finite number in \(0, 3\.14159\]",
    ),
    "ik_config of another type": (
        {"ik_config": {"damping": 0.03}},
        r"ik_config=\{'damping': 0\.03\}: must be a",
    ),
}


@pytest.fixture
def nothing_built(monkeypatch):
    """Make building the scene fail loudly: a refusal must come before any heavy work."""

    def build_scene(*args, **kwargs):
        raise AssertionError("the scene was built before the arguments were checked")

    monkeypatch.setattr(env_module, "build_scene", build_scene)


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_numeric_argument_is_one_line_naming_it_and_its_range(case, nothing_built):
    kwargs, message = BAD[case]
    with pytest.raises(InvalidEnvArgumentError) as err:
        gym.make("miga/Minimal-v0", obs_type="state", **kwargs)
    text = str(err.value)
    assert re.fullmatch(message + ".*", text), text
    assert "\n" not in text
    # the classes a caller catches: ValueError (a bad value) and the package's own base class
    assert isinstance(err.value, ValueError) and isinstance(err.value, MigaEnvError)


@pytest.mark.parametrize(
    ("kwargs", "substeps"),
    [
        ({"control_freq": 25}, 20),
        ({"control_freq": 10, "timestep": 0.001}, 100),
        ({"control_freq": 500 / 3}, 3),  # 1/timestep over a whole number of steps
        ({"control_freq": np.float32(20), "timestep": np.float32(0.002), "settle_steps": np.int64(0)}, 25),
    ],
)
def test_valid_values_at_and_inside_the_bounds_simulate_finite_states(kwargs, substeps):
    env = gym.make("miga/Minimal-v0", obs_type="state", **kwargs)
    try:
        u = env.unwrapped
        assert u.n_substeps == substeps
        env.reset(seed=0)
        settle = u.settle_steps
        assert u.data.time == pytest.approx(settle * substeps * float(kwargs.get("timestep", 0.002)))
        obs, *_ = env.step(np.array([0.01, 0, 0, 0, 0, 0, 1.0], np.float32))
        assert np.isfinite(obs["agent_pos"]).all() and np.isfinite(u.data.qpos).all()
    finally:
        env.close()
