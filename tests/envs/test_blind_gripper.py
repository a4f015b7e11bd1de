"""The blind-gripper mode hides what it says: the gripper from every camera and from the state.

Two grippers are put at exactly the same arm and object pose (every joint the two scenes share gets
the same position); then, in the blind mode, both cameras render the same pixels and ``agent_pos``
is the same vector, while in the sighted mode (the control) both differ. And from a reset, with no
pose copied: the blind mode drives, homes and observes the arm at one flange-frame point for every
gripper, so the whole first observation is the same for grippers whose tools differ by 8 cm.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from miga_envs.env import MigaEnv
from miga_envs.errors import InvalidEnvArgumentError
from miga_envs.scene import BLIND_TCP_OFFSET, BLIND_WRIST_CAMERA_POS, HIDDEN_GEOM_GROUP

GRIPPERS = ("franka_hand", "ur10_suction_cup")  # a jaw and a cup: the most different pair
SIZE = 48


def _pair(hide: bool) -> tuple[MigaEnv, MigaEnv]:
    envs = tuple(
        MigaEnv(task="FlatCan", gripper=g, obs_type="rgb", image_size=SIZE, hide_gripper=hide)
        for g in GRIPPERS
    )
    for env in envs:
        env.reset(seed=3)
    a, b = envs
    # same arm posture and object poses in both scenes: every joint they share by name
    for j in range(a.model.njnt):
        name = mujoco.mj_id2name(a.model, mujoco.mjtObj.mjOBJ_JOINT, j)
        if name is None or name.startswith("gripper/"):
            continue
        k = mujoco.mj_name2id(b.model, mujoco.mjtObj.mjOBJ_JOINT, name)
        width = {0: 7, 1: 4}.get(int(a.model.jnt_type[j]), 1)  # free, ball, hinge / slide
        qa, qb = a.model.jnt_qposadr[j], b.model.jnt_qposadr[k]
        b.data.qpos[qb : qb + width] = a.data.qpos[qa : qa + width]
    for env in envs:
        mujoco.mj_forward(env.model, env.data)
    return envs


def _opened(envs: tuple[MigaEnv, MigaEnv]):
    yield envs
    for env in envs:
        env.close()


@pytest.fixture(scope="module")
def blind():
    yield from _opened(_pair(True))


@pytest.fixture(scope="module")
def sighted():
    yield from _opened(_pair(False))


def _frames(env: MigaEnv) -> dict[str, np.ndarray]:
    return {cam: rgb for cam, (rgb, _) in env._render_frames().items()}


def test_blind_cameras_render_the_same_pixels_for_two_grippers(blind, sighted):
    a, b = (_frames(env) for env in blind)
    for cam in ("front", "wrist"):
        assert a[cam].shape == (SIZE, SIZE, 3)
        np.testing.assert_array_equal(a[cam], b[cam], err_msg=cam)
    # the control: sighted, the same poses render differently (the gripper itself, the wrist pose)
    sa, sb = (_frames(env) for env in sighted)
    for cam in ("front", "wrist"):
        assert np.abs(sa[cam].astype(int) - sb[cam].astype(int)).sum() > 0, cam
    # and the blind frames are not empty images: the scene (table, arm, object) is there
    assert len(np.unique(a["front"].reshape(-1, 3), axis=0)) > 20


def test_blind_state_is_the_same_for_two_grippers(blind, sighted):
    a, b = (env._agent_pos() for env in blind)
    np.testing.assert_array_equal(a, b)  # the control point's pose too, not the tools' tcps
    assert a[6] == -1.0 and a[7] == 0.0  # the last command (open) and the constant
    sa, sb = (env._agent_pos() for env in sighted)
    assert not np.array_equal(sa[6:], sb[6:])  # sighted: [opening, effort] vs [suction_on, seal]


def test_blind_mode_changes_rendering_and_the_control_point_only(blind, sighted):
    """Same physics: the gripper's collision geoms and the whole model's dynamics are the sighted
    ones; the blind model has one more site (the control point), which enters no physics."""
    for hidden, shown in zip(blind, sighted, strict=True):
        ggeoms = hidden.scene.gripper_geom_ids
        assert (hidden.model.geom_group[ggeoms] == HIDDEN_GEOM_GROUP).all()
        for field in ("geom_contype", "geom_conaffinity", "geom_size", "body_mass", "dof_damping"):
            np.testing.assert_array_equal(getattr(hidden.model, field), getattr(shown.model, field), field)
        assert hidden.model.nsite == shown.model.nsite + 1
        assert shown.scene.control_site_id == shown.gripper.tcp_site_id
        # the control point: on the flange axis, BLIND_TCP_OFFSET out, whatever the tool's length
        flange = hidden.arm.flange_site_id
        d = hidden.data
        rel = d.site_xmat[flange].reshape(3, 3).T @ (
            d.site_xpos[hidden.scene.control_site_id] - d.site_xpos[flange]
        )
        np.testing.assert_allclose(rel, [0.0, 0.0, BLIND_TCP_OFFSET], atol=1e-9)
    # a step moves the control point as it moves the tcp when sighted (the gripper command included)
    hidden, shown = blind[0], sighted[0]
    hidden.reset(seed=5)
    shown.reset(seed=5)
    action = np.array([0.01, 0.0, -0.02, 0.0, 0.0, 0.0, 1.0], dtype=np.float32)
    moved = []
    for env in (hidden, shown):
        before = env._agent_pos()[:3].copy()
        env.step(action)
        moved.append(env._agent_pos()[:3] - before)
    np.testing.assert_allclose(moved[0], moved[1], atol=2e-3)
    assert hidden._agent_pos()[6] == 1.0  # the last command, now closed


def test_a_blind_reset_is_the_same_observation_for_every_gripper():
    """No pose copied: the first observation (both cameras' RGB and depth, the state) is bit-identical
    for a three-finger hand and two suction cups whose tcps sit 20, 12 and 11 cm out of the flange;
    sighted, the arm's posture at the same tcp pose differs with the tool and shows in both cameras."""
    grippers = ("robotiq_3f", "ur10_suction_cup", "cobot_pump")
    for hide in (True, False):
        first = []
        for g in grippers:
            env = MigaEnv(task="FlatRemote", gripper=g, obs_type="rgbd", image_size=SIZE, hide_gripper=hide)
            obs, _ = env.reset(seed=1001)
            first.append(obs)
            env.close()
        ref = first[0]
        for g, obs in zip(grippers[1:], first[1:], strict=True):
            same = [
                np.array_equal(ref[key][cam], obs[key][cam])
                for key in ("pixels", "depth")
                for cam in ("front", "wrist")
            ] + [ref["agent_pos"].tobytes() == obs["agent_pos"].tobytes()]
            if hide:
                assert all(same), (g, same)
            else:
                assert not any(same[:4]), (g, same)  # every sighted image differs


def test_blind_wrist_camera_has_one_flange_pose_for_every_gripper(blind):
    poses = []
    for env in blind:
        cam = env.scene.camera_ids["wrist"]
        flange = env.model.body(env.scene.gripper_body_ids[0])  # the gripper base: the flange frame here
        poses.append((env.model.cam_pos[cam].copy(), env.model.cam_quat[cam].copy(), flange.name))
    (pa, qa, _), (pb, qb, _) = poses
    np.testing.assert_allclose(pa, pb)
    np.testing.assert_allclose(qa, qb)
    np.testing.assert_allclose(pa, BLIND_WRIST_CAMERA_POS)


def test_hide_gripper_must_be_a_bool():
    with pytest.raises(InvalidEnvArgumentError, match=r"hide_gripper='yes': must be True or False"):
        MigaEnv(task="FlatCan", hide_gripper="yes")
