"""The MiGA benchmark protocol: which cells are evaluated, on which seeds, for how many episodes.

A *cell* is one (task, platform, gripper instance) triple; lerobot-eval reports it as the task group
``<Task>__<platform>__<gripper>`` (:func:`cell_name`).

**Seeds.** Every evaluation episode of a cell resets its env with
``eval_seed(cell, s) = 2**31 + h(cell, s)``, where ``s`` is the seed lerobot-eval hands that episode
(``--seed`` + episode number, LeRobot's own counting, default ``--seed=1000``) and ``h`` is a
31-bit hash. Evaluation seeds therefore lie in ``[2**31, 2**32)``, while every reset seed
``miga-generate`` uses lies in ``[0, 2**31)`` (its per-episode seeds are masked to 31 bits): no
benchmark episode replays a training demonstration. The seeds depend on the cell and the episode
number only, not on the batch size, the order of the cells or how they are split over machines.

**Presets.** :data:`PRESETS` names the selections of the benchmark; ``paper_sim`` is the paper's
simulation setting (its two simulated platforms, Franka Panda and UR10, every gripper instance of
the taxonomy that a task supports, every benchmark task).
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass, field

import numpy as np

from miga_taxonomy import TASK_CATEGORIES

#: first evaluation seed; miga-generate's reset seeds are all below it
EVAL_SEED_BASE = 1 << 31
#: extra word of the seed hash (a new protocol version changes it, and every evaluation seed)
PROTOCOL_VERSION = 1
PROTOCOL_NAME = f"miga-benchmark-v{PROTOCOL_VERSION}"
#: the episodes per cell a benchmark run uses unless told otherwise
DEFAULT_EPISODES_PER_CELL = 50
#: LeRobot's default ``--seed`` of lerobot-eval: the first episode number of every cell
DEFAULT_START_SEED = 1000
#: the paper's Table 2 columns, in order
CATEGORY_COLUMNS = TASK_CATEGORIES
CELL_SEPARATOR = "__"


class BenchmarkError(ValueError):
    """A benchmark selection, preset or result that cannot be used (the message says what can)."""


def cell_name(task: str, platform: str, gripper: str) -> str:
    """The task group name of a cell in lerobot-eval's ``eval_info.json``."""
    return CELL_SEPARATOR.join((task, platform, gripper))


def parse_cell_name(name: str) -> tuple[str, str, str]:
    """``(task, platform, gripper)`` of a task group name written by :func:`cell_name`."""
    parts = name.split(CELL_SEPARATOR)
    if len(parts) != 3 or not all(parts):
        raise BenchmarkError(
            f"task group {name!r} is not a MiGA cell name (expected <Task>__<platform>__<gripper>, "
            "as lerobot-eval --env.type=miga writes them)"
        )
    return parts[0], parts[1], parts[2]


def eval_seed(cell: str, seed: int) -> int:
    """The reset seed of episode ``seed`` (lerobot-eval's per-episode seed) of ``cell``."""
    if int(seed) < 0:
        raise BenchmarkError(f"evaluation seeds must be non-negative, got {seed}")
    ss = np.random.SeedSequence([zlib.crc32(cell.encode()), int(seed), PROTOCOL_VERSION])
    return EVAL_SEED_BASE + int(ss.generate_state(1, dtype=np.uint32)[0] & 0x7FFFFFFF)


def cell_seeds(cell: str, n_episodes: int, start_seed: int = DEFAULT_START_SEED) -> list[int]:
    """The reset seeds of the first ``n_episodes`` benchmark episodes of ``cell``."""
    return [eval_seed(cell, start_seed + k) for k in range(n_episodes)]


def is_eval_seed(seed: int) -> bool:
    """Whether ``seed`` lies in the evaluation range ``[2**31, 2**32)``."""
    return EVAL_SEED_BASE <= int(seed) < (1 << 32)


@dataclass(frozen=True)
class Preset:
    """A named benchmark selection (the ``--env.task / grippers / platforms`` of lerobot-eval)."""

    name: str
    description: str
    task: str
    platforms: tuple[str, ...]
    #: gripper instances; empty: every instance of the taxonomy (each task keeps those it supports)
    grippers: tuple[str, ...] = ()
    n_episodes: int = DEFAULT_EPISODES_PER_CELL
    extra: dict = field(default_factory=dict)

    def resolved_grippers(self) -> list[str]:
        if self.grippers:
            return list(self.grippers)
        from miga_taxonomy import default_taxonomy

        return list(default_taxonomy().instance_names)


#: the gripper instances of the paper's simulated benchmark (the taxonomy also holds add-on grippers
#: of LeRobot's small arms, which are not part of it)
PAPER_GRIPPERS = (
    "franka_hand",
    "robotiq_2f85",
    "robotiq_3f",
    "soft_2f",
    "ur10_suction_cup",
    "cobot_pump",
    "inspire_hand",
    "shadow_hand",
)

PRESETS: dict[str, Preset] = {
    p.name: p
    for p in (
        Preset(
            "paper_sim",
            "the paper's simulation setting: every benchmark task on Franka Panda and UR10 with every "
            "gripper instance a task supports",
            task="all",
            platforms=("franka_panda", "ur10"),
            grippers=PAPER_GRIPPERS,
        ),
        Preset(
            "franka",
            "every benchmark task on Franka Panda with every gripper instance of the paper a task supports",
            task="all",
            platforms=("franka_panda",),
            grippers=PAPER_GRIPPERS,
        ),
        Preset(
            "smoke",
            "one episode of every benchmark task with a parallel jaw and a suction cup on Franka Panda "
            "(checks the wiring, not a result)",
            task="all",
            platforms=("franka_panda",),
            grippers=("franka_hand", "ur10_suction_cup"),
            n_episodes=1,
        ),
    )
}


def get_preset(name: str) -> Preset:
    """The preset called ``name`` (a clear error lists the known ones)."""
    try:
        return PRESETS[name]
    except KeyError:
        raise BenchmarkError(f"unknown benchmark preset {name!r}; known: {', '.join(PRESETS)}") from None
