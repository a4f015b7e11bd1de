"""The expert machinery: sub-step phases, the :class:`Expert` state machine, the strategy registry.

See the package docstring (:mod:`miga_envs.experts`) for the full guide.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

from miga_envs.errors import MigaEnvError
from miga_envs.experts.geometry import (
    GripperProfile,
    delta_action,
    gripper_profile,
    quat_to_mat,
    rotation_error,
)
from miga_taxonomy import default_taxonomy

#: failure modes an expert can inject (annotated failure demonstrations)
FAILURE_MODES = ("early_release", "missed_grasp", "wrong_strategy")
FAILURE_DESCRIPTIONS = {
    "early_release": "the gripper opens (or vents) while lifting and drops the object",
    "missed_grasp": "the gripper closes short of the grasp pose and misses the object",
    "wrong_strategy": "the strategy of another gripper type is used",
}
#: distance (m) the grasp pose is pulled back along the approach axis for ``missed_grasp``
MISS_DISTANCE = 0.06
#: fraction of a ``lift`` move after which ``early_release`` opens the gripper
EARLY_RELEASE_AT = 0.35
#: noise scales for ``noise=1.0``: action noise std on free-space moves (m per step), and the
#: default waypoint jitter (m) of phases that declare ``jitter``
ACTION_NOISE_STD = 0.003
ROT_NOISE_STD = 0.01

Target = np.ndarray | Sequence[float] | Callable[["Expert"], Any]


class ExpertError(MigaEnvError, ValueError):
    """Bad expert request (no strategy for a task / gripper type, unknown failure mode, ...)."""


def resolve(value: Target | None, ex: Expert):
    if value is None:
        return None
    if callable(value):
        value = value(ex)
    return None if value is None else np.asarray(value, dtype=float)


# --- phases (sub-steps) ---------------------------------------------------------------------------
class Phase:
    """One sub-step of a strategy: a label, a description and a controller that runs until done.

    Subclasses implement :meth:`begin` (called once when the phase starts) and :meth:`step`
    (returns the action and whether the phase is finished). ``max_steps`` bounds every phase.
    """

    def __init__(
        self,
        label: str,
        description: str = "",
        max_steps: int = 100,
        until: Callable[[Expert], bool] | None = None,
    ) -> None:
        self.label = label
        self.description = description or label.replace("_", " ")
        self.max_steps = int(max_steps)
        self.until = until
        self.t = 0

    def begin(self, ex: Expert) -> None:
        self.t = 0

    def step(self, ex: Expert) -> tuple[np.ndarray, bool]:  # pragma: no cover - abstract
        raise NotImplementedError

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.label!r})"


class MoveTo(Phase):
    """Move the tcp to a pose: a P-controller on the measured tcp, straight-line, speed-limited.

    - ``pos``: world tcp target (3,) or a callable ``f(expert) -> (3,)``;
    - ``rot``: target rotation matrix, a callable, or ``None`` (keep the orientation the phase
      starts with);
    - ``grip``: gripper command held during the move (``None``: keep the last one);
    - ``track``: re-evaluate callables every step (follow a moving object) instead of once at
      :meth:`begin`;
    - ``speed`` / ``rot_speed``: largest step (m, rad) per control step;
    - ``tol`` / ``rot_tol``: the phase ends when the tcp is this close (for ``settle`` steps);
    - ``jitter``: waypoint noise (m, uniform per axis, times the expert's ``noise``), drawn at begin;
    - ``free``: a free-space move (the expert's action noise applies);
    - ``role``: ``"reach"`` (the move onto the grasp pose: ``missed_grasp`` stops short of it),
      ``"lift"`` (``early_release`` opens the gripper part-way), or ``None``;
    - ``stall``: also end when the tcp has moved less than 1 mm over this many steps (a target
      the controller clamps, e.g. below the table's virtual floor, or a move blocked by contact).
    """

    def __init__(
        self,
        label: str,
        pos: Target,
        rot: Target | None = None,
        grip: float | None = -1.0,
        *,
        speed: float = 0.03,
        rot_speed: float = 0.25,
        tol: float = 0.004,
        rot_tol: float = 0.04,
        settle: int = 1,
        max_steps: int = 100,
        track: bool = False,
        jitter: float = 0.0,
        free: bool = False,
        role: str | None = None,
        description: str = "",
        until: Callable[[Expert], bool] | None = None,
        stall: int = 0,
    ) -> None:
        super().__init__(label, description, max_steps, until)
        self.stall = int(stall)
        self.pos, self.rot, self.grip = pos, rot, grip
        self.speed, self.rot_speed, self.tol, self.rot_tol = speed, rot_speed, tol, rot_tol
        self.settle, self.track, self.jitter, self.free, self.role = int(settle), track, jitter, free, role

    def _targets(self, ex: Expert) -> None:
        p = resolve(self.pos, ex)
        R = resolve(self.rot, ex)
        self.target_pos = p if p is not None else ex.tcp_pos
        self.target_mat = R if R is not None else self._start_mat
        if self.role == "reach" and ex.failure == "missed_grasp":
            self.target_pos = self.target_pos - MISS_DISTANCE * self.target_mat[:, 2]

    def begin(self, ex: Expert) -> None:
        super().begin(ex)
        self._start_mat = ex.tcp_mat
        self._start_pos = ex.tcp_pos
        self._jit = ex.jitter(self.jitter)
        self._in_tol = 0
        self._trail: list[np.ndarray] = []
        self._targets(ex)

    def step(self, ex: Expert) -> tuple[np.ndarray, bool]:
        if self.track and self.t > 0:
            self._targets(ex)
        p, R = ex.tcp_pos, ex.tcp_mat
        err = self.target_pos + self._jit - p
        rerr = rotation_error(self.target_mat, R)
        grip = ex.grip if self.grip is None else self.grip
        if self.role == "lift" and ex.failure == "early_release" and not ex.released:
            total = float(np.linalg.norm(self.target_pos - self._start_pos))
            done_frac = float(np.linalg.norm(p - self._start_pos)) / max(total, 1e-6)
            if done_frac >= EARLY_RELEASE_AT:
                ex.released = True
        if ex.released:
            grip = ex.profile.open_cmd
            ex.label_override = "early_release"
        a = delta_action(err, rerr, grip, ex.speed_scale * self.speed, self.rot_speed)
        if self.free and ex.noise > 0:
            a[:3] += ex.rng.normal(0.0, ACTION_NOISE_STD * ex.noise, 3)
            a[3:6] += ex.rng.normal(0.0, ROT_NOISE_STD * ex.noise, 3)
        close = np.linalg.norm(err) < self.tol and np.linalg.norm(rerr) < self.rot_tol
        self._in_tol = self._in_tol + 1 if close else 0
        stalled = False
        if self.stall > 0:
            self._trail.append(p)
            if len(self._trail) > self.stall:
                stalled = float(np.linalg.norm(self._trail[-1] - self._trail[-1 - self.stall])) < 0.001
        return a, self._in_tol >= self.settle or stalled


class Actuate(Phase):
    """Hold the arm still and set the gripper command (close, open, vacuum on / off), then wait.

    ``steps=None`` waits the profile's close / open time; a closing finger gripper then also
    waits (up to twice as long) until its opening reading has stopped changing, so a slow hand
    has finished closing before the lift starts. An int waits exactly that many control steps.
    """

    def __init__(
        self,
        label: str,
        grip: float,
        steps: int | None = None,
        description: str = "",
        until: Callable[[Expert], bool] | None = None,
    ) -> None:
        super().__init__(label, description, max_steps=10**6, until=until)
        self.grip_cmd = grip
        self.steps = steps

    def begin(self, ex: Expert) -> None:
        super().begin(ex)
        self.adaptive = self.steps is None and self.grip_cmd > 0 and not ex.profile.is_suction
        if self.steps is None:
            self.n = ex.profile.close_steps if self.grip_cmd > 0 else ex.profile.open_steps
        else:
            self.n = int(self.steps)
        self._last_open = None
        self._still = 0

    def step(self, ex: Expert) -> tuple[np.ndarray, bool]:
        grip = ex.profile.open_cmd if ex.released else self.grip_cmd
        a = np.zeros(7, dtype=np.float32)
        a[6] = grip
        if not self.adaptive:
            return a, self.t + 1 >= self.n
        opening = float(ex.env.gripper.state(ex.env.data)[0])
        if self._last_open is not None and abs(opening - self._last_open) < 0.004:
            self._still += 1
        else:
            self._still = 0
        self._last_open = opening
        done = (self.t + 1 >= self.n and self._still >= 2) or self.t + 1 >= 2 * self.n
        return a, done


class Hold(Actuate):
    """Keep the arm and the gripper as they are for ``steps`` control steps."""

    def __init__(self, label: str, steps: int, grip: float | None = None, description: str = "") -> None:
        super().__init__(label, 0.0, steps, description)
        self.keep = grip

    def step(self, ex: Expert) -> tuple[np.ndarray, bool]:
        self.grip_cmd = ex.grip if self.keep is None else self.keep
        return super().step(ex)


class Call(Phase):
    """Run ``fn(expert)`` once (bookkeeping, e.g. remember a pose); takes no control step."""

    instant = True

    def __init__(self, label: str, fn: Callable[[Expert], None]) -> None:
        super().__init__(label, max_steps=1)
        self.fn = fn

    def step(self, ex: Expert) -> tuple[np.ndarray, bool]:  # pragma: no cover - never stepped
        raise RuntimeError("Call phases take no control step")


class Later(Phase):
    """Phases planned when they are reached: ``build(expert) -> list[Phase]`` runs again from the
    live state when the plan gets here (e.g. pick the box once the board on it is out of the way)
    and its phases replace this one. ``preview`` (a plan from the state at construction) gives
    the labels :attr:`Expert.substeps` lists in advance."""

    def __init__(self, build: Callable[[Expert], list[Phase]], ex: Expert | None = None) -> None:
        super().__init__("later", max_steps=1)
        self.build = build
        self.preview: list[Phase] = list(build(ex)) if ex is not None else []

    def step(self, ex: Expert) -> tuple[np.ndarray, bool]:  # pragma: no cover - replaced on entry
        raise RuntimeError("Later phases are replaced when reached")


# --- strategies ---------------------------------------------------------------------------------
@dataclass(frozen=True)
class Strategy:
    """A named, gripper-type-specific way of solving a task.

    ``build(expert) -> list[Phase]`` returns the phases of one episode; it runs at the start of
    every episode (it may read the object poses: the expert exposes privileged state).
    """

    task: str
    name: str
    gripper_types: tuple[str, ...]
    build: Callable[[Expert], list[Phase]]
    description: str = ""
    default: bool = True


#: (task, strategy name) -> Strategy
STRATEGIES: dict[tuple[str, str], Strategy] = {}


def register_strategy(
    task: str, name: str, gripper_types: Sequence[str], description: str = "", default: bool = True
):
    """Decorator: register ``build(expert) -> list[Phase]`` as strategy ``name`` of ``task`` for
    ``gripper_types``. The strategy registered with ``default=True`` for a (task, type) is what
    :func:`make_expert` uses without ``strategy=``; a (task, type) has at most one, so which
    module loads first never decides it (a second default is an :class:`ExpertError`)."""
    types = tuple(gripper_types)
    known = default_taxonomy().type_names
    bad = [t for t in types if t not in known]
    if bad or not types:
        raise ExpertError(f"strategy {task}:{name}: unknown gripper types {bad}; valid: {', '.join(known)}")

    def _register(build: Callable[[Expert], list[Phase]]):
        desc = description or (build.__doc__ or "").strip().split("\n")[0]
        if default:
            for other in STRATEGIES.values():
                shared = [t for t in types if t in other.gripper_types]
                if other.task == task and other.name != name and other.default and shared:
                    raise ExpertError(
                        f"strategy {task}:{name}: {task}:{other.name} is already the default for "
                        f"{', '.join(shared)}; a (task, gripper type) has one default strategy: register "
                        f"one of them with default=False (a baseline) or narrow its gripper types"
                    )
        STRATEGIES[(task, name)] = Strategy(task, name, types, build, desc, default)
        return build

    return _register


def list_strategies(task: str | None = None, gripper_type: str | None = None) -> list[Strategy]:
    """Registered strategies (of ``task``, for ``gripper_type``), defaults first."""
    out = [
        s
        for s in STRATEGIES.values()
        if (task is None or s.task == task) and (gripper_type is None or gripper_type in s.gripper_types)
    ]
    return sorted(out, key=lambda s: not s.default)


def strategies_for(task: str, gripper_type: str) -> list[str]:
    """Names of the strategies written for ``gripper_type`` on ``task`` (the default first)."""
    return [s.name for s in list_strategies(task, gripper_type)]


def get_strategy(task: str, name: str) -> Strategy:
    if (task, name) not in STRATEGIES:
        names = sorted(s.name for s in list_strategies(task))
        raise ExpertError(
            f"task {task!r} has no expert strategy {name!r}; strategies of {task!r}: {', '.join(names) or '(none)'}"
        )
    return STRATEGIES[(task, name)]


# --- the expert ---------------------------------------------------------------------------------
@dataclass
class _Plan:
    phases: list[Phase] = field(default_factory=list)
    index: int = 0


class Expert:
    """A scripted, privileged expert: one strategy's phases run as a state machine.

    ``act(obs)`` returns a float32 (7,) action inside the env's action space; ``substep`` is the
    label of the phase that produced the last action (before the first ``act``: the first
    phase's). A new episode (the env's step counter went back) re-plans automatically; ``reset()``
    forces it.
    """

    def __init__(
        self,
        env,
        strategy: Strategy,
        noise: float = 0.0,
        seed: int | None = None,
        failure: str | None = None,
        requested_strategy: str | None = None,
    ) -> None:
        self.env = env.unwrapped
        self.strategy_spec = strategy
        self.strategy = strategy.name
        self.noise = float(noise)
        self.failure = failure
        self.failure_mode = failure or ""
        self.rng = np.random.default_rng(seed)
        self.profile: GripperProfile = gripper_profile(self.env)
        self.gripper_type = self.profile.gripper_type
        self.requested_strategy = requested_strategy
        self.memory: dict[str, Any] = {}
        self._last_env_step = -1
        self._started = False
        self.reset()

    # --- privileged state ---------------------------------------------------------------------
    @property
    def tcp_pos(self) -> np.ndarray:
        return self.env.tcp_pose()[0]

    @property
    def tcp_mat(self) -> np.ndarray:
        return self.env.tcp_pose()[1]

    @property
    def table_top_z(self) -> float:
        return float(self.env.table_top_z)

    @property
    def task(self):
        """The env's :class:`~miga_envs.tasks.base.Task` (objects, sizes, fixtures)."""
        return self.env.task_def

    def obj_pos(self, name: str) -> np.ndarray:
        return self.env.object_pose(name)[0]

    def obj_quat(self, name: str) -> np.ndarray:
        return self.env.object_pose(name)[1]

    def obj_mat(self, name: str) -> np.ndarray:
        return quat_to_mat(self.obj_quat(name))

    def jitter(self, scale: float) -> np.ndarray:
        """Uniform waypoint noise in [-scale, scale]^3 times the expert's noise level."""
        if scale <= 0 or self.noise <= 0:
            return np.zeros(3)
        return self.rng.uniform(-1.0, 1.0, 3) * scale * self.noise

    # --- state machine ------------------------------------------------------------------------
    def reset(self) -> None:
        """Plan a new episode from the env's current state."""
        self.memory = {}
        self.released = False
        self.label_override: str | None = None
        self.grip = self.profile.open_cmd
        self.done = False
        # per-episode speed variation (demonstrations differ in timing)
        self.speed_scale = (
            float(1.0 + 0.15 * self.noise * self.rng.uniform(-1.0, 1.0)) if self.noise > 0 else 1.0
        )
        phases = list(self.strategy_spec.build(self))
        if not phases:
            raise ExpertError(f"strategy {self.strategy!r} planned no phases")
        self._plan = _Plan(phases)
        self._begun = False
        self.substep = self._first_label(phases)

    @staticmethod
    def _first_label(phases: list[Phase]) -> str:
        for p in phases:
            if isinstance(p, Later) and p.preview:
                return Expert._first_label(p.preview)
            if not isinstance(p, Call | Later):
                return p.label
        return phases[0].label

    @property
    def phases(self) -> list[Phase]:
        return self._plan.phases

    def _flat_phases(self) -> list[Phase]:
        out: list[Phase] = []
        for p in self._plan.phases:
            out.extend(p.preview if isinstance(p, Later) else [p])
        return out

    @property
    def substeps(self) -> tuple[str, ...]:
        """The ordered sub-step labels of the current plan (each once)."""
        out: list[str] = []
        for p in self._flat_phases():
            if not isinstance(p, Call | Later) and p.label not in out:
                out.append(p.label)
        if self.failure == "early_release" and "early_release" not in out:
            out.append("early_release")
        return tuple(out)

    @property
    def substep_descriptions(self) -> dict[str, str]:
        d: dict[str, str] = {}
        for p in self._flat_phases():
            if not isinstance(p, Call | Later):
                d.setdefault(p.label, p.description)
        if self.failure == "early_release":
            d.setdefault("early_release", FAILURE_DESCRIPTIONS["early_release"])
        return d

    def _enter(self) -> None:
        """Begin the current phase (running instant ``Call`` phases on the way)."""
        plan = self._plan
        while plan.index < len(plan.phases) and isinstance(plan.phases[plan.index], Call | Later):
            ph = plan.phases[plan.index]
            if isinstance(ph, Later):
                plan.phases[plan.index : plan.index + 1] = list(ph.build(self))
                continue
            ph.fn(self)
            plan.index += 1
        if plan.index < len(plan.phases):
            plan.phases[plan.index].begin(self)

    def act(self, obs: dict | None = None) -> np.ndarray:
        steps = self.env.elapsed_steps
        if self._started and steps <= self._last_env_step:
            self.reset()  # a new episode
        if not self._started:
            self._started = True
            self.reset()  # plan from the state the first observation shows
        self._last_env_step = steps
        plan = self._plan
        if not self._begun:
            self._begun = True
            self._enter()
        while plan.index < len(plan.phases):
            phase = plan.phases[plan.index]
            self.label_override = None
            if phase.until is not None and phase.t > 0 and phase.until(self):
                plan.index += 1
                self._enter()
                continue
            action, finished = phase.step(self)
            phase.t += 1
            self.substep = self.label_override or phase.label
            self.grip = float(action[6])
            if finished or phase.t >= phase.max_steps:
                plan.index += 1
                self._enter()
            return np.asarray(action, dtype=np.float32)
        # all phases done: hold the pose and the grip
        self.done = True
        a = np.zeros(7, dtype=np.float32)
        a[6] = self.profile.open_cmd if self.released else self.grip
        return a

    def __repr__(self) -> str:
        return (
            f"Expert(task={self.env.task!r}, gripper={self.env.gripper_name!r}, strategy={self.strategy!r}, "
            f"noise={self.noise}, failure={self.failure!r})"
        )


def make_expert(
    env, noise: float = 0.0, seed: int | None = None, failure: str | None = None, strategy: str | None = None
) -> Expert:
    """The scripted expert of ``env``'s task for its gripper (see :mod:`miga_envs.experts`).

    - ``noise`` >= 0: 0 gives the nominal demonstration; 1 adds about 3 mm / step action noise on
      free-space moves, waypoint jitter of the phases that declare it, +-15 % speed;
    - ``seed``: seeds the expert's noise generator;
    - ``failure``: one of :data:`FAILURE_MODES` to produce an annotated failure demonstration
      (``expert.failure_mode`` names it);
    - ``strategy``: a strategy name registered for the task (any gripper type: the
      cross-strategy experiment runs a gripper with another type's strategy); default: the
      task's default strategy for the env's gripper type.
    """
    from miga_envs.env import MigaEnv

    u = env.unwrapped if isinstance(env, gym.Env) else env
    if not isinstance(u, MigaEnv):
        raise ExpertError(f"make_expert needs a miga_envs environment, got {type(u).__name__}")
    if noise is None or not math.isfinite(float(noise)) or float(noise) < 0:
        raise ExpertError(f"noise must be a finite number >= 0, got {noise!r}")
    if failure is not None and failure not in FAILURE_MODES:
        raise ExpertError(f"unknown failure mode {failure!r}; valid: {', '.join(FAILURE_MODES)} (or None)")
    load_builtin_strategies()
    task = u.task
    gtype = default_taxonomy().type_of(u.gripper_name)
    if strategy is not None:
        spec = get_strategy(task, strategy)
    else:
        names = strategies_for(task, gtype)
        if not names:
            mine = list_strategies(task)
            raise ExpertError(
                f"no expert strategy for task {task!r} with gripper type {gtype!r}; "
                + (
                    "strategies of this task: "
                    + ", ".join(f"{s.name} ({'/'.join(s.gripper_types)})" for s in mine)
                    if mine
                    else f"tasks with experts: {', '.join(sorted({s.task for s in STRATEGIES.values()}))}"
                )
            )
        spec = get_strategy(task, names[0])
    if failure == "wrong_strategy":
        others = [s for s in list_strategies(task) if gtype not in s.gripper_types and s.default]
        if not others:
            raise ExpertError(
                f"failure 'wrong_strategy': task {task!r} has no strategy written for another gripper type"
            )
        # prefer a strategy for the other contact mechanism (suction vs fingers): a finger
        # gripper run with another finger type's strategy may well still succeed
        contrast = [s for s in others if ("suction" in s.gripper_types) != (gtype == "suction")]
        pool = contrast or others
        rng = np.random.default_rng(seed)
        spec = pool[int(rng.integers(len(pool)))]
    return Expert(u, spec, noise=noise, seed=seed, failure=failure, requested_strategy=strategy)


def load_builtin_strategies() -> None:
    """Register the strategies shipped with the package: each lives in its task's module
    (``miga_envs.tasks.<category>.<task>``), so importing the tasks registers them."""
    import miga_envs.tasks  # noqa: F401  (registers every built-in task and its strategies)
