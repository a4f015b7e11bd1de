"""The shared expert rollout (miga_envs.rollout), the env's step counter and its contact signal."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from tasks_testlib import make_env

import miga_envs
from miga_envs.env import CONTACT_INFO_KEYS
from miga_envs.errors import MigaEnvError
from miga_envs.rollout import expert_transitions, run_expert_episode


def _hand_loop(env, seed: int) -> tuple[list[np.ndarray], list[str], list[bool]]:
    """The loop every caller wrote by hand before the helper existed."""
    obs, _ = env.reset(seed=seed)
    expert = miga_envs.make_expert(env, seed=seed)
    actions, labels, ok = [], [], []
    for _ in range(env.task_def.max_episode_steps):
        a = expert.act(obs)
        actions.append(a)
        labels.append(expert.substep)
        obs, _, terminated, truncated, info = env.step(a)
        ok.append(bool(info["is_success"]))
        if terminated or truncated:
            break
    return actions, labels, ok


@pytest.mark.parametrize("gripper", ["franka_hand", "cobot_pump"])
def test_episode_is_the_hand_written_loop(gripper):
    env = make_env("Minimal", gripper)
    actions, labels, ok = _hand_loop(env, 2)
    ep = run_expert_episode(env, 2, actions=True, observations=True)
    assert ep.steps == len(labels) and ep.substeps == labels and ep.success == any(ok) is True
    np.testing.assert_array_equal(ep.actions, np.asarray(actions))
    assert ep.terminated and not ep.truncated and not ep.unstable
    assert len(ep.observations) == ep.steps + 1 and ep.info["is_success"]
    assert ep.segments == ["approach", "descend", "grasp", "lift"]
    assert [k for _, k in ep.segment_ends()][-1] == ep.steps
    assert ep.strategy == ("suction_top" if gripper == "cobot_pump" else "pinch_top")


def test_gym_made_env_and_bench_agree():
    """A gym.make env (TimeLimit) gives the same episode as the raw env."""
    wrapped = gym.make("miga/Minimal-v0", gripper="franka_hand", obs_type="state")
    a = run_expert_episode(wrapped, 1)
    b = run_expert_episode(make_env("Minimal"), 1)
    assert (a.steps, a.substeps, a.success) == (b.steps, b.substeps, b.success)
    wrapped.close()


def test_step_limits_and_done():
    env = make_env("Minimal", terminate_on_success=False)
    short = run_expert_episode(env, 0, max_steps=5)
    assert short.steps == 5 and not short.success and not short.terminated
    full = run_expert_episode(env, 0)  # runs to the time limit: the expert holds when done
    assert full.steps == env.task_def.max_episode_steps and full.success
    done = run_expert_episode(env, 0, stop_when_done=True)
    assert done.success and done.steps < full.steps and done.expert.done
    with pytest.raises(MigaEnvError, match="max_steps"):
        run_expert_episode(env, 0, max_steps=-1)


def test_frames_and_clear_errors():
    env = make_env("Minimal")
    calls = []
    ep = run_expert_episode(env, 0, render_fn=lambda u: calls.append(u.elapsed_steps) or np.zeros((2, 2, 3)))
    assert len(ep.frames) == ep.steps + 1 and calls == list(range(ep.steps + 1))
    with pytest.raises(MigaEnvError, match="render_mode='rgb_array'"):
        run_expert_episode(env, 0, frames=True)
    rendered = run_expert_episode(make_env("Minimal", image_size=32, render_mode="rgb_array"), 0, frames=True)
    assert rendered.frames[0].shape == (32, 32, 3) and len(rendered.frames) == rendered.steps + 1
    with pytest.raises(MigaEnvError, match="needs a miga_envs environment"):
        run_expert_episode(gym.make("CartPole-v1"), 0)


def test_transitions_filter_the_action_and_record_before_the_step():
    env = make_env("Minimal")
    obs, _ = env.reset(seed=0)
    expert = miga_envs.make_expert(env, seed=0)

    def never_close(action, substep):
        action = action.copy()
        action[6] = -1.0
        return action, "injected_drop" if substep == "grasp" else substep

    seen = []
    steps = list(
        expert_transitions(
            env, expert, obs, max_steps=60, action_filter=never_close, before_step=lambda: env.elapsed_steps
        )
    )
    for t in steps:
        seen.append(t.substep)
        assert t.action[6] == -1.0 and t.before == t.index
    assert len(steps) == 60 and "injected_drop" in seen and not any(t.info["is_success"] for t in steps)
    assert steps[0].obs is obs and steps[1].obs is steps[0].next_obs


def test_elapsed_steps_is_public_and_read_only():
    env = make_env("Minimal")
    env.reset(seed=0)
    assert env.elapsed_steps == 0
    env.step(np.zeros(7))
    env.step(np.zeros(7))
    assert env.elapsed_steps == 2
    with pytest.raises(AttributeError):
        env.elapsed_steps = 0  # type: ignore[misc]
    env.reset(seed=1)
    assert env.elapsed_steps == 0


@pytest.mark.parametrize("gripper", ["franka_hand", "cobot_pump"])
def test_contact_signal_matches_the_gripper(gripper):
    """``gripper_contact`` / ``suction_sealed`` are what the gripper and the task's contact query say."""
    from miga_envs.grippers import SuctionCup

    env = make_env("Minimal", gripper)
    assert env.target_object == "box"
    obs, info = env.reset(seed=0)
    assert {k: info[k] for k in CONTACT_INFO_KEYS} == {"gripper_contact": False, "suction_sealed": False}
    expert = miga_envs.make_expert(env, seed=0)
    body = env.task_def.objects["box"].body_id
    contact = sealed = 0
    for t in expert_transitions(env, expert, obs):
        is_cup = isinstance(env.gripper, SuctionCup)
        want_sealed = is_cup and env.gripper.suction_on(env.data) and env.gripper.seal(env.data, body) >= 0.5
        assert t.info["suction_sealed"] is bool(want_sealed)
        touch = env.task_def.gripper_touches(env.data, body)
        assert t.info["gripper_contact"] is bool(touch or want_sealed)
        contact += t.info["gripper_contact"]
        sealed += t.info["suction_sealed"]
    assert t.info["is_success"] and t.info["gripper_contact"] and contact > 5
    assert (sealed > 5) if gripper == "cobot_pump" else sealed == 0
