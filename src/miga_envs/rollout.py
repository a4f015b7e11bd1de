"""Expert rollouts: the one loop that plays a scripted expert in a MiGA environment.

Benches, tests, the frame strips and the dataset source all play episodes the same way: reset
the env with a seed, build the expert with the same seed (:func:`miga_envs.make_expert`), then
``action = expert.act(obs)``, ``env.step(action)`` until the env terminates (success), truncates
(time limit, unstable physics) or the step limit is reached::

    import gymnasium as gym
    from miga_envs.rollout import run_expert_episode

    env = gym.make("miga/FlatCase-v0", platform="ur10", gripper="robotiq_2f85", obs_type="state")
    ep = run_expert_episode(env, seed=3)
    ep.success, ep.steps, ep.info["lift"], ep.segments   # ("approach", "push_to_edge", ...)

Two layers:

- :func:`run_expert_episode` (reset, expert, play to the end) returns an :class:`ExpertEpisode`:
  ``success`` (the rule held on some step), ``steps``, ``info`` (the last step's), ``substeps``
  (the expert's label of every step), ``strategy``, the ``expert``, and on request the
  ``frames`` (``frames=True``: ``env.render()``; ``render_fn=f(env)``: any camera), the
  ``actions`` and the ``observations``;
- :func:`expert_transitions` plays an expert already made on an env already reset and yields
  one :class:`Transition` per control step (for a caller that records or stops as it goes,
  e.g. the dataset writer): ``action_filter`` may change the action played (an injected
  failure), ``before_step`` records whatever must be read before the step runs.

Stopping: after a step that ``terminated`` or ``truncated``; with ``stop_when_done=True`` also
once the expert has finished every phase (``expert.done``); and after ``max_steps`` steps
(default: the task's ``max_episode_steps``, the time limit ``gymnasium.make`` adds).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

from miga_envs.errors import MigaEnvError

#: ``action_filter(action, substep) -> (action, substep)``: what is played and how it is labelled
ActionFilter = Callable[[np.ndarray, str], tuple[np.ndarray, str]]


@dataclass
class Transition:
    """One control step of an expert rollout.

    ``obs`` is the observation the expert acted on, ``action`` what was played (after any
    ``action_filter``), ``substep`` its label; ``next_obs``, ``reward``, ``terminated``,
    ``truncated`` and ``info`` are what ``env.step(action)`` returned; ``before`` is the value
    ``before_step()`` returned just before the step (``None`` without one).
    """

    index: int
    obs: dict
    action: np.ndarray
    substep: str
    next_obs: dict
    reward: float
    terminated: bool
    truncated: bool
    info: dict
    before: Any = None


@dataclass
class ExpertEpisode:
    """The result of :func:`run_expert_episode`.

    ``frames`` (``steps + 1`` images: after the reset, then after every step) and
    ``observations`` (``steps + 1``: the reset's, then every step's) exist only when asked for;
    ``actions`` is a float32 ``(steps, action_dim)`` array when asked for; otherwise they are ``None``.
    """

    success: bool
    steps: int
    info: dict
    reset_info: dict
    substeps: list[str]
    strategy: str
    expert: Any
    terminated: bool = False
    truncated: bool = False
    frames: list[np.ndarray] | None = None
    actions: np.ndarray | None = None
    observations: list[dict] | None = None
    successes: list[bool] = field(default_factory=list)

    @property
    def unstable(self) -> bool:
        """Whether the physics became unstable (the env truncated with ``info["sim_unstable"]``)."""
        return bool(self.info.get("sim_unstable", False))

    @property
    def segments(self) -> list[str]:
        """The sub-step labels in the order played, consecutive repeats merged."""
        out: list[str] = []
        for s in self.substeps:
            if not out or out[-1] != s:
                out.append(s)
        return out

    def segment_ends(self) -> list[tuple[str, int]]:
        """``(label, step)`` per segment: the step count after its last step (index into
        ``frames``: ``frames[step]`` is the segment's last frame)."""
        out: list[tuple[str, int]] = []
        for k, s in enumerate(self.substeps):
            if out and out[-1][0] == s:
                out[-1] = (s, k + 1)
            else:
                out.append((s, k + 1))
        return out


def episode_limit(env: Any) -> int:
    """The task's step limit (``max_episode_steps``) of a MiGA env, wrapped or not."""
    return int(_miga(env).task_def.max_episode_steps)


def _miga(env: Any):
    from miga_envs.env import MigaEnv

    u = env.unwrapped if isinstance(env, gym.Env) else env
    if not isinstance(u, MigaEnv):
        raise MigaEnvError(f"an expert rollout needs a miga_envs environment, got {type(u).__name__}")
    return u


def expert_transitions(
    env: Any,
    expert: Any,
    obs: dict,
    *,
    max_steps: int | None = None,
    stop_when_done: bool = False,
    action_filter: ActionFilter | None = None,
    before_step: Callable[[], Any] | None = None,
) -> Iterator[Transition]:
    """Play ``expert`` from ``obs`` (the env was just reset); one :class:`Transition` per step.

    Ends after a terminated or truncated step, after ``max_steps`` steps (default: the task's
    ``max_episode_steps``) and, with ``stop_when_done``, after the step on which the expert
    reports ``done``. The caller may stop iterating at any point.
    """
    limit = episode_limit(env) if max_steps is None else int(max_steps)
    if limit < 0:
        raise MigaEnvError(f"max_steps must be >= 0, got {max_steps!r}")
    for k in range(limit):
        action = np.asarray(expert.act(obs), dtype=np.float32)
        substep = str(expert.substep)
        if action_filter is not None:
            action, substep = action_filter(action, substep)
        before = before_step() if before_step is not None else None
        next_obs, reward, terminated, truncated, info = env.step(action)
        yield Transition(
            k, obs, action, substep, next_obs, float(reward), bool(terminated), bool(truncated), info, before
        )
        if terminated or truncated or (stop_when_done and expert.done):
            return
        obs = next_obs


def run_expert_episode(
    env: Any,
    seed: int,
    *,
    noise: float = 0.0,
    failure: str | None = None,
    strategy: str | None = None,
    max_steps: int | None = None,
    stop_when_done: bool = False,
    frames: bool = False,
    render_fn: Callable[[Any], np.ndarray] | None = None,
    actions: bool = False,
    observations: bool = False,
) -> ExpertEpisode:
    """One seeded expert episode: ``env.reset(seed=seed)``, ``make_expert(env, noise=noise,
    seed=seed, failure=failure, strategy=strategy)``, then :func:`expert_transitions`.

    ``frames=True`` records ``env.render()`` (the env needs ``render_mode="rgb_array"``);
    ``render_fn(unwrapped_env) -> image`` records any other view instead (and implies frames).
    ``actions`` / ``observations`` record those. Errors of the expert (no strategy for the
    gripper type, bad noise or failure mode) are :class:`~miga_envs.experts.ExpertError` s.
    """
    from miga_envs.experts import make_expert

    u = _miga(env)
    if frames and render_fn is None and u.render_mode != "rgb_array":
        raise MigaEnvError(
            "frames=True records env.render(): make the env with render_mode='rgb_array', or pass render_fn"
        )
    shoot: Callable[[], np.ndarray] | None = None
    if render_fn is not None:
        shoot = lambda: np.asarray(render_fn(u))  # noqa: E731
    elif frames:
        shoot = lambda: np.asarray(env.render())  # noqa: E731
    obs, reset_info = env.reset(seed=seed)
    expert = make_expert(env, noise=noise, seed=seed, failure=failure, strategy=strategy)
    shots = [shoot()] if shoot is not None else None
    obs_log = [obs] if observations else None
    act_log: list[np.ndarray] = []
    labels: list[str] = []
    successes: list[bool] = []
    info, terminated, truncated = reset_info, False, False
    for t in expert_transitions(env, expert, obs, max_steps=max_steps, stop_when_done=stop_when_done):
        labels.append(t.substep)
        successes.append(bool(t.info.get("is_success", False)))
        info, terminated, truncated = t.info, t.terminated, t.truncated
        if actions:
            act_log.append(t.action)
        if obs_log is not None:
            obs_log.append(t.next_obs)
        if shots is not None:
            shots.append(shoot())
    return ExpertEpisode(
        success=any(successes),
        steps=len(labels),
        info=info,
        reset_info=reset_info,
        substeps=labels,
        strategy=str(expert.strategy),
        expert=expert,
        terminated=terminated,
        truncated=truncated,
        frames=shots,
        actions=(
            np.asarray(act_log, dtype=np.float32).reshape(len(act_log), u.action_space.shape[0])
            if actions
            else None
        ),
        observations=obs_log,
        successes=successes,
    )
