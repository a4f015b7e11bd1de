"""Every platform with a model x every gripper it carries: compiles, steps 2 simulated seconds
under random actions with no MuJoCo warning, no NaN and no deep penetration; the pairs an arm
cannot carry are refused clearly."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from envs_testlib import GRIPPERS, MODEL_PLATFORMS, PAIRS, PLATFORMS, UNFIT_PAIRS, make_env

from miga_envs.control import ACTION_HIGH
from miga_envs.env import MigaEnv
from miga_envs.robots import supported_grippers
from miga_taxonomy import TaxonomyError, default_taxonomy

MAX_PENETRATION = 0.005  # m
#: grippers whose own contact parameters are still MuJoCo's soft defaults (reported to the
#: gripper models' owner): a stiff arm pressing their palm on the box sinks it deeper than the bound


def _min_contact_dist(data: mujoco.MjData) -> float:
    n = data.ncon
    if n == 0:
        return np.inf
    active = data.contact.exclude[:n] == 0
    return float(data.contact.dist[:n][active].min()) if active.any() else np.inf


def test_pairs_cover_every_model_platform():
    """The full-size arms carry every gripper; the SO-101 exactly the light ones (<= 0.2 kg)."""
    for p in PLATFORMS:
        assert supported_grippers(p) == GRIPPERS
    assert set(supported_grippers("so101")) == {
        "so101_jaw",
        "koch_jaw",
        "so101_suction_cup",
        "so101_soft_fingers",
    }
    assert {p for p, _ in PAIRS} == set(MODEL_PLATFORMS)
    assert UNFIT_PAIRS and {p for p, _ in UNFIT_PAIRS} == {"so101"}


@pytest.mark.parametrize(("platform", "gripper"), UNFIT_PAIRS)
def test_gripper_over_the_payload_is_refused(platform, gripper):
    """A gripper heavier than the arm's payload: TaxonomyError naming both, the masses and the
    grippers that fit, before the scene is built."""
    mass = default_taxonomy().instance(gripper).mass_kg
    with pytest.raises(TaxonomyError) as err:
        MigaEnv(platform=platform, gripper=gripper, obs_type="state")
    msg = str(err.value)
    assert f"platform {platform!r} cannot carry gripper {gripper!r}" in msg
    assert f"{mass} kg" in msg and "payload of 0.2 kg" in msg
    assert ", ".join(supported_grippers(platform)) in msg


@pytest.mark.parametrize("platform", ["so100", "koch", "openarm"])
def test_platform_without_model_is_refused(platform):
    with pytest.raises(TaxonomyError, match=rf"platform '{platform}' has no arm model yet.*so101"):
        MigaEnv(platform=platform, gripper="so101_jaw", obs_type="state")


@pytest.mark.parametrize(("platform", "gripper"), PAIRS)
def test_random_actions_two_seconds(platform, gripper):
    env = make_env(platform, gripper, obs_type="state")
    _m, d = env.model, env.data
    assert env.scene.stats["arm_dof"] == env.arm.dof
    assert len(env.gripper.actuator_ids) == env.gripper.dof
    assert env.model.nu == env.arm.dof + env.gripper.dof
    obs, _ = env.reset(seed=3)
    rng = np.random.default_rng(7)
    n_steps = round(2.0 * env.control_freq)
    worst = np.inf
    lo, hi = env.arm.joint_range.T
    for k in range(n_steps):
        a = rng.uniform(-1, 1, 7) * ACTION_HIGH
        # dive toward the table (and the box) first, then rise, so contacts are exercised
        a[2] = -0.04 if k < n_steps // 2 else 0.03
        obs, _reward, _terminated, _truncated, _info = env.step(a)
        assert np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel)), f"NaN at step {k}"
        assert env.observation_space.contains(obs)
        worst = min(worst, _min_contact_dist(d))
        q = d.qpos[env.arm.qpos_adr]
        assert np.all(q >= lo - 1e-3) and np.all(q <= hi + 1e-3), "arm joint limit exceeded"
    warnings = {
        mujoco.mjtWarning(i).name: int(d.warning[i].number)
        for i in range(len(d.warning))
        if d.warning[i].number
    }
    assert not warnings, f"MuJoCo warnings: {warnings}"
    assert worst > -MAX_PENETRATION, f"penetration {-worst * 1000:.1f} mm"
    assert d.time == pytest.approx(2.0 + env.settle_steps * env.control_dt, abs=1e-6)
    env.close()
