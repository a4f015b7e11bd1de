"""The expert framework: make_expert, phases, registry, noise, failure modes, primitives."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest
from tasks_testlib import make_env, run_expert

import miga_envs
from miga_envs.experts import (
    FAILURE_MODES,
    Actuate,
    Call,
    ExpertError,
    Hold,
    Later,
    MoveTo,
    Strategy,
    get_strategy,
    list_strategies,
    make_expert,
    register_strategy,
    strategies_for,
)
from miga_envs.experts.base import STRATEGIES, Expert
from miga_envs.experts.primitives import (
    clip_norm,
    closing_yaw_for_box,
    delta_action,
    down_mat,
    gripper_profile,
    ik_check,
    nearest_equivalent_yaw,
    side_mat,
)


def test_act_returns_bounded_float32_actions_and_labels():
    env = gym.make("miga/Minimal-v0", platform="ur5", gripper="robotiq_2f85", obs_type="state")
    obs, _ = env.reset(seed=0)
    ex = miga_envs.make_expert(env, seed=0)
    assert ex.strategy == "pinch_top" and ex.substeps[0] == ex.substep == "approach"
    assert set(ex.substep_descriptions) == set(ex.substeps)
    seen = []
    for _ in range(150):
        a = ex.act(obs)
        assert a.dtype == np.float32 and a.shape == (7,) and env.action_space.contains(a)
        seen.append(ex.substep)
        obs, _, term, _trunc, info = env.step(a)
        if term:
            break
    assert info["is_success"]
    order = [s for i, s in enumerate(seen) if i == 0 or seen[i - 1] != s]
    assert order == list(ex.substeps)[: len(order)] and "lift" in order  # success may end it early
    env.close()


def test_default_strategy_per_gripper_type_and_registry():
    assert strategies_for("FlatCase", "suction") == ["suction_top"]
    assert strategies_for("FlatCase", "parallel_jaw")[0] == "push_to_edge_side_grasp"
    assert "pinch_top" in strategies_for("FlatCase", "parallel_jaw")  # a non-default baseline
    names = {s.name for s in list_strategies("StackTop")}
    assert {"suction_top", "pinch_high"} <= names
    assert get_strategy("FlatBall", "envelop").gripper_types == ("three_finger", "soft")
    # every registered benchmark task of this suite has a default strategy for each supported type
    for t in miga_envs.list_tasks(benchmark_only=True):
        if t["category"] not in ("flat", "stacked"):
            continue
        for gtype in t["supported_gripper_types"]:
            assert strategies_for(t["name"], gtype), (t["name"], gtype)


def test_bad_requests_are_clear_errors():
    env = make_env("FlatCase", "franka_hand")
    env.reset(seed=0)
    with pytest.raises(ExpertError, match="strategies of 'FlatCase'.*push_to_edge_side_grasp"):
        make_expert(env, strategy="levitate")
    with pytest.raises(ExpertError, match="early_release"):
        make_expert(env, failure="sneeze")
    with pytest.raises(ExpertError, match="noise"):
        make_expert(env, noise=-1)
    with pytest.raises(ExpertError, match="miga_envs environment"):
        make_expert(object())
    with pytest.raises(ExpertError, match="unknown gripper types"):
        register_strategy("X", "y", ("tentacle",))


def test_a_second_default_for_a_task_and_type_is_refused():
    """Which strategy module loads first never decides a default: a (task, type) has one."""
    added = [("_TwoDefaults", "first"), ("_TwoDefaults", "baseline"), ("_TwoDefaults", "other_type")]
    try:
        register_strategy("_TwoDefaults", "first", ("parallel_jaw", "soft"))(lambda ex: [])
        register_strategy("_TwoDefaults", "baseline", ("parallel_jaw",), default=False)(lambda ex: [])
        register_strategy("_TwoDefaults", "other_type", ("suction",))(lambda ex: [])
        with pytest.raises(ExpertError, match=r"_TwoDefaults:first is already the default for soft"):
            register_strategy("_TwoDefaults", "second", ("soft",))(lambda ex: [])
        assert ("_TwoDefaults", "second") not in STRATEGIES
        assert strategies_for("_TwoDefaults", "parallel_jaw") == ["first", "baseline"]
    finally:
        for key in added:
            STRATEGIES.pop(key, None)


def test_no_strategy_for_a_type_lists_what_exists():
    class _NoExpertTask(miga_envs.get_task_class("Minimal")):
        name = "NoExpertTask"
        benchmark = False

    env = make_env(_NoExpertTask, "franka_hand")
    env.reset(seed=0)
    with pytest.raises(ExpertError, match="no expert strategy for task 'NoExpertTask'"):
        make_expert(env)


def test_cross_strategy_by_name():
    """A parallel jaw run with the suction strategy: it runs (bounded actions), and fails."""
    env = make_env("FlatCase", "franka_hand")
    ok, _info, labels = run_expert(env, 0, strategy="suction_top")
    assert not ok and "seal" in labels
    ok, _, _ = run_expert(make_env("FlatCase", "cobot_pump"), 0, strategy="push_to_edge_side_grasp")
    assert not ok


def test_seeded_noise_varies_demonstrations():
    env = make_env("Minimal", "franka_hand")

    def actions(seed, noise):
        obs, _ = env.reset(seed=0)
        ex = make_expert(env, noise=noise, seed=seed)
        out = []
        for _ in range(40):
            a = ex.act(obs)
            out.append(a)
            obs, *_ = env.step(a)
        return np.array(out)

    a1, a2, b = actions(1, 0.5), actions(1, 0.5), actions(2, 0.5)
    np.testing.assert_array_equal(a1, a2)
    assert np.abs(a1 - b).max() > 1e-3
    np.testing.assert_array_equal(actions(1, 0.0), actions(2, 0.0))
    # noisy demonstrations still succeed
    assert sum(run_expert(env, s, noise=1.0)[0] for s in range(3)) == 3


@pytest.mark.parametrize("failure", FAILURE_MODES)
def test_failure_modes_fail_and_are_annotated(failure):
    env = make_env("FlatCase", "franka_hand")
    obs, _ = env.reset(seed=4)
    ex = make_expert(env, seed=4, failure=failure)
    assert ex.failure_mode == failure
    if failure == "wrong_strategy":
        assert ex.strategy == "suction_top"  # the other contact mechanism is preferred
    labels, success = set(), False
    for _ in range(env.task_def.max_episode_steps):
        obs, _, _term, _, info = env.step(ex.act(obs))
        labels.add(ex.substep)
        success |= info["is_success"]
    assert not success
    if failure == "early_release":
        assert "early_release" in labels and "early_release" in ex.substeps


def test_new_episode_replans_and_done():
    env = make_env("Minimal", "cobot_pump")
    obs, _ = env.reset(seed=0)
    ex = make_expert(env, seed=0)
    for _ in range(80):
        obs, *_ = env.step(ex.act(obs))
    assert ex.done and ex.substep == "hold"
    obs, _ = env.reset(seed=1)
    ex.act(obs)
    assert not ex.done and ex.substep == "approach"


def test_phases_compose():
    env = make_env("Minimal", "franka_hand")
    obs, _ = env.reset(seed=0)
    calls = []

    def build(ex):
        p = ex.tcp_pos
        return [
            Call("mark", lambda e: calls.append("start")),
            MoveTo("up", p + np.array([0, 0, 0.05]), down_mat(0.0), grip=-1, tol=0.003),
            Actuate("close", +1.0, steps=3),
            Hold("wait", 2),
            Later(lambda e: [MoveTo("down", e.tcp_pos - [0, 0, 0.03], grip=None, tol=0.003)], ex),
        ]

    ex = Expert(env, Strategy("Minimal", "probe", ("parallel_jaw",), build))
    assert ex.substeps == ("up", "close", "wait", "down")
    labels = []
    for _ in range(60):
        a = ex.act(obs)
        labels.append(ex.substep)
        obs, *_ = env.step(a)
    assert calls == ["start"] and ex.done
    assert labels.count("close") == 3 and labels.count("wait") == 2
    assert abs(ex.tcp_pos[2] - (env.home_tcp_pos[2] + 0.02)) < 0.006


def test_primitives():
    for yaw in (0.0, 0.7, -2.0):
        R = down_mat(yaw)
        np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-12)
        np.testing.assert_allclose(R[:, 2], [0, 0, -1], atol=1e-12)
    S = side_mat((0.0, -1.0))
    np.testing.assert_allclose(S @ S.T, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(S[:, 2], [0, -1, 0]) and np.testing.assert_allclose(S[:, 0], [0, 0, 1])
    assert abs(np.linalg.det(S) - 1) < 1e-12
    assert nearest_equivalent_yaw(0.1, 3.0) == pytest.approx(0.1 + math.pi)
    yaw, width = closing_yaw_for_box(0.2, (0.05, 0.02, 0.01), 0.0)
    assert width == pytest.approx(0.04) and math.isclose((yaw - 0.2 - math.pi / 2) % math.pi, 0, abs_tol=1e-9)
    assert np.linalg.norm(clip_norm(np.array([3.0, 4.0]), 1.0)) == pytest.approx(1.0)
    a = delta_action([1, 1, 1], [2, 0, 0], 5.0)
    assert a.dtype == np.float32 and np.all(np.abs(a[:3]) <= 0.05) and abs(a[3]) <= 0.3 and a[6] == 1.0
    env = make_env("Minimal", "robotiq_2f85")
    env.reset(seed=0)
    pr = gripper_profile(env)
    assert pr.gripper_type == "parallel_jaw" and pr.closed_tip_depth > pr.tip_depth  # the 2F-85's pads sweep
    perr, rerr, margin = ik_check(env, env.home_tcp_pos, down_mat(0.0))
    assert perr < 1e-3 and rerr < 1e-2 and margin > 0


def test_registry_is_not_polluted():
    assert all(isinstance(s, Strategy) for s in STRATEGIES.values())
    assert ("Minimal", "probe") not in STRATEGIES


def test_a_gripper_without_a_grasp_value_is_an_error_naming_it(monkeypatch):
    """Grasp parameters live on the gripper class; a missing one is never defaulted."""
    import dataclasses

    from miga_envs.grippers import FrankaHand, GraspParams, GripperError

    env = gym.make("miga/ToolHandle-v0", gripper="franka_hand", obs_type="state")
    env.reset(seed=0)
    prof = gripper_profile(env)
    assert prof.finger_half_width == FrankaHand.grasp.finger_half_width == 0.0105
    bare = dataclasses.replace(prof, grasp=GraspParams(lift_speed=0.02))
    with pytest.raises(GripperError, match=r"'franka_hand'.*'finger_half_width'"):
        _ = bare.finger_half_width
    # the expert planning the handle pinch reads the finger width: it refuses to guess
    monkeypatch.setattr(FrankaHand, "grasp", GraspParams(lift_speed=0.02))
    with pytest.raises(GripperError, match=r"'franka_hand'.*'finger_half_width'"):
        obs, _ = env.reset(seed=0)
        miga_envs.make_expert(env, seed=0).act(obs)
    env.close()
