"""Forked workers after the parent rendered: they render (their own EGL context) instead of hanging,
and where the parent's GL state cannot be released, they refuse in one line naming the fix.

Each case runs in a fresh interpreter with a timeout, so a regression (the child waiting forever on
the parent's Mesa driver state) fails the test instead of stalling the run, and whatever GL state
this test process holds does not matter.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap

#: generous for two 32 px envs on a loaded CPU; a hang blows through it
TIMEOUT_S = 90


def _run(code: str) -> subprocess.CompletedProcess:
    """Run ``code`` in a new interpreter (its own process group: a hung forked child is killed too)."""
    env = dict(os.environ, MUJOCO_GL="egl", PYOPENGL_PLATFORM="egl")
    proc = subprocess.Popen(
        [sys.executable, "-c", textwrap.dedent(code)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        start_new_session=True,
    )
    try:
        out, err = proc.communicate(timeout=TIMEOUT_S)
    except subprocess.TimeoutExpired as timeout:
        os.killpg(proc.pid, signal.SIGKILL)
        out, err = proc.communicate()
        raise AssertionError(
            f"hung for {TIMEOUT_S} s (a forked child waiting on GL state?):\n{err[-3000:]}"
        ) from timeout
    return subprocess.CompletedProcess(proc.args, proc.returncode, out, err)


def test_fork_workers_render_after_the_parent_rendered():
    proc = _run(
        """
        import gymnasium as gym, numpy as np
        import miga_envs
        from miga_envs import rendering

        kw = dict(obs_type="rgb", image_size=32)
        env = gym.make("miga/Minimal-v0", **kw)
        ref = env.reset(seed=0)[0]["pixels"]["front"].copy()   # the parent renders: EGL is live
        assert rendering._LIVE and rendering._owns_egl_display
        vec = gym.make_vec("miga/Minimal-v0", num_envs=2, vectorization_mode="async",
                           vector_kwargs={"context": "fork"}, **kw)
        obs, _ = vec.reset(seed=[0, 0])
        assert all(p.__class__.__name__ == "ForkProcess" for p in vec.processes)
        # each forked worker built its own context and renders what the parent rendered
        assert np.array_equal(obs["pixels"]["front"][0], ref) and np.array_equal(obs["pixels"]["front"][1], ref)
        vec.close()
        # the parent's context was released at the fork; its next render builds a new one
        assert not rendering._LIVE
        again = env.reset(seed=0)[0]["pixels"]["front"]
        assert np.array_equal(again, ref) and rendering._LIVE
        print("ok")
        """
    )
    assert proc.returncode == 0 and proc.stdout.strip().endswith("ok"), proc.stderr[-3000:]


def test_fork_after_another_librarys_egl_display_raises_one_line():
    proc = _run(
        """
        import os, time
        import gymnasium as gym, mujoco
        import miga_envs
        from miga_envs.errors import MigaEnvError

        # mujoco's own Renderer initialises the EGL display: miga_envs does not own it, cannot
        # release it at the fork, and a forked child must not touch it
        model = mujoco.MjModel.from_xml_string("<mujoco><worldbody><geom size='1'/></worldbody></mujoco>")
        with mujoco.Renderer(model, 32, 32) as r:
            r.update_scene(mujoco.MjData(model))
            r.render()
            pid = os.fork()
            if pid == 0:
                env = gym.make("miga/Minimal-v0", obs_type="rgb", image_size=32)
                try:
                    env.reset(seed=0)
                except MigaEnvError as err:
                    print("refused:", err, flush=True)
                    os._exit(0)
                os._exit(3)
            _, status = os.waitpid(pid, 0)
            assert os.waitstatus_to_exitcode(status) == 0, status
            env = gym.make("miga/Minimal-v0", obs_type="state")  # no rendering: forks are fine
            vec = gym.make_vec("miga/Minimal-v0", num_envs=2, vectorization_mode="async",
                               vector_kwargs={"context": "fork"}, obs_type="state")
            assert vec.reset(seed=0)[0]["agent_pos"].shape == (2, 8)
            vec.close()
        """
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    lines = [line for line in proc.stdout.splitlines() if line.startswith("refused:")]
    assert len(lines) == 1, proc.stdout + proc.stderr[-3000:]
    assert "forked from a parent that had rendered" in lines[0] and 'context="spawn"' in lines[0], lines


def test_renderer_close_is_safe_at_interpreter_exit():
    # a renderer still alive at exit is collected after module globals are cleared: no
    # "Exception ignored in RGBDRenderer.__del__" noise
    proc = _run(
        """
        import gymnasium as gym, miga_envs
        env = gym.make("miga/Minimal-v0", obs_type="rgb", image_size=32)
        env.reset(seed=0)
        keep = env
        """
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "Exception ignored" not in proc.stderr, proc.stderr[-3000:]
