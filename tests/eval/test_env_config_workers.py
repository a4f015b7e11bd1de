"""``MigaEnvConfig.create_envs(use_async_envs=True)`` (what lerobot-eval builds) starts its worker
processes with a start method that never forks this process, and they run after this process has
rendered (the case where a plain fork of Mesa's EGL state used to hang)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

import miga_envs  # noqa: F401  (registers the miga/* ids)
from lerobot_gvla.env_config import MigaEnvConfig


def test_async_cell_workers_start_without_forking_a_rendering_process():
    parent = gym.make("miga/Minimal-v0", obs_type="rgb", image_size=32)
    parent.reset(seed=0)  # this process now holds an EGL context, as a lerobot-eval parent may
    cfg = MigaEnvConfig(task="Minimal", image_size=32, benchmark_seeds=False)
    (cell,) = cfg.create_envs(n_envs=2, use_async_envs=True).values()
    vec = cell[0]
    try:
        obs, _ = vec.reset(seed=[0, 1])
        methods = {p._start_method for p in vec._env.processes}  # the AsyncVectorEnv's workers
        assert methods <= {"forkserver", "spawn"}, methods
        assert obs["pixels"]["front"].shape == (2, 32, 32, 3) and np.asarray(obs["agent_pos"]).shape == (2, 8)
        obs, *_ = vec.step(np.zeros((2, 7), np.float32))
        assert obs["pixels"]["wrist"].shape == (2, 32, 32, 3)
    finally:
        vec.close()
        parent.close()
