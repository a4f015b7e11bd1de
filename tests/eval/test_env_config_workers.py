"""``MigaEnvConfig.create_envs(use_async_envs=True)`` (what lerobot-eval builds) starts its worker
processes with a start method that never forks this process, and they run after this process has
rendered (the case where a plain fork of Mesa's EGL state used to hang)."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import miga_envs  # noqa: F401  (registers the miga/* ids)
from lerobot_gvla.env_config import MigaEnvConfig, MigaEnvConfigError


def test_async_cell_workers_start_without_forking_a_rendering_process():
    parent = gym.make("miga/Minimal-v0", obs_type="rgb", image_size=32)
    parent.reset(seed=0)  # this process now holds an EGL context, as a lerobot-eval parent may
    cfg = MigaEnvConfig(task="Minimal", image_size=32, benchmark_seeds=False, async_min_envs=1)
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


_INHERIT_PROBE = """
import multiprocessing, sys
from multiprocessing import forkserver
from lerobot_gvla.benchmark.envs import WORKER_MODULES
from lerobot_gvla.env_config import MigaEnvConfig

preload = sys.argv[1] == "true"
cfg = MigaEnvConfig(
    task="Minimal", obs_type="state", benchmark_seeds=False, preload_worker_modules=preload, async_min_envs=1
)
cfg.create_envs(n_envs=2, use_async_envs=True)  # lazy: no worker yet, the forkserver is not running
listed = all(m in forkserver._forkserver._preload_modules for m in WORKER_MODULES)
probe = "[m in __import__('sys').modules for m in ('lerobot_gvla.env_config', 'lerobot_gvla.modeling_gvla')]"
with multiprocessing.get_context("forkserver").Pool(1) as pool:  # a worker as LeRobot starts them
    inherited = pool.apply(eval, (probe,))
print(listed, *inherited)
"""


def test_workers_inherit_the_env_code_from_the_forkserver():
    """With the preload a worker starts with the env code already imported (it no longer imports
    torch and LeRobot for every cell), and only with what was preloaded."""
    import subprocess
    import sys

    def probe(preload: str) -> list[str]:
        out = subprocess.run(
            [sys.executable, "-c", _INHERIT_PROBE, preload], capture_output=True, text=True, timeout=300
        )
        assert out.returncode == 0, out.stderr[-2000:]
        return out.stdout.split()

    # listed in the forkserver's preload; env_config inherited; a module nobody preloads is not there
    assert probe("true") == ["True", "True", "False"]


def test_a_small_batch_runs_in_process_unless_workers_are_asked_for():
    from lerobot.envs.utils import _LazyAsyncVectorEnv

    from lerobot_gvla.benchmark.envs import LazySyncVectorEnv

    for n_envs, min_envs, expected in [
        (2, 4, LazySyncVectorEnv),
        (4, 4, _LazyAsyncVectorEnv),
        (2, 1, _LazyAsyncVectorEnv),
    ]:
        cfg = MigaEnvConfig(task="Minimal", obs_type="state", benchmark_seeds=False, async_min_envs=min_envs)
        (cell,) = cfg.create_envs(n_envs=n_envs, use_async_envs=True).values()
        assert type(cell[0]) is expected, (n_envs, min_envs)
        cell[0].close()
    (cell,) = (
        MigaEnvConfig(task="Minimal", obs_type="state").create_envs(n_envs=8, use_async_envs=False).values()
    )
    assert type(cell[0]) is LazySyncVectorEnv  # use_async_envs=false is never overridden
    cell[0].close()
    with pytest.raises(MigaEnvConfigError, match=r"--env.async_min_envs=0: give 1 or more"):
        MigaEnvConfig(task="Minimal", async_min_envs=0)
