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
        task="all",
        platforms=list(p.platforms),
        grippers=p.resolved_grippers(),
        image_size=32,
        async_min_envs=1,  # worker processes for this batch of 2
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


def _play(vec, seed: int, act) -> dict:
    """One episode of a one-env benchmark vector env, as lerobot-eval's rollout resets it; its trace."""
    from lerobot.envs.utils import NEW_ROLLOUT_OPTION

    vec.reset(seed=[seed], options={NEW_ROLLOUT_OPTION: True})
    while True:
        _, _, term, trunc, _ = vec.step(act()[None])
        if term[0] or trunc[0]:
            break
    ((last_seed, trace),) = vec.call("episode_traces")[0][-1:]
    assert last_seed == eval_seed(vec.envs[0].get_wrapper_attr("cell"), seed)
    return trace


def test_episode_traces_tell_the_grippers_strategy_from_the_rollout():
    """A suction cup's lift reads as suction, a parallel jaw's as a horizontal pinch; doing nothing as none."""
    from miga_envs import make_expert

    cfg = MigaEnvConfig(
        task="Minimal", grippers=["franka_hand", "cobot_pump"], obs_type="state", episode_length=60
    )
    envs = cfg.create_envs(n_envs=1, use_async_envs=False)
    traces = {}
    try:
        for cell, by_id in envs.items():
            vec = by_id[0]
            vec.reset(seed=[0])
            expert = make_expert(vec.envs[0])
            traces[cell] = _play(vec, 1000, expert.act)
            traces[cell + "/still"] = _play(vec, 1001, lambda: np.zeros(7, np.float32))
            assert len(vec.call("episode_traces")[0]) == 2  # one trace per finished episode
    finally:
        for by_id in envs.values():
            by_id[0].close()
    jaw, cup = traces["Minimal__franka_panda__franka_hand"], traces["Minimal__franka_panda__cobot_pump"]
    assert jaw["strategy"] == "pinch" and jaw["lift_contact"]["closing_axis"] == "horizontal"
    assert jaw["lift_contact"]["contact_bodies"] == 2
    assert cup["strategy"] == "suction" and cup["lift_contact"]["contact_bodies"] == 1
    assert cup["lift_contact"]["closing_axis"] is None
    for t in (jaw, cup):
        names = [name for name, _ in t["reached"]]
        assert names == ["held", "lifted", "is_success"]  # touched, then lifted, then the success rule
        steps = dict(t["reached"])
        assert steps["held"] < steps["lifted"] <= steps["is_success"] == t["steps"] < 60
        assert t["lift_contact"]["step"] == steps["lifted"] and t["max_lift"] >= 0.15
        assert t["lost"] == [] and t["slide_before_lift"] < 0.02
    for cell in envs:
        still = traces[cell + "/still"]
        assert still["steps"] == 60 and still["reached"] == [] and still["strategy"] is None
        assert still["lift_contact"] is None and abs(still["max_lift"]) < 0.005


def test_episode_traces_tell_strategies_of_one_gripper_apart():
    """FlatCase with a parallel jaw: the expert's push-to-edge side grasp (slid, vertical closing axis) vs a
    top-down pinch that never lifts the thin case; FlatBall with three fingers: an envelop."""
    from miga_envs import make_expert

    runs = {
        "push": ("FlatCase", "franka_hand", None),
        "top": ("FlatCase", "franka_hand", "pinch_top"),
        "ball": ("FlatBall", "robotiq_3f", None),
    }
    traces = {}
    for key, (task, gripper, strategy) in runs.items():
        cfg = MigaEnvConfig(task=task, grippers=[gripper], obs_type="state")
        vec = next(iter(cfg.create_envs(n_envs=1, use_async_envs=False).values()))[0]
        try:
            vec.reset(seed=[0])
            expert = make_expert(vec.envs[0], strategy=strategy)
            traces[key] = _play(vec, 1000, expert.act)
        finally:
            vec.close()
    push, top, ball = traces["push"], traces["top"], traces["ball"]
    assert push["strategy"] == "pinch" and push["lift_contact"]["closing_axis"] == "vertical"
    assert push["slide_before_lift"] > 0.03  # pushed over the stand's edge before the grasp
    assert push["max_held_steps"] >= push["hold_steps"] == 10 and push["reached"][-1][0] == "is_success"
    assert top["strategy"] is None and top["reached"] == [["held", top["reached"][0][1]]]
    assert top["max_lift"] < 0.01 and top["max_held_steps"] == 0
    assert ball["strategy"] == "envelop" and ball["lift_contact"]["contact_bodies"] == 3
