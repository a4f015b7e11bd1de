"""Vector envs for the benchmark: created on first use, seeded by the benchmark protocol.

* :class:`LazySyncVectorEnv` is LeRobot's own lazy vector env (``_LazyAsyncVectorEnv``, what its
  LIBERO config uses) building a ``SyncVectorEnv`` instead of worker processes: lerobot-eval's
  batch size 1 (and any ``--eval.use_async_envs=false`` run) then also holds only the envs of the
  cell being evaluated.
* :func:`make_lazy_vector_env` picks that class or LeRobot's ``_LazyAsyncVectorEnv``; either
  holds only env *factories* until lerobot-eval first resets it, and lerobot-eval closes each
  cell's env before starting the next, so ``--env.task=all`` over every arm and gripper keeps at
  most one cell's envs (and worker processes) alive at a time.
* :class:`BenchmarkSeeds` maps the reset seed lerobot-eval gives an episode to the protocol's
  evaluation seed of the cell (:func:`lerobot_gvla.benchmark.protocol.eval_seed`).
"""

from __future__ import annotations

import zlib
from collections.abc import Callable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from lerobot.envs.utils import _LazyAsyncVectorEnv, freeze_after_episode_end

from .protocol import eval_seed


class BenchmarkSeeds(gym.Wrapper):
    """Reset with ``eval_seed(cell, seed)`` instead of ``seed`` (``None`` stays ``None``).

    ``last_seed`` is the seed of the latest seeded reset (the one the episode really used);
    ``episode_log`` lists ``(seed, digest, steps)`` for every finished episode, where ``digest`` is
    a CRC-32 of the episode's ``agent_pos`` trajectory (a fingerprint of what the policy did).
    """

    def __init__(self, env: gym.Env, cell: str) -> None:
        super().__init__(env)
        self.cell = cell
        self.last_seed: int | None = None
        self.episode_log: list[tuple[int | None, int, int]] = []
        self._digest = 0
        self._steps = 0

    def _fold(self, obs: dict) -> None:
        state = obs.get("agent_pos") if isinstance(obs, dict) else None
        if state is not None:
            self._digest = zlib.crc32(np.ascontiguousarray(state, dtype=np.float32).tobytes(), self._digest)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        if seed is not None:
            seed = eval_seed(self.cell, seed)
            self.last_seed = seed
        obs, info = self.env.reset(seed=seed, options=options)
        self._digest, self._steps = 0, 0
        self._fold(obs)
        return obs, info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        self._steps += 1
        self._fold(obs)
        if terminated or truncated:
            self.episode_log.append((self.last_seed, self._digest, self._steps))
        return obs, reward, terminated, truncated, info


class LazySyncVectorEnv(_LazyAsyncVectorEnv):
    """LeRobot's lazy vector env, building a ``SyncVectorEnv`` (same autoreset and freezing)."""

    def _ensure(self) -> None:
        if self._env is None:
            self._env = gym.vector.SyncVectorEnv(
                [freeze_after_episode_end(fn) for fn in self._env_fns],
                autoreset_mode=gym.vector.AutoresetMode.NEXT_STEP,
            )

    @property
    def envs(self) -> list[gym.Env]:
        """The sub-envs (creates them), as ``SyncVectorEnv.envs``."""
        self._ensure()
        return self._env.envs

    def render(self) -> Any:
        self._ensure()
        return self._env.render()


def make_lazy_vector_env(
    env_fns: Sequence[Callable[[], gym.Env]],
    use_async: bool,
    spaces: tuple[gym.Space, gym.Space, dict] | None = None,
) -> _LazyAsyncVectorEnv:
    """A lazy vector env over ``env_fns``: worker processes (``use_async``) or in-process envs.

    ``spaces`` = (observation space, action space, metadata) of one env; without it one env is
    built (in this process) and closed to read them.
    """
    cls = _LazyAsyncVectorEnv if use_async else LazySyncVectorEnv
    obs, act, meta = spaces if spaces is not None else (None, None, None)
    return cls(list(env_fns), obs, act, meta)
