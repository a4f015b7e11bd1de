"""The env's public surface: registration, spaces, observations, depth, determinism, pickling,
vector envs, check_env, errors."""

from __future__ import annotations

import os
import pickle
import subprocess
import sys

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from envs_testlib import gripper_or_skip, make_env

import miga_envs
from miga_envs.control import ACTION_HIGH
from miga_envs.env import MigaEnv
from miga_envs.scene import CAMERAS
from miga_envs.tasks.base import SceneLayout, Task
from miga_taxonomy import TaxonomyError, default_taxonomy


def _random_actions(n, seed=0):
    rng = np.random.default_rng(seed)
    return [rng.uniform(-1, 1, 7).astype(np.float32) * ACTION_HIGH for _ in range(n)]


# --- registration and metadata ------------------------------------------------------------------
def test_minimal_is_registered_and_listed():
    assert "miga/Minimal-v0" in gym.registry
    tasks = {t["name"]: t for t in miga_envs.list_tasks()}
    t = tasks["Minimal"]
    assert t["id"] == "miga/Minimal-v0" and t["category"] == "flat"
    assert set(t["supported_gripper_types"]) == set(default_taxonomy().type_names)
    assert t["benchmark"] is False
    assert "Minimal" not in {x["name"] for x in miga_envs.list_tasks(benchmark_only=True)}
    with pytest.raises(ValueError, match="flat, stacked, constrained, semantic"):
        miga_envs.list_tasks(category="kitchen")


def test_gym_make_attributes_and_instruction():
    gripper_or_skip("franka_hand")
    env = gym.make(
        "miga/Minimal-v0", platform="franka_panda", gripper="franka_hand", image_size=32, obs_type="state"
    )
    u = env.unwrapped
    assert env.spec.max_episode_steps == 200
    assert u.task == "Minimal" and u.category == "flat"
    assert set(u.supported_gripper_types) == set(default_taxonomy().type_names)
    obs, info = env.reset(seed=0)
    assert u.task_description in ("pick up the box", "lift the box")
    assert u.gripper_description == (
        "use the Franka Hand parallel-jaw gripper to close across the cube from above and lift it"
    )
    assert info["is_success"] is False and {"lift", "lifted", "held"} <= set(info)
    tax = default_taxonomy()
    assert u.gripper_vocabulary == tax.vocabulary()
    assert obs["gripper"]["platform"][0] == tax.platform_index("franka_panda")
    assert obs["gripper"]["type"][0] == tax.type_index("parallel_jaw")
    assert obs["gripper"]["instance"][0] == tax.instance_index("franka_hand")
    env.close()


def test_register_task_helper_plugs_in_a_new_task():
    class _Probe(Task):
        name = "ProbeTaskForTests"
        category = "stacked"
        gripper_types = ("parallel_jaw", "suction")
        instruction_templates = ("stack the small cube on the big one",)
        gripper_instructions = {"suction": "seal on the small cube and set it on the big one"}

        def build(self, spec, layout: SceneLayout):
            c = layout.workspace_center
            self.add_free_box(spec, "base_cube", (0.03, 0.03, 0.03), 0.3, c + np.array([0, 0, 0.03]))
            self.add_free_box(spec, "top_cube", (0.02, 0.02, 0.02), 0.1, c + np.array([0.1, 0, 0.02]))

        def evaluate(self, model, data):
            top, base = self.objects["top_cube"].pos(data), self.objects["base_cube"].pos(data)
            return {
                "is_success": bool(np.linalg.norm(top[:2] - base[:2]) < 0.02 and top[2] > base[2]),
                "dz": top[2] - base[2],
            }

    try:
        miga_envs.register_task(_Probe, max_episode_steps=50)
        assert "miga/ProbeTaskForTests-v0" in gym.registry
        listed = {t["name"]: t for t in miga_envs.list_tasks(category="stacked")}
        assert listed["ProbeTaskForTests"]["supported_gripper_types"] == ("parallel_jaw", "suction")
        gripper_or_skip("franka_hand")
        env = gym.make("miga/ProbeTaskForTests-v0", gripper="franka_hand", obs_type="state")
        obs, info = env.reset(seed=1)
        assert obs["environment_state"].shape == (14,) and "dz" in info
        assert env.unwrapped.task_description == "stack the small cube on the big one"
        # a type without gripper_instructions: the type's taxonomy description and the objective
        assert env.unwrapped.gripper_description == (
            "use the Franka Hand parallel-jaw gripper (two rigid fingers closing in parallel) "
            "to stack the small cube on the big one"
        )
        env.close()
        with pytest.raises(TaxonomyError, match="supported gripper types: parallel_jaw, suction"):
            MigaEnv(task=_Probe, gripper="robotiq_3f", obs_type="state")
    finally:
        miga_envs.registration.TASKS.pop("ProbeTaskForTests", None)
        gym.registry.pop("miga/ProbeTaskForTests-v0", None)


# --- observations -------------------------------------------------------------------------------
def test_rgbd_observation_layout():
    env = make_env(image_size=48, obs_type="rgbd", render_mode="rgb_array")
    obs, _ = env.reset(seed=0)
    assert set(obs) == {"pixels", "depth", "agent_pos", "gripper", "environment_state"}
    for cam in CAMERAS:
        assert obs["pixels"][cam].shape == (48, 48, 3) and obs["pixels"][cam].dtype == np.uint8
        assert obs["depth"][cam].shape == (48, 48) and obs["depth"][cam].dtype == np.float32
        assert obs["pixels"][cam].std() > 5  # not a blank image
    assert obs["agent_pos"].shape == (8,) and obs["agent_pos"].dtype == np.float32
    assert obs["environment_state"].dtype == np.float32 and obs["environment_state"].shape == (7,)
    assert all(v.dtype == np.int64 and v.shape == (1,) for v in obs["gripper"].values())
    assert env.observation_space.contains(obs)
    # agent_pos = tcp position, tcp axis-angle, gripper state; environment_state = box pose
    p, _ = env.tcp_pose()
    np.testing.assert_allclose(obs["agent_pos"][:3], p, atol=1e-6)
    np.testing.assert_allclose(obs["agent_pos"][6:], env.gripper.state(env.data), atol=1e-6)
    bp, bq = env.object_pose("box")
    np.testing.assert_allclose(obs["environment_state"], np.r_[bp, bq], atol=1e-6)
    # render() returns the front camera frame of this step (no second render)
    np.testing.assert_array_equal(env.render(), obs["pixels"]["front"])
    obs2, *_ = env.step(np.zeros(7, np.float32))
    assert env.observation_space.contains(obs2)
    env.close()


def test_state_obs_renders_nothing():
    env = make_env(obs_type="state")
    obs, _ = env.reset(seed=0)
    assert "pixels" not in obs and "depth" not in obs
    assert set(obs) == {"agent_pos", "gripper", "environment_state"}
    env.step(np.zeros(7, np.float32))
    assert env._renderer is None
    env.close()
    rgb = make_env(obs_type="rgb", image_size=32)
    obs, _ = rgb.reset(seed=0)
    assert "pixels" in obs and "depth" not in obs
    rgb.close()


def _pixel_ray(model, data, cam_id, u, v, size):
    """World ray through pixel (u, v) (row v from the top) of a fixed camera."""
    fovy = np.deg2rad(model.cam_fovy[cam_id])
    f = 0.5 * size / np.tan(fovy / 2)
    x, y = (u + 0.5 - size / 2) / f, -(v + 0.5 - size / 2) / f
    R = data.cam_xmat[cam_id].reshape(3, 3)
    d_cam = np.array([x, y, -1.0])
    return data.cam_xpos[cam_id].copy(), R @ d_cam, R[:, 2]


def test_depth_is_metres():
    """Rendered depth equals ray-cast distances projected on the optical axis; at a pixel that
    sees the bare table it equals the known camera-to-table geometry."""
    size = 64
    env = make_env(image_size=size, obs_type="rgbd")
    env.reset(seed=0)
    m, d = env.model, env.data
    # move the box out of the way, then observe
    env.task_def.objects["box"].set_pose(d, (0.9, 0.5, env.table_top_z + 0.025))
    mujoco.mj_forward(m, d)
    depth = env._render_frames()["front"][1]
    cam = env.scene.camera_ids["front"]
    checked = 0
    for u, v in ((size // 2, size // 2), (10, 50), (50, 55), (32, 60), (5, 5)):
        origin, ray, back = _pixel_ray(m, d, cam, u, v, size)
        geomid = np.zeros(1, dtype=np.int32)
        dist = mujoco.mj_ray(
            m, d, origin, ray / np.linalg.norm(ray), np.array([1, 1, 1, 0, 0, 0], np.uint8), 1, -1, geomid
        )
        if dist < 0:
            continue
        z_axis = dist * np.dot(ray / np.linalg.norm(ray), -back)  # distance along the optical axis
        assert depth[v, u] == pytest.approx(z_axis, rel=0.02, abs=0.01), (u, v)
        if geomid[0] == mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "table_top"):
            # analytic: intersect the ray with the table plane
            t = (env.table_top_z - origin[2]) / ray[2]
            assert depth[v, u] == pytest.approx(t * np.dot(ray, -back), rel=0.02)
            checked += 1
        checked += 1
    assert checked >= 4
    env.close()


# --- determinism, pickling, vector envs -----------------------------------------------------------
def test_same_seed_same_episode():
    a, b = make_env(obs_type="rgbd", image_size=32), make_env(obs_type="rgbd", image_size=32)
    oa, _ = a.reset(seed=123)
    ob, _ = b.reset(seed=123)
    for act in _random_actions(12):
        oa, *_ = a.step(act)
        ob, *_ = b.step(act)
    np.testing.assert_array_equal(a.data.qpos, b.data.qpos)
    np.testing.assert_array_equal(a.data.qvel, b.data.qvel)
    for k in ("agent_pos", "environment_state"):
        np.testing.assert_array_equal(oa[k], ob[k])
    for cam in CAMERAS:
        np.testing.assert_array_equal(oa["pixels"][cam], ob["pixels"][cam])
        np.testing.assert_array_equal(oa["depth"][cam], ob["depth"][cam])
    # a different seed is a different episode; the same seed again repeats it
    o1, _ = a.reset(seed=5)
    o2, _ = a.reset(seed=6)
    o3, _ = a.reset(seed=5)
    assert not np.array_equal(o1["environment_state"], o2["environment_state"])
    np.testing.assert_array_equal(o1["environment_state"], o3["environment_state"])
    a.close()
    b.close()


def test_env_pickles_mid_episode():
    env = make_env(obs_type="rgb", image_size=32)
    env.reset(seed=4)
    actions = _random_actions(8, seed=2)
    for act in actions[:4]:
        env.step(act)
    clone = pickle.loads(pickle.dumps(env))
    for act in actions[4:]:
        o1, *_ = env.step(act)
        o2, *_ = clone.step(act)
    np.testing.assert_array_equal(env.data.qpos, clone.data.qpos)
    np.testing.assert_array_equal(o1["pixels"]["wrist"], o2["pixels"]["wrist"])
    assert clone.task_description == env.task_description
    env.close()
    clone.close()


def test_async_vector_env():
    gripper_or_skip("franka_hand")
    # "module:id" imports miga_envs in the workers; forkserver (what lerobot-eval uses) keeps the
    # workers clear of any EGL state this test process already holds
    fns = [
        lambda: gym.make(
            "miga_envs:miga/Minimal-v0", platform="franka_panda", gripper="franka_hand", image_size=32
        ),
        lambda: gym.make("miga_envs:miga/Minimal-v0", platform="ur5", gripper="franka_hand", image_size=32),
    ]
    venv = gym.vector.AsyncVectorEnv(fns, context="forkserver")
    try:
        obs, info = venv.reset(seed=[0, 1])
        assert obs["pixels"]["front"].shape == (2, 32, 32, 3) and obs["depth"]["wrist"].shape == (2, 32, 32)
        assert obs["agent_pos"].shape == (2, 8)
        obs, rew, _term, _trunc, info = venv.step(np.zeros((2, 7), np.float32))
        assert rew.shape == (2,) and "is_success" in info
        assert venv.get_attr("task") == ("Minimal", "Minimal")
        assert all(t in ("pick up the box", "lift the box") for t in venv.get_attr("task_description"))
        assert all("Franka Hand" in t for t in venv.get_attr("gripper_description"))
        assert obs["gripper"]["platform"].tolist() != [[0], [0]]  # two platforms
    finally:
        venv.close()


def test_check_env_passes():
    from gymnasium.utils.env_checker import check_env

    env = make_env(obs_type="rgbd", image_size=32, render_mode="rgb_array")
    check_env(env, skip_render_check=False)
    env.close()


# --- errors ------------------------------------------------------------------------------------
def test_bad_names_are_clear_errors():
    with pytest.raises(TaxonomyError, match=r"unknown platform 'kuka'; known platforms: ") as err:
        MigaEnv(platform="kuka", gripper="franka_hand")
    listed = str(err.value).split("known platforms: ", 1)[1].split(", ")
    assert set(listed) == set(default_taxonomy().platform_names)
    with pytest.raises(TaxonomyError, match=r"unknown gripper instance 'barrett_hand'.*franka_hand"):
        MigaEnv(platform="ur5", gripper="barrett_hand")
    with pytest.raises(ValueError, match=r"unknown task 'NoSuchTask'.*Minimal"):
        MigaEnv(task="NoSuchTask")
    with pytest.raises(ValueError, match="obs_type"):
        MigaEnv(obs_type="pointcloud")
    with pytest.raises(ValueError, match="render_mode"):
        MigaEnv(render_mode="human")
    with pytest.raises(ValueError, match="image_size"):
        MigaEnv(image_size=0)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_action_leaves_state_untouched(bad):
    env = make_env(obs_type="state")
    env.reset(seed=0)
    env.step(np.full(7, 0.01, np.float32))
    qpos, qvel, t, ctrl = env.data.qpos.copy(), env.data.qvel.copy(), env.data.time, env.data.ctrl.copy()
    goal = env.controller.goal_pos.copy()
    action = np.zeros(7, np.float32)
    action[2] = bad
    with pytest.raises(ValueError, match="NaN or inf"):
        env.step(action)
    np.testing.assert_array_equal(env.data.qpos, qpos)
    np.testing.assert_array_equal(env.data.qvel, qvel)
    np.testing.assert_array_equal(env.data.ctrl, ctrl)
    np.testing.assert_array_equal(env.controller.goal_pos, goal)
    assert env.data.time == t
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(6))
    env.close()


def test_out_of_range_actions_are_clipped():
    a, b = make_env(), make_env()
    a.reset(seed=0)
    b.reset(seed=0)
    big = np.array([1.0, -1.0, 0.5, 3.0, -3.0, 2.0, 7.0], np.float32)
    a.step(big)
    b.step(np.clip(big, a.action_space.low, a.action_space.high))
    np.testing.assert_array_equal(a.data.qpos, b.data.qpos)
    np.testing.assert_allclose(a.action_space.high, [0.05, 0.05, 0.05, 0.3, 0.3, 0.3, 1.0])


# --- import hygiene -------------------------------------------------------------------------------
def test_import_sets_egl_and_never_imports_torch_or_lerobot():
    code = (
        "import os, sys; os.environ.pop('MUJOCO_GL', None); os.environ.pop('PYOPENGL_PLATFORM', None)\n"
        "import miga_envs, miga_envs.env, miga_envs.gallery\n"
        "assert os.environ['MUJOCO_GL'] == 'egl' and os.environ['PYOPENGL_PLATFORM'] == 'egl'\n"
        "bad = [m for m in sys.modules if m.split('.')[0] in ('torch', 'lerobot', 'gymnasium_robotics')]\n"
        "assert not bad, bad\n"
    )
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM")}
    subprocess.run([sys.executable, "-c", code], check=True, env=env)
