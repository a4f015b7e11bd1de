"""The miga EnvConfig for the benchmark: lazy envs, the simulator's fps, depth refused, protocol seeds."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import psutil
import pytest

from lerobot_gvla.benchmark.protocol import eval_seed, get_preset
from lerobot_gvla.env_config import MigaEnvConfig, MigaEnvConfigError


def _children() -> int:
    """Processes below this one, without multiprocessing's own helpers (forkserver, resource tracker)."""
    me = psutil.Process()
    helpers = {c.pid for c in me.children() if "multiprocessing" in " ".join(c.cmdline())}
    return sum(c.pid not in helpers for c in me.children(recursive=True))


def test_task_all_env_set_starts_no_worker_until_used():
    p = get_preset("paper_sim")
    cfg = MigaEnvConfig(
        task="all", platforms=list(p.platforms), grippers=p.resolved_grippers(), image_size=32
    )
    before = _children()
    envs = cfg.create_envs(n_envs=2, use_async_envs=True)
    assert len(envs) == len(cfg.cells()) > 100
    assert _children() == before  # no worker process for any of the cells yet
    group = next(iter(envs))
    vec = envs[group][0]
    try:
        obs, _ = vec.reset(seed=[1000, 1001])
        assert obs["agent_pos"].shape == (2, 8)
        assert _children() == before + 2  # this cell's two workers, no other cell's
    finally:
        vec.close()
    assert _children() == before  # closed: its workers are gone


def test_fps_is_the_simulators_control_rate():
    import miga_envs  # noqa: F401

    cfg = MigaEnvConfig(task="Minimal", obs_type="state")
    env = gym.make("miga/Minimal-v0", obs_type="state")
    try:
        assert cfg.fps == env.unwrapped.control_freq == env.unwrapped.metadata["render_fps"] == 20
    finally:
        env.close()


def test_rgbd_is_refused_with_the_reason_and_the_alternatives():
    with pytest.raises(MigaEnvConfigError, match=r"obs_type=rgbd is not supported.*--env.obs_type=rgb"):
        MigaEnvConfig(task="Minimal", obs_type="rgbd")


def test_episodes_reset_with_the_protocol_seed_of_their_cell():
    """Episode s of a cell is the raw env reset with eval_seed(cell, s), whatever the batch size."""
    import miga_envs  # noqa: F401

    cfg = MigaEnvConfig(task="Minimal", grippers=["franka_hand", "cobot_pump"], obs_type="state")
    envs = cfg.create_envs(n_envs=2)
    raw = gym.make("miga/Minimal-v0", obs_type="state", gripper="cobot_pump")
    try:
        vec = envs["Minimal__franka_panda__cobot_pump"][0]
        obs, _ = vec.reset(seed=[1000, 1001])
        for i, s in enumerate((1000, 1001)):
            ref, _ = raw.reset(seed=eval_seed("Minimal__franka_panda__cobot_pump", s))
            np.testing.assert_array_equal(obs["environment_state"][i], ref["environment_state"])
        other = envs["Minimal__franka_panda__franka_hand"][0]
        obs2, _ = other.reset(seed=[1000, 1001])
        assert not np.array_equal(obs2["environment_state"][0], obs["environment_state"][0])
        plain = MigaEnvConfig(
            task="Minimal", grippers=["cobot_pump"], obs_type="state", benchmark_seeds=False
        )
        pvec = plain.create_envs(n_envs=1)["Minimal__franka_panda__cobot_pump"][0]
        pobs, _ = pvec.reset(seed=[1000])
        ref, _ = raw.reset(seed=1000)
        np.testing.assert_array_equal(pobs["environment_state"][0], ref["environment_state"])
        pvec.close()
    finally:
        raw.close()
        for by_id in envs.values():
            by_id[0].close()
