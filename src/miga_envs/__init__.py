"""MiGA multi-gripper MuJoCo environments (gymnasium). Never imports torch or lerobot.

``import miga_envs`` registers every task as ``miga/<TaskName>-v<version>``::

    import gymnasium as gym
    import miga_envs

    env = gym.make("miga/Minimal-v0", platform="franka_panda", gripper="franka_hand",
                   image_size=128, render_mode="rgb_array")
    miga_envs.list_tasks()   # [{"name": "Minimal", "id": "miga/Minimal-v0", ...}, ...]
    gym.make("miga/FlatCase-v0", variant="novel")   # zero-shot objects (miga_envs.list_variants())
    obs, info = env.reset(seed=0)
    expert = miga_envs.make_expert(env, noise=0.0, seed=0)   # scripted demonstrations
    ep = miga_envs.run_expert_episode(env, seed=0)           # one seeded expert episode
    ep.success, ep.steps, ep.segments                        # (miga_envs.rollout)

Misuse raises a :class:`MigaEnvError` (a ``gymnasium.error.Error``): :class:`ResetNeededError`
for ``step()`` before ``reset()``, :class:`InvalidActionError` (also a ``ValueError``) for an
action that is not 7 finite real numbers; both before the simulation moves.
"""

import os as _os

# Headless rendering by default (Mesa EGL), set before anything imports mujoco.
_os.environ.setdefault("MUJOCO_GL", "egl")
_os.environ.setdefault("PYOPENGL_PLATFORM", _os.environ["MUJOCO_GL"])

from miga_envs import rendering as _rendering  # noqa: F401  (its at-fork hooks: before any fork)
from miga_envs import tasks as _tasks
from miga_envs.errors import InvalidActionError, MigaEnvError, ResetNeededError
from miga_envs.registration import get_task_class, list_tasks, list_variants, register_task
from miga_envs.rollout import expert_transitions, run_expert_episode

__all__ = [
    "InvalidActionError",
    "MigaEnv",
    "MigaEnvError",
    "ResetNeededError",
    "expert_transitions",
    "get_task_class",
    "list_tasks",
    "list_variants",
    "make_expert",
    "register_task",
    "run_expert_episode",
]


def __getattr__(name: str):
    # heavy or optional pieces load on first use
    if name == "MigaEnv":
        from miga_envs.env import MigaEnv

        return MigaEnv
    if name == "make_expert":
        from miga_envs.experts import make_expert

        return make_expert
    raise AttributeError(f"module 'miga_envs' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))


del _tasks
