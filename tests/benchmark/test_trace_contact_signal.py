"""The episode traces read the env's public contact signal: the same contact modes as the gripper's
internals gave, and the signal is not reported as a task part."""

from __future__ import annotations

import gymnasium as gym
import pytest

from lerobot_gvla.benchmark.envs import BenchmarkSeeds, contact_mode, target_body


def _mode_from_gripper_internals(env, body_id: int) -> str:
    """The suction test the traces used before ``info["suction_sealed"]`` existed."""
    g, data = env.unwrapped.gripper, env.unwrapped.data
    if hasattr(g, "suction_on") and g.suction_on(data) and g.seal(data, body_id) >= 0.5:
        return "suction"
    return "fingers"


@pytest.mark.parametrize(("task", "gripper"), [("Minimal", "cobot_pump"), ("FlatCase", "ur10_suction_cup")])
def test_contact_mode_from_info_is_the_grippers(task, gripper):
    import miga_envs

    env = BenchmarkSeeds(
        gym.make(f"miga/{task}-v0", gripper=gripper, obs_type="state"), f"{task}__x__{gripper}"
    )
    obs, info = env.reset(seed=0)
    body = target_body(env)
    expert = miga_envs.make_expert(env, seed=0)
    modes = []
    while True:
        obs, _, term, trunc, info = env.step(expert.act(obs))
        got = contact_mode(env, body, info)["strategy"]
        assert (got == "suction") == (_mode_from_gripper_internals(env, body) == "suction")
        modes.append(got)
        if term or trunc:
            break
    assert "suction" in modes and info["is_success"]
    ((_, trace),) = env.episode_traces
    assert trace["strategy"] == "suction"
    reached = [k for k, _ in trace["reached"]]
    assert (
        "gripper_contact" not in reached and "suction_sealed" not in reached and reached[-1] == "is_success"
    )
    env.close()
