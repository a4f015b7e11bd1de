"""A digest of what the simulator and its experts do, to show that a refactor changed nothing.

For every registered task, every gripper instance of a type it supports (with a model) and one
platform per instance (the platforms taken in turn, franka_panda where the task refuses the turn's
one), two seeded expert episodes, each in one of four modes taken in turn (nominal, noise 1.0, the
``wrong_strategy`` failure, the ``early_release`` failure): the sha256 of the episode's actions,
observations (state), sub-step labels and last ``info``, with its success and length. Then one
rendered reset per task (camera pixels and ``env.render()``). Run it on two trees and compare:

    python scripts/behaviour_digest.py --out=/tmp/after.json
    PYTHONPATH=/path/to/old/checkout/src python scripts/behaviour_digest.py --out=/tmp/before.json
    python scripts/behaviour_digest.py --compare='[/tmp/before.json,/tmp/after.json]'

``--compare`` exits 1 and names every entry that differs (or is missing on one side). A full run
is about 780 episodes and 37 renders: about 70 s on 2 cores (``--workers=2``).
"""

from __future__ import annotations

import hashlib
import json
import os
import sys
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

os.environ.setdefault("MUJOCO_GL", "egl")

from miga_cli import parse

#: the expert's options of each mode (``make_expert`` keywords)
MODES: dict[str, dict[str, Any]] = {
    "nominal": {"noise": 0.0},
    "noisy": {"noise": 1.0},
    "wrong_strategy": {"noise": 0.5, "failure": "wrong_strategy"},
    "early_release": {"noise": 0.3, "failure": "early_release"},
}
PLATFORM_TURNS = ("franka_panda", "ur5", "xarm7", "ur10", "so101")
SEEDS = (3, 4)


@dataclass
class DigestConfig:
    """The flags of scripts/behaviour_digest.py."""

    # where to write the digest (JSON: entry -> "success steps sha256")
    out: Path | None = None
    # task names to digest (default: every registered task)
    tasks: list[str] = field(default_factory=list)
    # worker processes for the episodes
    workers: int = 2
    # two digest files to compare instead: exit 1 naming what differs
    compare: list[Path] = field(default_factory=list)


def episode_cells(tasks: list[str] | None = None) -> list[tuple[str, str, str, str, int]]:
    """(task, gripper instance, platform, mode, seed) of every digested episode, in a fixed order."""
    import miga_envs
    from miga_envs.grippers import GRIPPERS
    from miga_envs.robots import gripper_fits
    from miga_taxonomy import default_taxonomy

    tax = default_taxonomy()
    cells = []
    for t in miga_envs.list_tasks():
        if tasks and t["name"] not in tasks:
            continue
        cls = miga_envs.get_task_class(t["name"])
        instances = [
            n for n in tax.instance_names if n in GRIPPERS and tax.type_of(n) in t["supported_gripper_types"]
        ]
        for i, instance in enumerate(instances):
            platform = PLATFORM_TURNS[i % len(PLATFORM_TURNS)]
            runnable = platform in cls.supported_platforms() and gripper_fits(platform, instance)
            if not runnable or cls.cell_support(instance, platform) is not None:
                platform = "franka_panda"
            if cls.cell_support(instance, platform) is not None:
                continue
            for k, seed in enumerate(SEEDS):
                mode = list(MODES)[(i + k) % len(MODES)]
                cells.append((t["name"], instance, platform, mode, seed))
    return cells


def _feed(h: Any, value: Any) -> None:
    import numpy as np

    if isinstance(value, dict):
        for key in sorted(value):
            h.update(key.encode())
            _feed(h, value[key])
        return
    array = np.asarray(value)
    if array.dtype == object:
        raise TypeError(f"cannot digest an object array: {value!r}")
    h.update(array.tobytes())


def digest_episode(cell: tuple[str, str, str, str, int]) -> tuple[str, str]:
    """One seeded expert episode of ``cell``: its entry name and "success steps sha256"."""
    import gymnasium as gym

    import miga_envs  # noqa: F401  (registers the envs in a worker process)
    from miga_envs.rollout import run_expert_episode

    task, instance, platform, mode, seed = cell
    env = gym.make(f"miga/{task}-v0", platform=platform, gripper=instance, obs_type="state")
    try:
        ep = run_expert_episode(env, seed, actions=True, observations=True, **MODES[mode])
    finally:
        env.close()
    h = hashlib.sha256()
    _feed(h, ep.actions)
    for obs in ep.observations:
        _feed(h, obs)
    h.update(json.dumps([str(label) for label in ep.substeps]).encode())
    h.update(json.dumps(ep.info, sort_keys=True, default=str).encode())
    return " ".join(map(str, cell)), f"{ep.success} {ep.steps} {h.hexdigest()}"


def digest_renders(tasks: list[str] | None = None) -> dict[str, str]:
    """The sha256 of each task's rendered reset (seed 5, franka_panda, its first runnable gripper)."""
    import gymnasium as gym
    import numpy as np

    import miga_envs
    from miga_envs.grippers import GRIPPERS
    from miga_taxonomy import default_taxonomy

    tax = default_taxonomy()
    out = {}
    for t in miga_envs.list_tasks():
        if tasks and t["name"] not in tasks:
            continue
        cls = miga_envs.get_task_class(t["name"])
        gripper = next(
            n
            for n in tax.instance_names
            if n in GRIPPERS
            and tax.type_of(n) in t["supported_gripper_types"]
            and cls.cell_support(n, "franka_panda") is None
        )
        env = gym.make(
            f"miga/{t['name']}-v0",
            platform="franka_panda",
            gripper=gripper,
            obs_type="pixels_agent_pos",
            image_size=64,
            render_mode="rgb_array",
        )
        obs, _ = env.reset(seed=5)
        h = hashlib.sha256()
        for camera in sorted(obs["pixels"]):
            h.update(np.asarray(obs["pixels"][camera]).tobytes())
        h.update(np.asarray(env.render()).tobytes())
        env.close()
        out[f"render {t['name']} {gripper}"] = h.hexdigest()
    return out


def behaviour_digest(tasks: list[str] | None = None, workers: int = 2) -> dict[str, str]:
    """Every entry of the digest (episodes, then renders)."""
    cells = episode_cells(tasks)
    if workers > 1:
        with ProcessPoolExecutor(workers) as pool:
            episodes = dict(pool.map(digest_episode, cells))
    else:
        episodes = dict(map(digest_episode, cells))
    return {**episodes, **digest_renders(tasks)}


def compare(a: dict[str, str], b: dict[str, str]) -> list[str]:
    """The entries that differ between two digests, or are in only one, as lines to print."""
    lines = [f"{k}: {a[k]} != {b[k]}" for k in sorted(a.keys() & b.keys()) if a[k] != b[k]]
    lines += [f"{k}: only in the first" for k in sorted(a.keys() - b.keys())]
    lines += [f"{k}: only in the second" for k in sorted(b.keys() - a.keys())]
    return lines


def main(argv: list[str] | None = None) -> int:
    args = parse(DigestConfig, argv, prog="scripts/behaviour_digest.py", description=__doc__)
    if args.compare:
        if len(args.compare) != 2:
            print("scripts/behaviour_digest.py: error: --compare takes two digest files", file=sys.stderr)
            return 2
        first, second = (json.loads(Path(p).read_text()) for p in args.compare)
        diff = compare(first, second)
        print("\n".join(diff) if diff else f"identical: {len(first)} entries")
        return 1 if diff else 0
    import miga_envs

    known = [t["name"] for t in miga_envs.list_tasks()]
    unknown = [t for t in args.tasks if t not in known]
    if unknown:
        print(
            f"scripts/behaviour_digest.py: error: --tasks: unknown task(s) {', '.join(unknown)}; "
            f"registered: {', '.join(known)}",
            file=sys.stderr,
        )
        return 2
    digest = behaviour_digest(args.tasks or None, args.workers)
    text = json.dumps(digest, indent=0, sort_keys=True)
    if args.out is None:
        print(text)
    else:
        args.out.write_text(text + "\n")
        successes = sum(v.startswith("True") for v in digest.values())
        print(f"wrote {len(digest)} entries ({successes} successful episodes) to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
