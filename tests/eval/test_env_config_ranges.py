"""Numeric ``--env.*`` values of the ``miga`` env are checked when the config is built.

``--env.episode_length=0`` used to mean "each task's own limit" (200 steps) without a word,
``--env.episode_length=-5`` and ``--env.image_size=100000`` ended in tracebacks when the first env
was built. Now each is one line at config time naming the flag and the valid range, before the
taxonomy or any task is read; through draccus (as lerobot-eval parses ``--env.*``) that line is the
end of the error LeRobot prints.
"""

from __future__ import annotations

import draccus
import pytest
from draccus.utils import ParsingError
from lerobot.configs.eval import EvalPipelineConfig

from lerobot_gvla import (
    env_config,
    register,  # noqa: F401  (the miga env type and the CLI hooks, as LeRobot loads them)
)
from lerobot_gvla.env_config import EPISODE_LENGTH_MAX, IMAGE_SIZE_MAX, MigaEnvConfig, MigaEnvConfigError

LENGTH_RANGE = (
    rf"must be an integer in \[1, {EPISODE_LENGTH_MAX}\] \(control steps after which an episode is cut "
    r"short\), or unset \(each task's own step limit\)"
)
SIZE_RANGE = rf"must be an integer in \[16, {IMAGE_SIZE_MAX}\] \(pixels per side of the square camera images"

BAD = {
    "zero episode_length": ({"episode_length": 0}, rf"--env\.episode_length=0: {LENGTH_RANGE}"),
    "negative episode_length": ({"episode_length": -5}, rf"--env\.episode_length=-5: {LENGTH_RANGE}"),
    "huge episode_length": ({"episode_length": 10**9}, rf"--env\.episode_length=1000000000: {LENGTH_RANGE}"),
    "bool episode_length": ({"episode_length": True}, rf"--env\.episode_length=True: {LENGTH_RANGE}"),
    "huge image_size": ({"image_size": 100000}, rf"--env\.image_size=100000: {SIZE_RANGE}"),
    "image_size above the memory bound": ({"image_size": 1024}, rf"--env\.image_size=1024: {SIZE_RANGE}"),
    "tiny image_size": ({"image_size": 8}, rf"--env\.image_size=8: {SIZE_RANGE}"),
    "zero fps": ({"fps": 0}, r"--env\.fps=0: must be an integer >= 1 \(e\.g\. 20"),
    "zero max_parallel_tasks": (
        {"max_parallel_tasks": 0},
        r"--env\.max_parallel_tasks=0: must be an integer >= 1",
    ),
    "unknown render_mode": ({"render_mode": "human"}, r"--env\.render_mode='human': must be rgb_array"),
}


@pytest.fixture
def no_taxonomy(monkeypatch):
    """Reading the taxonomy (the first step towards tasks and envs) fails loudly: a bad number is
    refused before it."""

    def default_taxonomy():
        raise AssertionError("the taxonomy was read before the numbers were checked")

    monkeypatch.setattr(env_config, "default_taxonomy", default_taxonomy)


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_value_is_one_line_naming_the_flag_and_its_range(case, no_taxonomy):
    kwargs, message = BAD[case]
    with pytest.raises(MigaEnvConfigError, match=f"^{message}") as err:
        MigaEnvConfig(task="Minimal", **kwargs)
    assert "\n" not in str(err.value)


@pytest.mark.parametrize(
    "flag", ["--env.episode_length=0", "--env.episode_length=-5", "--env.image_size=100000"]
)
def test_draccus_parse_like_lerobot_eval_ends_with_the_line(flag):
    """What lerobot-eval does with its arguments (``draccus.parse`` of ``EvalPipelineConfig``): the
    error LeRobot prints ends with the config's line (the CLI hooks print that root as ``error: ...``)."""
    with pytest.raises(ParsingError) as err:
        draccus.parse(EvalPipelineConfig, args=["--env.type=miga", "--env.task=Minimal", flag])
    last = str(err.value).splitlines()[-1]
    assert f"MigaEnvConfig using the given arguments: {flag}: must be an integer in [" in last, last[-300:]
    assert isinstance(err.value.__cause__, MigaEnvConfigError)  # the root the one-line printer shows


def test_valid_bounds_are_accepted():
    for kwargs in (
        {"episode_length": 1},
        {"episode_length": EPISODE_LENGTH_MAX},
        {"image_size": IMAGE_SIZE_MAX},
    ):
        cfg = MigaEnvConfig(task="Minimal", **kwargs)
        assert {k: getattr(cfg, k) for k in kwargs} == kwargs
    assert MigaEnvConfig(task="Minimal", image_size=16).features["pixels/front"].shape == (16, 16, 3)
