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
  evaluation seed of the cell (:func:`lerobot_gvla.benchmark.protocol.eval_seed`), and keeps a
  :class:`RolloutTrace` of every episode: what the policy did, read from the task's ``info``
  parts, the env's contact signal (``info["suction_sealed"]``) and the gripper's contact geoms
  on the task's object.
"""

from __future__ import annotations

import zlib
from collections.abc import Callable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from lerobot.envs.utils import _LazyAsyncVectorEnv, freeze_after_episode_end

from .protocol import eval_seed

#: a pinch's closing axis counts as vertical when it is more than 45 degrees out of the table plane
VERTICAL_AXIS_SIN = float(np.sin(np.radians(45.0)))
#: the env's per-step contact signal (``miga_envs.env.CONTACT_INFO_KEYS``): reported by the trace
#: through :func:`contact_mode`, not as task parts
CONTACT_INFO_KEYS = ("gripper_contact", "suction_sealed")


def target_body(env: gym.Env) -> int | None:
    """Body id of the object a miga task's success rule is about (``env.unwrapped.target_object``:
    its ``target``, else its only object); ``None`` for a task with neither."""
    u = env.unwrapped
    name = u.target_object
    return None if name is None else int(u.task_def.objects[name].body_id)


def contact_mode(env: gym.Env, body_id: int, info: dict) -> dict[str, Any]:
    """How the gripper holds body ``body_id`` (the env's target, whose ``info`` this step's is):
    the strategy label and its contacts.

    ``strategy``: ``suction`` (``info["suction_sealed"]``: vacuum on and at least half of the
    cup's lip sealed on the body),
    ``pinch`` (contacts from two gripper bodies, e.g. two jaws; ``closing_axis`` ``vertical`` or
    ``horizontal``: the line between the two contact groups against the table plane),
    ``envelop`` (contacts from three or more gripper bodies: fingers around it, a hand's power
    grasp), ``single_contact`` (one gripper body: pushed, balanced or scooped) or ``none``.
    ``contact_bodies`` / ``contact_geoms`` count the gripper's bodies and geoms touching it.
    """
    u = env.unwrapped
    model, data = u.model, u.data
    geoms = sorted(u.gripper.touching_geoms(data, body_id))
    by_body: dict[int, list[int]] = {}
    for g in geoms:
        by_body.setdefault(int(model.geom_bodyid[g]), []).append(g)
    out: dict[str, Any] = {"contact_bodies": len(by_body), "contact_geoms": len(geoms), "closing_axis": None}
    if info["suction_sealed"]:
        out["strategy"] = "suction"
    elif len(by_body) >= 3:
        out["strategy"] = "envelop"
    elif len(by_body) == 2:
        a, b = (np.mean([data.geom_xpos[g] for g in gs], axis=0) for gs in by_body.values())
        axis = b - a
        norm = float(np.linalg.norm(axis))
        vertical = norm > 0 and abs(float(axis[2])) / norm > VERTICAL_AXIS_SIN
        out["strategy"], out["closing_axis"] = "pinch", "vertical" if vertical else "horizontal"
    else:
        out["strategy"] = "single_contact" if by_body else "none"
    return out


def _order(item: tuple[str, int]) -> tuple[int, bool]:
    """First-reached order; on one step ``is_success`` comes after the parts that made it."""
    return item[1], item[0] == "is_success"


class RolloutTrace:
    """What one episode of a miga env did, from the task's ``info`` and the gripper's contacts.

    ``as_dict()`` (JSON-ready):

    * ``steps``: control steps of the episode;
    * ``reached``: ``[part, step]`` for each boolean ``info`` part that was False at the reset and
      became True, in the order first reached (``is_success`` last among the parts of its step),
      e.g. ``held`` (the gripper first touched the object: the task's hold rule), ``lifted``,
      ``is_success``; task parts such as ``in_slot`` or ``rim_contact`` too;
    * ``lost``: ``[part, step]`` for each boolean part that was True at the reset and became False
      (a constraint broken: ``not_dropped``, ``upright``, ...; ``constraint_ok``);
    * ``max_lift`` (m above the object's rest height), ``max_held_steps`` (longest lifted-and-held
      streak) and ``hold_steps`` (the streak success needs; None where the task has none);
    * ``strategy``: the gripper's contact mode (:func:`contact_mode`) on the first step the
      object was lifted while held, None if it never was; ``lift_contact``: that step's
      ``step``, ``closing_axis``, ``contact_bodies`` and ``contact_geoms``;
      ``slide_before_lift``: how far (m) the object moved in the table plane from its reset
      position before that step (a push or a slide before the grasp).
    """

    def __init__(self, env: gym.Env, info: dict) -> None:
        self.env = env
        self.body = target_body(env)
        self.start = self._bools(info)
        self.steps = 0
        self.reached: dict[str, int] = {}
        self.lost: dict[str, int] = {}
        self.max_lift = float(info.get("lift", 0.0) or 0.0)
        self.max_held = int(info.get("held_steps", 0) or 0)
        self.hold_steps = info.get("hold_steps")
        self.lift_contact: dict[str, Any] | None = None
        self.start_xy = self._xy()
        self.slide = 0.0

    @staticmethod
    def _bools(info: dict) -> dict[str, bool]:
        """The boolean task parts of ``info`` (the env's contact signal is not one)."""
        return {
            k: bool(v)
            for k, v in info.items()
            if isinstance(v, bool | np.bool_) and k not in CONTACT_INFO_KEYS
        }

    def _xy(self) -> np.ndarray | None:
        return (
            None if self.body is None else np.array(self.env.unwrapped.data.xpos[self.body][:2], dtype=float)
        )

    def step(self, info: dict) -> None:
        self.steps += 1
        for k, v in self._bools(info).items():
            was = self.start.get(k)
            if v and was is False and k not in self.reached:
                self.reached[k] = self.steps
            elif not v and was is True and k not in self.lost:
                self.lost[k] = self.steps
        self.max_lift = max(self.max_lift, float(info.get("lift", 0.0) or 0.0))
        self.max_held = max(self.max_held, int(info.get("held_steps", 0) or 0))
        if self.lift_contact is None and self.body is not None and info.get("lifted") and info.get("held"):
            self.lift_contact = {"step": self.steps, **contact_mode(self.env, self.body, info)}
            self.slide = float(np.linalg.norm(self._xy() - self.start_xy))

    def as_dict(self) -> dict[str, Any]:
        """The trace as plain JSON types (see the class docstring)."""
        mode = dict(self.lift_contact or {})
        strategy = mode.pop("strategy", None)
        return {
            "steps": self.steps,
            "reached": [[k, s] for k, s in sorted(self.reached.items(), key=_order)],
            "lost": [[k, s] for k, s in sorted(self.lost.items(), key=lambda kv: kv[1])],
            "max_lift": round(self.max_lift, 4),
            "max_held_steps": self.max_held,
            "hold_steps": None if self.hold_steps is None else int(self.hold_steps),
            "strategy": strategy,
            "lift_contact": mode or None,
            "slide_before_lift": round(self.slide, 4) if self.lift_contact else None,
        }


class BenchmarkSeeds(gym.Wrapper):
    """Reset with ``eval_seed(cell, seed)`` instead of ``seed`` (``None`` stays ``None``).

    ``last_seed`` is the seed of the latest seeded reset (the one the episode really used);
    ``episode_log`` lists ``(seed, digest, steps)`` for every finished episode, where ``digest`` is
    a CRC-32 of the episode's ``agent_pos`` trajectory (a fingerprint of what the policy did);
    ``episode_traces`` lists ``(seed, trace)`` for every finished episode, ``trace`` being
    :meth:`RolloutTrace.as_dict`.
    """

    def __init__(self, env: gym.Env, cell: str) -> None:
        super().__init__(env)
        self.cell = cell
        self.last_seed: int | None = None
        self.episode_log: list[tuple[int | None, int, int]] = []
        self.episode_traces: list[tuple[int | None, dict[str, Any]]] = []
        self._digest = 0
        self._steps = 0
        self._trace: RolloutTrace | None = None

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
        self._trace = RolloutTrace(self.env, info)
        return obs, info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        self._steps += 1
        self._fold(obs)
        if self._trace is not None:
            self._trace.step(info)
        if terminated or truncated:
            self.episode_log.append((self.last_seed, self._digest, self._steps))
            if self._trace is not None:
                self.episode_traces.append((self.last_seed, self._trace.as_dict()))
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


#: What an async env worker imports to unpickle its factory and build a MiGA env (torch and LeRobot
#: among them: seconds per worker). Imported once by the forkserver that forks every worker.
WORKER_MODULES = ("lerobot.envs.utils", "lerobot_gvla.env_config", "miga_envs")


def preload_worker_modules() -> bool:
    """Have multiprocessing's forkserver import :data:`WORKER_MODULES` when it starts, so that each
    worker of each cell inherits them instead of importing them again (LeRobot's lazy async vector
    env starts its workers with ``forkserver``).

    Returns False, changing nothing, when this process's forkserver already runs (its modules are
    fixed then) or the platform has none.
    """
    import multiprocessing
    from multiprocessing import forkserver

    server = getattr(forkserver, "_forkserver", None)
    if server is None or getattr(server, "_forkserver_pid", None) is not None:
        return False
    current = list(getattr(server, "_preload_modules", None) or ["__main__"])
    multiprocessing.set_forkserver_preload(current + [m for m in WORKER_MODULES if m not in current])
    return True


def make_lazy_vector_env(
    env_fns: Sequence[Callable[[], gym.Env]],
    use_async: bool,
    spaces: tuple[gym.Space, gym.Space, dict] | None = None,
    preload: bool = True,
) -> _LazyAsyncVectorEnv:
    """A lazy vector env over ``env_fns``: worker processes (``use_async``) or in-process envs.

    ``spaces`` = (observation space, action space, metadata) of one env; without it one env is
    built (in this process) and closed to read them. ``preload``: the workers' forkserver imports
    the env code once (:func:`preload_worker_modules`).
    """
    if use_async and preload:
        preload_worker_modules()
    cls = _LazyAsyncVectorEnv if use_async else LazySyncVectorEnv
    obs, act, meta = spaces if spaces is not None else (None, None, None)
    return cls(list(env_fns), obs, act, meta)
