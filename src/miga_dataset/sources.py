"""Episode sources for ``miga-generate``: where demonstrations come from.

A source opens one *cell* (task x platform x gripper) at a time and plays episodes from
:class:`EpisodeSpec` s; the generator writes whatever it yields. Two sources ship here:

* :class:`ExpertSource` (``--source=expert``): the ``miga_envs`` gymnasium environments and their
  scripted gripper-specific experts (the only place in ``miga_dataset`` that touches the
  simulator, imported lazily inside its methods);
* :class:`SyntheticSource` (``--source=synthetic``): a deterministic, simulator-free stand-in with
  the same observation layout (RGB, depth in metres, 8-D state, 7-D action, sub-steps), used by
  the tests and benchmarks of the writer, resume, sharding and aggregation.

Action / state layout (``action_layout``, the simulator's own option): ``eef_delta`` (default) records
the 8-D eef state and the 7-D eef-delta action the experts play; ``joint_pos`` (the expert
source) records LeRobot's joint-position layout of the arm instead, named as the env's
``action_names`` / ``state_names`` in that layout: the state is the measured joints (degrees) and
``gripper.pos``, the action the servo targets each control step commanded (degrees) and the commanded
``gripper.pos``, i.e. what a LeRobot recording of the arm holds (the experts still drive the
``eef_delta`` layout; the env reports both).

Failure demonstrations: an episode drawn as a failure uses one of the experts' own failure modes
(``make_expert(..., failure="early_release" | "missed_grasp" | ...)``, ``--failure_modes``); where
none applies (and for the synthetic source) it gets an injected ``drop`` (the gripper
is forced open a few steps after it first closes; the recorded sub-step becomes
``injected_drop``). The success flag is always what the episode actually achieved.
"""

from __future__ import annotations

import abc
import zlib
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from miga_dataset.schema import MigaFormatError

INJECTED_DROP = "injected_drop"
INJECTED_DROP_DESCRIPTION = "injected failure: the gripper releases the object early"


@dataclass(frozen=True)
class Cell:
    task: str
    platform: str
    gripper: str

    @property
    def key(self) -> str:
        return f"{self.task}__{self.platform}__{self.gripper}"


@dataclass(frozen=True)
class EpisodeSpec:
    cell: Cell
    index: int  # episode number inside its cell
    seed: int
    inject_failure: bool
    attempt: int = 0


def episode_seed(base_seed: int, cell: Cell, index: int, attempt: int = 0) -> int:
    """Deterministic per-episode seed, independent of sharding, parts and worker count."""
    ss = np.random.SeedSequence([int(base_seed), zlib.crc32(cell.key.encode()), int(index), int(attempt)])
    return int(ss.generate_state(1, dtype=np.uint32)[0] & 0x7FFFFFFF)


@dataclass
class Frame:
    state: np.ndarray
    action: np.ndarray
    substep: str
    images: dict[str, np.ndarray] = field(default_factory=dict)
    depth: dict[str, np.ndarray] = field(default_factory=dict)
    environment_state: np.ndarray | None = None


@dataclass
class EpisodeHeader:
    #: the LeRobot ``task``: the objective only, identical for every gripper on a task
    instruction: str
    task_name: str
    category: str
    strategy: str
    substep_descriptions: dict[str, str] = field(default_factory=dict)
    #: the gripper-specific text (``miga/gripper_description``); None: the taxonomy's description
    gripper_description: str | None = None


class Episode(abc.ABC):
    """One episode in progress: ``header`` is known after reset, ``success`` after ``frames()``."""

    header: EpisodeHeader
    success: bool = False
    failure_mode: str = ""

    @abc.abstractmethod
    def frames(self) -> Iterator[Frame]: ...


@dataclass
class SourceLayout:
    """What the writer needs to know before the first episode."""

    fps: int
    image_size: int | None
    cameras: tuple[str, ...]
    depth_cameras: tuple[str, ...]
    env_state_dim: int | None
    #: names of ``observation.state`` / ``action`` (``None``: the MiGA eef layouts)
    state_names: tuple[str, ...] | None = None
    action_names: tuple[str, ...] | None = None


class EpisodeSource(abc.ABC):
    name = "abstract"
    #: the simulator's action / state layout the episodes are recorded in (``ACTION_LAYOUTS``)
    action_layout = "eef_delta"

    @abc.abstractmethod
    def layout(self, cell: Cell) -> SourceLayout: ...

    @abc.abstractmethod
    def supports(self, cell: Cell) -> str | None:
        """``None`` when the cell can be generated, else the reason it cannot."""

    def open(self, cell: Cell) -> None:  # noqa: B027 - optional hook
        """Prepare the cell (build the environment); called before its episodes."""

    def task_categories(self) -> dict[str, str]:
        """Task name -> category, for expanding ``--tasks=[flat]`` or ``--tasks=[all]``."""
        return {}

    def expand_tasks(self, names: list[str]) -> list[str]:
        cats = self.task_categories()
        out: list[str] = []
        for n in names:
            if n == "all":
                picked = list(cats)
            elif n in set(cats.values()) and n not in cats:
                picked = [t for t, c in cats.items() if c == n]
            else:
                picked = [n]
            out += [t for t in picked if t not in out]
        return out

    @abc.abstractmethod
    def episode(self, spec: EpisodeSpec) -> Episode: ...

    def close(self) -> None:  # noqa: B027 - optional hook
        pass


class _DropInjector:
    """Forces the gripper open a few steps after it first closes."""

    def __init__(self, rng: np.random.Generator) -> None:
        self.delay = int(rng.integers(3, 9))
        self.closed_for = 0
        self.active = False
        self.active_steps = 0

    def __call__(self, action: np.ndarray) -> np.ndarray:
        if not self.active and action[6] > 0:
            self.closed_for += 1
            if self.closed_for >= self.delay:
                self.active = True
        if self.active:
            action = action.copy()
            action[6] = -1.0
        return action


# --- synthetic ------------------------------------------------------------------------------------
class SyntheticSource(EpisodeSource):
    """Deterministic episodes with the MiGA observation layout, no simulator needed.

    A box sits on a table; the end effector approaches, closes, lifts. Cameras render the box and
    the effector as flat shapes, depth is a plane with the box (metres). ``render=False`` skips
    images (as ``obs_type="state"`` does in the simulator).
    """

    name = "synthetic"
    TASKS = {"SyntheticLift": "flat", "SyntheticStack": "stacked"}
    #: the gripper-agnostic objective of each task (the LeRobot ``task``)
    INSTRUCTIONS = {"SyntheticLift": "lift the box", "SyntheticStack": "lift the box off the stack"}
    SUBSTEPS = {
        "approach": "move the end effector above the object",
        "grasp": "close the gripper on the object",
        "lift": "lift the object above the success height",
    }

    def __init__(
        self,
        image_size: int = 32,
        render: bool = True,
        depth: bool = True,
        fps: int = 10,
        episode_length: tuple[int, int] = (12, 20),
        env_state: bool = True,
        action_layout: str = "eef_delta",
    ) -> None:
        _check_action_layout(action_layout)
        if action_layout != "eef_delta":
            raise MigaFormatError(
                f"--source=synthetic records the eef_delta layout only, not --action_layout={action_layout}; "
                "use --source=expert (the simulator) for the joint_pos layout"
            )
        self.image_size = image_size
        self.render = render
        self.depth = depth and render
        self.fps = fps
        self.episode_length = episode_length
        self.env_state = env_state
        self._cell: Cell | None = None

    def layout(self, cell: Cell) -> SourceLayout:
        cams = ("front", "wrist") if self.render else ()
        return SourceLayout(
            fps=self.fps,
            image_size=self.image_size if self.render else None,
            cameras=cams,
            depth_cameras=cams if self.depth else (),
            env_state_dim=7 if self.env_state else None,
        )

    def task_categories(self) -> dict[str, str]:
        return dict(self.TASKS)

    def supports(self, cell: Cell) -> str | None:
        if cell.task not in self.TASKS:
            return f"unknown synthetic task {cell.task!r}; known: {', '.join(self.TASKS)}"
        return None

    def open(self, cell: Cell) -> None:
        self._cell = cell

    def episode(self, spec: EpisodeSpec) -> Episode:
        return _SyntheticEpisode(self, spec)


class _SyntheticEpisode(Episode):
    def __init__(self, source: SyntheticSource, spec: EpisodeSpec) -> None:
        from miga_taxonomy import default_taxonomy

        self.source, self.spec = source, spec
        self.rng = np.random.default_rng(spec.seed)
        tax = default_taxonomy()
        gtype = tax.type_of(spec.cell.gripper)
        verb = "suction-lift" if gtype == "suction" else "grasp and lift"
        self.header = EpisodeHeader(
            instruction=SyntheticSource.INSTRUCTIONS[spec.cell.task],
            task_name=spec.cell.task,
            category=SyntheticSource.TASKS[spec.cell.task],
            strategy=f"{gtype}_top_down",
            substep_descriptions=dict(SyntheticSource.SUBSTEPS),
            gripper_description=f"{verb} the box with {tax.instance(spec.cell.gripper).description}",
        )

    def frames(self) -> Iterator[Frame]:
        src, rng = self.source, self.rng
        lo, hi = src.episode_length
        n = int(rng.integers(lo, hi + 1))
        box = np.array([rng.uniform(-0.1, 0.1), rng.uniform(-0.1, 0.1), 0.02])
        eef = np.array([0.0, 0.0, 0.3])
        held = False
        inject = _DropInjector(rng) if self.spec.inject_failure else None
        self.failure_mode = ""
        for t in range(n):
            phase = t / max(n - 1, 1)
            if phase < 0.4:
                substep, target, grip = "approach", box + np.array([0.0, 0.0, 0.02]), -1.0
            elif phase < 0.55:
                substep, target, grip = "grasp", box + np.array([0.0, 0.0, 0.02]), 1.0
            else:
                substep, target, grip = "lift", box + np.array([0.0, 0.0, 0.25]), 1.0
            delta = np.clip(target - eef, -0.05, 0.05)
            action = np.concatenate([delta, rng.normal(0, 0.01, 3), [grip]]).astype(np.float32)
            if inject is not None:
                action = inject(action)
                if inject.active:
                    substep = INJECTED_DROP
                    self.failure_mode = "drop"
            state = np.concatenate([eef, [0.0, np.pi, 0.0], [0.04 * (grip < 0), 0.04 * (grip < 0)]])
            frame = Frame(state=state.astype(np.float32), action=action, substep=substep)
            if src.env_state:
                frame.environment_state = np.concatenate([box, [1.0, 0.0, 0.0, 0.0]]).astype(np.float32)
            if src.render:
                frame.images, frame.depth = self._render(eef, box, t)
            yield frame
            # "physics"
            eef = eef + action[:3]
            if action[6] > 0 and np.linalg.norm(eef[:2] - box[:2]) < 0.03 and eef[2] - box[2] < 0.05:
                held = True
            if action[6] <= 0:
                held = False
            if held:
                box = np.array([eef[0], eef[1], max(eef[2] - 0.02, 0.02)])
            else:
                box = np.array([box[0], box[1], 0.02])
        self.success = bool(box[2] > 0.15)
        if not self.success and not self.failure_mode:
            self.failure_mode = "natural"

    def _render(self, eef: np.ndarray, box: np.ndarray, t: int) -> tuple[dict, dict]:
        s = self.source.image_size
        yy, xx = np.mgrid[0:s, 0:s].astype(np.float32) / max(s - 1, 1)
        images, depth = {}, {}
        for cam, (cx, cy) in {"front": (box[0], box[2]), "wrist": (box[0] - eef[0], box[1] - eef[1])}.items():
            u, v = 0.5 + cx * 2.0, 0.7 - cy * 2.0
            mask = (np.abs(xx - u) < 0.12) & (np.abs(yy - v) < 0.08)
            img = np.empty((s, s, 3), dtype=np.uint8)
            img[..., 0] = (60 + 120 * yy).astype(np.uint8)
            img[..., 1] = (80 + 60 * xx).astype(np.uint8)
            img[..., 2] = 100 + (t % 7) * 5
            img[mask] = (220, 40, 40)
            images[cam] = img
            d = (0.6 + 0.5 * yy).astype(np.float32)
            d[mask] -= 0.05
            depth[cam] = d
        return images, depth


# --- expert (miga_envs) -----------------------------------------------------------------------------
class ExpertSource(EpisodeSource):
    """Scripted experts of ``miga_envs`` on its gymnasium environments.

    ``gymnasium.make("miga/<task>-v0", platform=..., gripper=..., image_size=..., obs_type=...)``;
    ``miga_envs.make_expert(env, noise=..., seed=...)`` played by
    :func:`miga_envs.rollout.expert_transitions` (the rollout loop the benches and tests share).
    """

    name = "expert"

    def __init__(
        self,
        image_size: int = 128,
        render: bool = True,
        depth: bool = True,
        noise: float = 0.0,
        max_steps: int | None = None,
        steps_after_success: int = 10,
        env_kwargs: dict[str, Any] | None = None,
        failure_modes: tuple[str, ...] | list[str] = ("early_release", "missed_grasp"),
        action_layout: str = "eef_delta",
        hide_gripper: bool = False,
    ) -> None:
        _check_action_layout(action_layout)
        if "hide_gripper" in (env_kwargs or {}):
            raise MigaFormatError(
                "give the blind-gripper mode as hide_gripper (--hide_gripper), not in env_kwargs: the "
                "dataset's meta/miga.json records it"
            )
        if "action_layout" in (env_kwargs or {}):
            raise MigaFormatError(
                "give the layout as action_layout (--action_layout), not in env_kwargs: the experts drive "
                "the eef_delta layout and the source records the one asked for"
            )
        self.action_layout = action_layout
        #: the simulator's blind-gripper mode (recorded in meta/miga.json as hide_gripper)
        self.hide_gripper = bool(hide_gripper)
        self.failure_modes = tuple(failure_modes)
        self.image_size = image_size
        self.render = render
        self.depth = depth and render
        self.noise = noise
        self.max_steps = max_steps
        self.steps_after_success = steps_after_success
        self.env_kwargs = dict(env_kwargs or {})
        self.env = None
        self._cell: Cell | None = None
        self._layouts: dict[str, SourceLayout] = {}

    @staticmethod
    def _envs():
        try:
            import miga_envs
        except ImportError as err:  # pragma: no cover - depends on the install
            raise MigaFormatError(f"--source=expert needs the miga_envs package ({err})") from None
        return miga_envs

    def _tasks(self) -> dict[str, dict[str, Any]]:
        return {t["name"]: t for t in self._envs().list_tasks()}

    def task_categories(self) -> dict[str, str]:
        return {name: str(t["category"]) for name, t in self._tasks().items()}

    def supports(self, cell: Cell) -> str | None:
        from miga_taxonomy import default_taxonomy

        tasks = self._tasks()
        if cell.task not in tasks:
            return f"unknown task {cell.task!r}; known: {', '.join(sorted(tasks))}"
        supported = tasks[cell.task]["supported_gripper_types"]
        gtype = default_taxonomy().type_of(cell.gripper)
        if gtype not in supported:
            return f"task {cell.task} does not support gripper type {gtype} (supports {', '.join(supported)})"
        import miga_envs

        return miga_envs.get_task_class(cell.task).cell_support(cell.gripper, cell.platform)

    def _make(self, cell: Cell, action_layout: str | None = None):
        import gymnasium as gym

        env_id = self._tasks()[cell.task]["id"]  # importing miga_envs registered the ids
        kwargs = {"platform": cell.platform, "gripper": cell.gripper, **self.env_kwargs}
        if self.hide_gripper:
            kwargs["hide_gripper"] = True
        if action_layout is not None:  # the layout probe (the experts drive eef_delta)
            kwargs["action_layout"] = action_layout
        if self.render:
            kwargs.update(image_size=self.image_size, obs_type="rgbd" if self.depth else "rgb")
        else:
            kwargs.update(obs_type="state")
        return gym.make(env_id, **kwargs)

    def layout(self, cell: Cell) -> SourceLayout:
        if cell.key not in self._layouts:
            joint = self.action_layout == "joint_pos"
            try:
                env = self._make(cell, self.action_layout if joint else None)
            except Exception as err:
                raise MigaFormatError(
                    f"cannot build the environment of task {cell.task} with platform {cell.platform} and "
                    f"gripper {cell.gripper}: {err}"
                ) from None
            try:
                obs, _ = env.reset(seed=0)
                u = env.unwrapped
                fps = round(u.control_freq)
                cams = tuple(sorted(obs.get("pixels", {}))) if self.render else ()
                dcams = tuple(sorted(obs.get("depth", {}))) if self.depth else ()
                dim = int(np.asarray(obs["environment_state"]).size)
                names = (tuple(u.state_names), tuple(u.action_names)) if joint else (None, None)
            finally:
                env.close()
            self._layouts[cell.key] = SourceLayout(
                fps, self.image_size if cams else None, cams, dcams, dim, names[0], names[1]
            )
        return self._layouts[cell.key]

    def open(self, cell: Cell) -> None:
        if self._cell == cell and self.env is not None:
            return
        self.close()
        self.env = self._make(cell)
        self._cell = cell

    def close(self) -> None:
        if self.env is not None:
            self.env.close()
            self.env = None
            self._cell = None

    def episode(self, spec: EpisodeSpec) -> Episode:
        if self._cell != spec.cell:
            self.open(spec.cell)
        return _ExpertEpisode(self, spec)


class _ExpertEpisode(Episode):
    def __init__(self, source: ExpertSource, spec: EpisodeSpec) -> None:
        from miga_envs.experts import ExpertError, make_expert

        self.source, self.spec = source, spec
        env = source.env
        self.obs, self.info = env.reset(seed=spec.seed)
        self.injected = ""  # failure mode injected by the expert itself
        self.expert = None
        if spec.inject_failure:  # the experts' own annotated failures, first one that applies
            modes = list(source.failure_modes)
            start = int(np.random.default_rng(spec.seed).integers(len(modes))) if modes else 0
            for mode in modes[start:] + modes[:start]:
                try:
                    self.expert = make_expert(env, noise=source.noise, seed=spec.seed, failure=mode)
                    self.injected = mode
                    break
                except ExpertError:  # the mode does not apply to this task / gripper
                    continue
        if self.expert is None:
            self.expert = make_expert(env, noise=source.noise, seed=spec.seed)
        u = env.unwrapped
        self.header = EpisodeHeader(
            instruction=str(u.task_description),
            task_name=spec.cell.task,
            category=str(u.category),
            strategy=str(self.expert.strategy),
            # the labels the expert declares (each must be in the dataset's sub-step vocabulary)
            substep_descriptions=dict(self.expert.substep_descriptions),
            # the env's gripper-specific text; empty: the writer takes the taxonomy's description
            gripper_description=u.gripper_description or None,
        )
        if not self.header.instruction:
            raise MigaFormatError(f"env {spec.cell.task} gave no task_description")

    def frames(self) -> Iterator[Frame]:
        from miga_envs.rollout import expert_transitions

        src, env = self.source, self.source.env
        rng = np.random.default_rng(self.spec.seed + 1)
        inject = _DropInjector(rng) if self.spec.inject_failure and not self.injected else None
        limit = src.max_steps or env.spec.max_episode_steps or 300
        success_steps = 0
        info = self.info
        self.failure_mode = ""
        joint = src.action_layout == "joint_pos"
        u = env.unwrapped

        def drop(action: np.ndarray, substep: str) -> tuple[np.ndarray, str]:
            action = inject(action)
            if inject.active:
                self.failure_mode = "drop"
                return action, INJECTED_DROP
            return action, substep

        steps = expert_transitions(
            env,
            self.expert,
            self.obs,
            max_steps=int(limit),
            stop_when_done=True,
            action_filter=drop if inject is not None else None,
            # the joint_pos state is the measured joints before the step
            before_step=u.joint_pos_state if joint else None,
        )
        for t in steps:
            obs = t.obs
            yield Frame(
                state=t.before if joint else np.asarray(obs["agent_pos"], dtype=np.float32),
                # joint_pos: the servo targets the step commanded, known once it ran
                action=u.joint_pos_command() if joint else t.action,
                substep=t.substep,
                images={k: np.asarray(v) for k, v in obs.get("pixels", {}).items()} if src.render else {},
                depth={k: np.asarray(v) for k, v in obs.get("depth", {}).items()} if src.depth else {},
                environment_state=np.asarray(obs["environment_state"], dtype=np.float32),
            )
            info = t.info
            if info.get("is_success"):
                success_steps += 1
            if success_steps > src.steps_after_success and not self.spec.inject_failure:
                break
            if inject is not None and inject.active:
                inject.active_steps += 1
                if inject.active_steps > 2 * src.steps_after_success:
                    break  # the object is dropped: record the fall, not the rest of the time limit
        self.success = bool(info.get("is_success", False))
        if self.injected:
            self.failure_mode = self.expert.failure_mode or self.injected
        if not self.success and not self.failure_mode:
            self.failure_mode = "natural"


def _check_action_layout(action_layout: str) -> None:
    from miga_dataset.schema import ENV_LAYOUTS

    if action_layout not in ENV_LAYOUTS:
        raise MigaFormatError(
            f"unknown --action_layout {action_layout!r}; valid: {', '.join(ENV_LAYOUTS)} "
            "(the simulator's action / state layouts)"
        )


#: ``--source`` name -> source class
SOURCES: dict[str, type[EpisodeSource]] = {"expert": ExpertSource, "synthetic": SyntheticSource}


def check_source(name: str) -> None:
    """A :class:`MigaFormatError` naming the valid sources unless ``name`` is one of :data:`SOURCES`."""
    if name not in SOURCES:
        hint = " (the scripted stand-in was removed: --source=expert plays the miga_envs experts)"
        raise MigaFormatError(
            f"unknown --source {name!r}; valid: {', '.join(SOURCES)}" + (hint if name == "scripted" else "")
        )


def make_source(name: str, **options: Any) -> EpisodeSource:
    """``expert``: the miga_envs experts (:class:`ExpertSource`); ``synthetic``:
    :class:`SyntheticSource` (no simulator). Another name is a :class:`MigaFormatError` naming
    the valid sources."""
    check_source(name)
    return SOURCES[name](**options)
