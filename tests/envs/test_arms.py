"""Arms: published kinematics, limits, visual-only links, flange site, names."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
from envs_testlib import PLATFORMS

from miga_envs.collision import VISUAL_CONAFFINITY, VISUAL_CONTYPE
from miga_envs.robots import FLANGE_SITE, arm_names, make_arm
from miga_envs.robots.franka_panda import PANDA_LIMITS, franka_assets_dir, read_chain
from miga_taxonomy import TaxonomyError, default_taxonomy


def _compiled(name):
    arm = make_arm(name)
    model = arm.build_spec().compile()
    arm.bind(model, "")
    return arm, model


def test_every_arm_is_a_taxonomy_platform():
    assert set(PLATFORMS) | {"so101"} == set(arm_names()) <= set(default_taxonomy().platform_names)


@pytest.mark.parametrize("name", PLATFORMS)
def test_flange_matches_published_dh(name):
    """Forward kinematics of the MJCF equals the manufacturer's DH table at random postures."""
    arm, model = _compiled(name)
    data = mujoco.MjData(model)
    rng = np.random.default_rng(0)
    lo, hi = np.maximum(arm.joint_range[:, 0], -np.pi), np.minimum(arm.joint_range[:, 1], np.pi)
    mount = np.eye(3)
    if name == "franka_panda":  # the flange site is turned -pi/4 about z like the Franka Hand mount
        c, s = math.cos(-math.pi / 4), math.sin(-math.pi / 4)
        mount = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    for _ in range(25):
        q = rng.uniform(lo, hi)
        data.qpos[arm.qpos_adr] = q
        mujoco.mj_kinematics(model, data)
        T = arm.dh_flange_pose(q)
        np.testing.assert_allclose(data.site_xpos[arm.flange_site_id], T[:3, 3], atol=1e-9)
        np.testing.assert_allclose(
            data.site_xmat[arm.flange_site_id].reshape(3, 3), T[:3, :3] @ mount, atol=1e-9
        )


@pytest.mark.parametrize("name", PLATFORMS)
def test_arm_contract(name):
    arm, model = _compiled(name)
    taxonomy_dof = default_taxonomy().platform(name).dof
    assert arm.dof == taxonomy_dof == len(arm.nominal_home) == model.nu
    assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, FLANGE_SITE) >= 0
    assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "base") >= 0
    # visual only: no arm geom can collide with anything
    assert np.all(model.geom_contype == VISUAL_CONTYPE) and np.all(
        model.geom_conaffinity == VISUAL_CONAFFINITY
    )
    # one position servo per joint, ctrl range = joint range, realistic torque limits
    assert np.all(model.actuator_trntype == mujoco.mjtTrn.mjTRN_JOINT)
    np.testing.assert_allclose(model.actuator_ctrlrange[arm.actuator_ids], arm.joint_range, atol=1e-6)
    assert np.all(model.actuator_forcelimited[arm.actuator_ids] == 1)
    assert np.all(model.jnt_limited[arm.joint_ids] == 1)
    lo, hi = arm.joint_range.T
    assert np.all((np.asarray(arm.nominal_home) > lo) & (np.asarray(arm.nominal_home) < hi))
    assert model.body_mass.sum() > 5.0  # published link masses, not a weightless chain


def test_published_joint_limits():
    arm, _ = _compiled("franka_panda")
    np.testing.assert_allclose(arm.joint_range, PANDA_LIMITS)
    xarm, _ = _compiled("xarm7")
    np.testing.assert_allclose(
        xarm.joint_range[[1, 3, 5]], [[-2.059, 2.0944], [-0.19198, 3.927], [-1.69297, 3.14159]]
    )


def test_franka_comes_from_gymnasium_robotics():
    path = franka_assets_dir()
    assert "gymnasium_robotics" in str(path) and (path / "meshes" / "visual" / "link7.stl").is_file()
    links = read_chain()
    assert [lk["name"] for lk in links] == [f"link{i}" for i in range(8)]
    assert all(lk["mass"] > 0 for lk in links)
    arm = make_arm("franka_panda")
    spec = arm.build_spec()
    names = {b.name for b in spec.bodies}
    assert not any("finger" in n or "hand" in n for n in names)  # its own hand is stripped
    # collision meshes (mass carriers) are the shipped files; visual meshes are the shipped
    # visual STLs, simplified for software rendering (or the files themselves with mesh_cell=0)
    assert all(str(path) in m.file for m in spec.meshes if m.name.endswith("_col"))
    assert all(len(m.uservert) > 300 for m in spec.meshes if m.name.endswith("_vis"))
    full = make_arm("franka_panda", mesh_cell=0).build_spec()
    assert all(str(path / "meshes" / "visual") in m.file for m in full.meshes if m.name.endswith("_vis"))


def test_bad_platform_name_lists_the_valid_ones():
    with pytest.raises(TaxonomyError, match="franka_panda.*ur10.*ur5.*xarm7"):
        make_arm("kuka_iiwa")
