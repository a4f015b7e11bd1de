"""Control steps per second of miga/Minimal-v0 (franka_panda + franka_hand), 20 Hz control.

    MUJOCO_GL=egl python bench/bench_env_steps.py [--runs 5] [--steps 60]

Rows: the env with two 128x128 RGB-D cameras, the env with ``obs_type="state"``, and in-run
baselines on the same compiled model: raw physics (25 ``mj_step`` per control step, nothing
else), the controller alone (IK + physics), and rendering alone with our one-pass renderer and
with ``mujoco.Renderer`` (separate RGB and depth passes). Ratios are against robosuite 1.5's
Lift at 20 Hz on this kind of machine (about 10 steps/s with two 128x128 RGB-D cameras, about
120 without rendering); the goal is 2x.
"""

from __future__ import annotations

import os
import statistics
import time
from collections.abc import Sequence
from dataclasses import dataclass

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco
import numpy as np

from miga_cli import parse
from miga_envs.env import MigaEnv

ROBOSUITE_LIFT = {"rgbd": 10.0, "state": 120.0}
GOAL_RATIO = 2.0


def _rate(fn, n: int, runs: int) -> tuple[float, float]:
    """Median and min-max spread of calls per second over ``runs`` runs of ``n`` calls."""
    rates = []
    for _ in range(runs):
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        rates.append(n / (time.perf_counter() - t0))
    return statistics.median(rates), max(rates) - min(rates)


def bench(runs: int, steps: int, size: int) -> list[dict]:
    rows = []
    rng = np.random.default_rng(0)
    actions = [
        np.r_[rng.uniform(-0.01, 0.01, 3), rng.uniform(-0.05, 0.05, 3), rng.uniform(-1, 1)]
        for _ in range(997)
    ]

    def env_rate(obs_type: str, n: int) -> tuple[float, float, MigaEnv]:
        env = MigaEnv(platform="franka_panda", gripper="franka_hand", image_size=size, obs_type=obs_type)
        env.reset(seed=0)
        k = [0]

        def one():
            k[0] += 1
            _, _, _term, _trunc, _ = env.step(actions[k[0] % len(actions)])
            if k[0] % 100 == 0:
                env.reset()

        one()  # warm up (GL context, caches)
        rate, spread = _rate(one, n, runs)
        return rate, spread, env

    rate, spread, env = env_rate("rgbd", steps)
    rows.append(
        {
            "config": f"env, 2 cameras {size}x{size} RGB-D",
            "rate": rate,
            "spread": spread,
            "ref": ROBOSUITE_LIFT["rgbd"],
        }
    )
    model, data = env.model, env.data
    # one-pass renderer alone (both cameras, RGB + depth)
    r, s = _rate(lambda: env._render_frames(), steps, runs)
    rows.append({"config": "  render only: MjrContext, 1 pass/camera", "rate": r, "spread": s})
    # mujoco.Renderer: RGB and depth need two render passes per camera
    renderer = mujoco.Renderer(model, size, size)

    def classic():
        for cam in ("front", "wrist"):
            renderer.disable_depth_rendering()
            renderer.update_scene(data, cam)
            renderer.render()
            renderer.enable_depth_rendering()
            renderer.update_scene(data, cam)
            renderer.render()

    classic()
    r, s = _rate(classic, steps, runs)
    rows.append({"config": "  render only: mujoco.Renderer, 2 passes", "rate": r, "spread": s})
    renderer.close()
    env.close()

    rate, spread, env = env_rate("state", steps * 8)
    rows.append(
        {"config": "env, obs_type='state'", "rate": rate, "spread": spread, "ref": ROBOSUITE_LIFT["state"]}
    )
    model, data, n_sub = env.model, env.data, env.n_substeps

    def physics():
        for _ in range(n_sub):
            mujoco.mj_step(model, data)

    r, s = _rate(physics, steps * 8, runs)
    rows.append({"config": f"  baseline: raw physics ({n_sub} x mj_step)", "rate": r, "spread": s})

    def control():
        env._control_step(actions[0])

    r, s = _rate(control, steps * 8, runs)
    rows.append({"config": "  baseline: IK + physics (no obs)", "rate": r, "spread": s})
    env.close()
    return rows


@dataclass
class EnvStepsConfig:
    """The flags of bench_env_steps.py."""

    # runs per row (the median is reported)
    runs: int = 5
    # control steps per run (x8 for the state rows)
    steps: int = 60
    # pixels of each camera image (square)
    size: int = 128

    def __post_init__(self) -> None:
        for name in ("runs", "steps", "size"):
            if getattr(self, name) < 1:
                raise ValueError(f"--{name}={getattr(self, name)}: give a positive number")


def parse_args(argv: Sequence[str] | None = None) -> EnvStepsConfig:
    return parse(EnvStepsConfig, argv, prog="bench/bench_env_steps.py", description=__doc__)


def main(argv: Sequence[str] | None = None) -> None:
    args = parse_args(argv)
    rows = bench(args.runs, args.steps, args.size)
    print(f"miga/Minimal-v0, franka_panda + franka_hand, 20 Hz control; median of {args.runs} runs")
    print(f"1-min load average at the end: {os.getloadavg()[0]:.2f} (on a shared machine numbers are noisy)")
    print(
        f"{'configuration':45s} {'steps/s':>9s} {'ms/step':>8s} {'spread':>8s} {'vs robosuite':>13s} {'goal':>6s}"
    )
    for r in rows:
        ratio = f"{r['rate'] / r['ref']:.1f}x" if "ref" in r else ""
        goal = ("ok" if r["rate"] / r["ref"] >= GOAL_RATIO else "MISS") if "ref" in r else ""
        print(
            f"{r['config']:45s} {r['rate']:9.1f} {1000 / r['rate']:8.2f} {r['spread']:8.1f} {ratio:>13s} {goal:>6s}"
        )
    print(
        "robosuite 1.5 Lift @20 Hz reference: 10 steps/s (two 128x128 RGB-D cameras), 120 steps/s (no rendering)"
    )


if __name__ == "__main__":
    main()
