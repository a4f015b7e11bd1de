"""Shared helpers for the task-suite and expert tests (flat, stacked, constrained, semantic,
framework). Test modules import them from ``tasks_testlib`` (``conftest`` is a name every test folder
has, so no test imports it by name)."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco
import numpy as np

from miga_envs.rollout import run_expert_episode
from miga_taxonomy import default_taxonomy

PLATFORMS = ("franka_panda", "ur10", "ur5", "xarm7")
#: one gripper instance per type, used by the default (fast) runs
ONE_PER_TYPE = {
    "parallel_jaw": "franka_hand",
    "three_finger": "robotiq_3f",
    "soft": "soft_2f",
    "suction": "ur10_suction_cup",
    "dexterous": "inspire_hand",
}


def make_env(task: str, gripper: str = "franka_hand", platform: str = "franka_panda", **kwargs):
    from miga_envs.env import MigaEnv

    kwargs.setdefault("obs_type", "state")
    return MigaEnv(task=task, platform=platform, gripper=gripper, **kwargs)


def instances_of(gtype: str) -> list[str]:
    from miga_envs.grippers import GRIPPERS

    tax = default_taxonomy()
    return [n for n in tax.instance_names if tax.type_of(n) == gtype and n in GRIPPERS]


def run_expert(env, seed: int, **expert_kwargs) -> tuple[bool, dict, list[str]]:
    """One seeded expert episode (:func:`miga_envs.rollout.run_expert_episode`, ``expert_kwargs``
    go to ``make_expert``); returns (success at any step, last info, sub-step labels in order)."""
    ep = run_expert_episode(env, seed, **expert_kwargs)
    return ep.success, ep.info, ep.segments


def warnings_of(data: mujoco.MjData) -> dict[str, int]:
    return {mujoco.mjtWarning(i).name: int(w.number) for i, w in enumerate(data.warning) if w.number > 0}


def random_actions_check(env, seconds: float = 2.0, seed: int = 3) -> None:
    """Random actions (diving toward the table, then rising): no MuJoCo warning, no NaN."""
    from miga_envs.control import ACTION_HIGH

    d = env.data
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    n = round(seconds * env.control_freq)
    for k in range(n):
        a = rng.uniform(-1, 1, 7) * ACTION_HIGH
        a[2] = -0.04 if k < n // 2 else 0.03
        obs, *_ = env.step(a)
        assert np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel)), f"NaN at step {k}"
        assert np.all(np.isfinite(obs["environment_state"]))
    assert not warnings_of(d), f"MuJoCo warnings: {warnings_of(d)}"


def evaluate_step(env) -> dict:
    """Evaluate the task's rule as one more control step on a constructed state: the clock moves
    one control period first (the lift-and-hold streak counts only when ``data.time`` moved)."""
    env.data.time += env.control_dt
    return env.task_def.evaluate(env.model, env.data)
