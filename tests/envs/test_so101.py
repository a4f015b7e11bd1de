"""SO-101: published kinematics, the jaw through the env, the joint_pos layout, platform checks,
and the taxonomy entries of the arms LeRobot drives."""

from __future__ import annotations

import warnings

import mujoco
import numpy as np
import pytest

from miga_envs.env import MigaEnv
from miga_envs.robots import make_arm, supported_grippers
from miga_envs.robots.so101 import SO101_URDF_JOINTS
from miga_taxonomy import EEF_DELTA_ACTION_NAMES, TaxonomyError, default_taxonomy

LEROBOT_SO101 = (
    "shoulder_pan.pos",
    "shoulder_lift.pos",
    "elbow_flex.pos",
    "wrist_flex.pos",
    "wrist_roll.pos",
    "gripper.pos",
)


def _compiled():
    arm = make_arm("so101")
    model = arm.build_spec().compile()
    arm.bind(model, "")
    return arm, model


def test_flange_matches_published_urdf():
    arm, model = _compiled()
    data = mujoco.MjData(model)
    rng = np.random.default_rng(0)
    np.testing.assert_allclose(arm.joint_range, [lim for *_, lim in SO101_URDF_JOINTS])
    for _ in range(25):
        q = rng.uniform(arm.joint_range[:, 0], arm.joint_range[:, 1])
        data.qpos[arm.qpos_adr] = q
        mujoco.mj_kinematics(model, data)
        T = arm.dh_flange_pose(q)
        np.testing.assert_allclose(data.site_xpos[arm.flange_site_id], T[:3, 3], atol=1e-6)
        np.testing.assert_allclose(data.site_xmat[arm.flange_site_id].reshape(3, 3), T[:3, :3], atol=1e-6)
    # zero posture of the published arm: upper arm up, forearm and wrist straight ahead (+x)
    data.qpos[:] = 0
    mujoco.mj_kinematics(model, data)
    np.testing.assert_allclose(data.site_xpos[arm.flange_site_id], [0.2544, -0.0002, 0.2669], atol=2e-3)
    assert 0.5 < model.body_mass.sum() < 0.6  # the URDF's link masses (0.53 kg without the jaw)


def test_random_actions_no_warning_no_nan():
    env = MigaEnv(task="Minimal", platform="so101", gripper="so101_jaw", obs_type="state")
    rng = np.random.default_rng(0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        obs, _ = env.reset(seed=0)
        for _ in range(40):
            obs, _, _, _, info = env.step(rng.uniform(env.action_space.low, env.action_space.high))
            assert np.all(np.isfinite(obs["agent_pos"])) and not info.get("sim_unstable")
    assert env.action_names == EEF_DELTA_ACTION_NAMES and env.action_layout == "eef_delta"


def test_jaw_grasps_and_lifts_the_box_through_the_env():
    import miga_envs

    env = MigaEnv(task="Minimal", platform="so101", gripper="so101_jaw", obs_type="state")
    obs, _ = env.reset(seed=0)
    expert = miga_envs.make_expert(env, seed=0)
    for _ in range(200):
        obs, _, term, trunc, info = env.step(expert.act(obs))
        if term or trunc:
            break
    assert info["is_success"] and info["lift"] >= 0.15


def test_joint_pos_layout_round_trip():
    env = MigaEnv(
        task="Minimal", platform="so101", gripper="so101_jaw", obs_type="state", action_layout="joint_pos"
    )
    assert env.action_layout == "joint_pos"
    assert env.action_names == env.state_names == LEROBOT_SO101
    assert env.action_space.shape == (6,) and env.observation_space["agent_pos"].shape == (6,)
    obs, _ = env.reset(seed=0)
    start = obs["agent_pos"].copy()
    target = start.copy()
    target[:5] += np.array([15.0, -10.0, 12.0, -8.0, 30.0])  # degrees
    target[5] = 0.0  # close the jaw
    for _ in range(30):
        obs, *_ = env.step(target)
    np.testing.assert_allclose(obs["agent_pos"][:5], target[:5], atol=0.5)
    assert obs["agent_pos"][5] < 10.0 < start[5]  # gripper.pos: 100 open, 0 closed
    with pytest.raises(ValueError, match=r"shape \(7,\), not \(6,\)"):
        env.step(np.zeros(7))


def test_platform_checks_are_clear_errors():
    with pytest.raises(
        TaxonomyError, match=r"does not support platform 'so101'.*supported platforms: franka_panda"
    ):
        MigaEnv(task="FlatCase", platform="so101", gripper="so101_jaw", obs_type="state")
    with pytest.raises(ValueError, match="unknown action_layout 'joints'; valid: eef_delta, joint_pos"):
        MigaEnv(task="Minimal", platform="so101", gripper="so101_jaw", action_layout="joints")
    with pytest.raises(TaxonomyError, match="no arm model"):
        make_arm("koch")


def test_lerobot_arm_taxonomy_entries():
    tax = default_taxonomy()
    for name in ("so100", "so101", "koch", "openarm"):
        p = tax.platform(name)
        assert p.dof > 0 and p.reach_m > 0 and p.payload_kg > 0
    assert tax.platform("so101").dof == make_arm("so101").dof == 5
    expected = {
        "so101_jaw": "parallel_jaw",
        "koch_jaw": "parallel_jaw",
        "openarm_gripper": "parallel_jaw",
        "so101_suction_cup": "suction",
        "so101_soft_fingers": "soft",
    }
    for name, gtype in expected.items():
        inst = tax.instance(name)
        assert inst.type == gtype
        assert all(v > 0 for v in inst.descriptor()[:5])
        # an add-on for the SO-101 must fit its payload
    for name in ("so101_jaw", "so101_suction_cup", "so101_soft_fingers"):
        assert tax.instance(name).mass_kg < tax.platform("so101").payload_kg


def test_every_so101_gripper_reaches_its_home():
    """Each gripper the SO-101 carries gets a reachable home, tcp pointing down; the soft fingers
    (tcp 115 mm out of the flange, 3 mm past ``home_tool_length``) home 3 mm lower than 0.20 m."""
    arm = make_arm("so101")
    for name in supported_grippers("so101"):
        env = MigaEnv(task="Minimal", platform="so101", gripper=name, obs_type="state")
        env.reset(seed=0)
        height = env.home_tcp_pos[2] - env.table_top_z
        expected = arm.max_home_height - (0.003 if name == "so101_soft_fingers" else 0.0)
        assert height == pytest.approx(expected, abs=1e-4), name
        _pos, mat = env.tcp_pose()
        assert mat[2, 2] < -0.99, name  # the tool points down
        env.close()
