"""The ``miga`` EnvConfig: ``lerobot-eval --env.type=miga --env.task=flat ...``.

One evaluation covers every (task, platform, gripper) cell that the selection names and the task
supports; each cell becomes one task group of lerobot-eval (``<Task>__<platform>__<gripper>``),
so lerobot-eval reports success per cell and overall.

The gripper identity travels as observation keys: a wrapper flattens the env's ``gripper`` dict
into ``gripper.platform`` / ``gripper.type`` / ``gripper.instance`` arrays of shape (1,), which
LeRobot's ``preprocess_observation`` passes through as ``observation.gripper.*``; the env
preprocessor here turns them back into int64 and declares the vocabulary they index into (the
envs' ``env.unwrapped.gripper_vocabulary``) in the transition's ``info``, where the GVLA
processor reads it to map the ids by name into the checkpoint's. Nothing assumes an order.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from lerobot.configs import FeatureType, PolicyFeature
from lerobot.envs.configs import EnvConfig
from lerobot.lerobot_types import EnvTransition, TransitionKey
from lerobot.processor import PolicyProcessorPipeline, ProcessorStep, ProcessorStepRegistry
from lerobot.utils.constants import ACTION, OBS_IMAGES, OBS_STATE

from miga_taxonomy import (
    ENV_GRIPPER_KEY,
    GRIPPER_KEYS,
    GRIPPER_LEVELS,
    TASK_CATEGORIES,
    TaxonomyError,
    default_taxonomy,
)

from .benchmark.envs import BenchmarkSeeds, make_lazy_vector_env
from .benchmark.protocol import cell_name
from .vocabulary import DECLARED_VOCABULARY_KEY, GripperVocabularyError, check_vocabulary_layout

CATEGORY_SELECTORS = TASK_CATEGORIES
#: smallest --env.image_size: the envs' own (miga_envs.env.IMAGE_SIZE_RANGE; not imported here, so
#: that parsing the flags does not import MuJoCo)
IMAGE_SIZE_MIN = 16
#: largest --env.image_size (the envs render up to 2048): lerobot-eval keeps the front frame of every
#: step of up to 10 rendered episodes (its max_episodes_rendered) until their videos are written, then
#: stacks them into one more copy. At 512 px a frame is 0.79 MB, so a 300-step episode (the longest
#: task limit) of 10 rendered envs holds 2.4 GB (4.7 GB while stacked); 1024 px would hold 9.4 GB
#: (19 GB), 2048 px 38 GB (75 GB): more than a workstation has
IMAGE_SIZE_MAX = 512
#: largest --env.episode_length: 500 s at 20 Hz, over 30x the longest task's limit (300 steps); the same
#: video frames (10 rendered envs x 49 KB a step at 128 px) already reach 4.9 GB there
EPISODE_LENGTH_MAX = 10_000
#: the flat observation keys of the wrapped env ("gripper.<level>"), before LeRobot's "observation." prefix
FLAT_GRIPPER_KEYS = {level: GRIPPER_KEYS[level].removeprefix("observation.") for level in GRIPPER_LEVELS}


class MigaEnvConfigError(ValueError):
    """An ``--env.*`` selection of the ``miga`` env that cannot be evaluated (the message lists what can)."""


def fit_env_to_policy(
    env: EnvConfig | None,
    policy: Any,
    rename_map: dict[str, str] | None = None,
    *,
    image_size_given: bool = True,
) -> EnvConfig | None:
    """The ``miga`` env a checkpoint's image inputs can be fed from, checked at config time.

    ``lerobot-eval`` would otherwise start its workers and fail at the first step ("All image
    features are missing") for ``--env.obs_type=state``, or evaluate a checkpoint on images of
    another size than it was trained on (the policy resizes them, so nothing fails and the
    success rate silently measures a distribution shift). An image size the user did not give
    (``image_size_given=False``) becomes the checkpoint's, with a log line; one they gave that
    differs is refused. Returns ``env``, or a copy with the checkpoint's image size.
    """
    if not isinstance(env, MigaEnvConfig) or policy is None:
        return env
    blind = getattr(policy, "trained_hide_gripper", None)
    if blind is not None and bool(blind) != env.hide_gripper:
        trained = "blind-gripper data (hide_gripper=true)" if blind else "sighted data (hide_gripper=false)"
        raise MigaEnvConfigError(
            f"--env.hide_gripper={str(env.hide_gripper).lower()}: the checkpoint was trained on {trained}, "
            f"so its images and state would not be what it learned from; evaluate it with "
            f"--env.hide_gripper={str(bool(blind)).lower()}"
        )
    wanted = {
        key: ft
        for key, ft in (getattr(policy, "input_features", None) or {}).items()
        if ft.type is FeatureType.VISUAL
    }
    if not wanted:
        return env
    renames = dict(rename_map or {})
    given = {
        renames.get(env.features_map[key], env.features_map[key]): ft
        for key, ft in env.features.items()
        if ft.type is FeatureType.VISUAL
    }
    if not given:
        raise MigaEnvConfigError(
            f"--env.obs_type={env.obs_type}: the env gives no camera images, but the checkpoint reads "
            f"{', '.join(sorted(wanted))}; use --env.obs_type=rgb (front and wrist cameras + state)"
        )
    missing = sorted(set(wanted) - set(given))
    if missing:
        raise MigaEnvConfigError(
            f"the checkpoint reads image input(s) {', '.join(missing)}, which the miga env does not give "
            f"(it gives {', '.join(sorted(given))}); evaluate it on an env with those cameras, or map the "
            "names with --rename_map"
        )
    for key in sorted(wanted):
        trained = tuple(wanted[key].shape)  # (channels, height, width)
        rendered = tuple(given[key].shape)  # (height, width, channels)
        if len(trained) == 3 and trained[1:] != rendered[:2]:
            height, width = trained[1:]
            if not image_size_given and height == width:
                import logging
                from dataclasses import replace

                logging.getLogger(__name__).info(
                    "--env.image_size=%d: the checkpoint's images (%s is %dx%d)", height, key, height, width
                )
                return fit_env_to_policy(replace(env, image_size=height), policy, rename_map)
            fix = (
                f"use --env.image_size={height}"
                if height == width
                else "the miga env renders square images only: evaluate on a dataset-shaped env instead"
            )
            raise MigaEnvConfigError(
                f"--env.image_size={env.image_size}: the checkpoint was trained on {height}x{width} images "
                f"({key}), the env would render {rendered[0]}x{rendered[1]}; {fix}"
            )
    return env


class FlattenGripperObservation(gym.ObservationWrapper):
    """Replace the ``gripper`` dict of a MiGA observation by three flat (1,) int64 arrays."""

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        spaces = dict(env.observation_space.spaces)
        gripper_space = spaces.pop(ENV_GRIPPER_KEY)
        for level in GRIPPER_LEVELS:
            sub = gripper_space[level]
            high = int(np.max(sub.high)) if hasattr(sub, "high") else 1 << 20
            spaces[FLAT_GRIPPER_KEYS[level]] = gym.spaces.Box(0, high, shape=(1,), dtype=np.int64)
        self.observation_space = gym.spaces.Dict(spaces)

    def observation(self, observation: dict) -> dict:
        out = {k: v for k, v in observation.items() if k != ENV_GRIPPER_KEY}
        for level in GRIPPER_LEVELS:
            value = observation[ENV_GRIPPER_KEY][level]
            out[FLAT_GRIPPER_KEYS[level]] = np.asarray(value, dtype=np.int64).reshape(1)
        return out


@ProcessorStepRegistry.register(name="miga_env_gripper_ids")
@dataclass
class MigaGripperIdsStep(ProcessorStep):
    """Cast the ``observation.gripper.*`` tensors that lerobot-eval made float back to int64 (B, 1)
    and declare the vocabulary they index into (``info["gripper_vocabulary"]``).

    Attributes:
        vocabulary: level -> names, the envs' ``env.unwrapped.gripper_vocabulary``. None declares
            nothing (the policy's processor then refuses the ids unless told their vocabulary).
    """

    vocabulary: dict[str, list[str]] | None = None

    def __post_init__(self) -> None:
        if self.vocabulary is not None:
            self.vocabulary = check_vocabulary_layout(self.vocabulary, "miga_env_gripper_ids vocabulary")

    def __call__(self, transition: EnvTransition) -> EnvTransition:
        transition = transition.copy()
        observation = dict(transition.get(TransitionKey.OBSERVATION) or {})
        found = False
        for level in GRIPPER_LEVELS:
            key = GRIPPER_KEYS[level]
            if key in observation:
                found = True
                observation[key] = torch.as_tensor(observation[key]).round().long().reshape(-1, 1)
        transition[TransitionKey.OBSERVATION] = observation
        if found and self.vocabulary is not None:
            info = dict(transition.get(TransitionKey.INFO) or {})
            info[DECLARED_VOCABULARY_KEY] = self.vocabulary
            transition[TransitionKey.INFO] = info
        return transition

    def get_config(self) -> dict[str, Any]:
        return {"vocabulary": self.vocabulary}

    def transform_features(self, features):
        return features


def _make_env(
    gym_id: str,
    kwargs: dict,
    max_episode_steps: int | None,
    seed_cell: str | None = None,
    vocabulary: dict[str, list[str]] | None = None,
    disable_env_checker: bool = True,
):
    """Top-level (picklable) factory for one env of a vector env.

    ``seed_cell``: reset seeds go through the benchmark protocol of that cell (:class:`BenchmarkSeeds`).
    ``vocabulary``: the gripper vocabulary the env must declare (checked when the env is built).
    ``disable_env_checker``: gymnasium's ``gym.make`` flag (``--env.disable_env_checker``).
    """

    def _factory() -> gym.Env:
        import miga_envs  # noqa: F401  (registers the miga/* ids)

        extra = {"max_episode_steps": max_episode_steps} if max_episode_steps else {}
        env = gym.make(gym_id, disable_env_checker=disable_env_checker, **kwargs, **extra)
        if vocabulary is not None:
            where = f"{gym_id} ({kwargs.get('platform')}, {kwargs.get('gripper')})"
            declared = check_vocabulary_layout(
                env.unwrapped.gripper_vocabulary, f"{where}: gripper_vocabulary"
            )
            if declared != vocabulary:
                env.close()
                raise GripperVocabularyError(
                    f"{where}: its env declares the gripper vocabulary {declared}, unlike the other cells' "
                    f"{vocabulary}; one evaluation needs one vocabulary (check MIGA_TAXONOMY_PATH is the "
                    "same for every env)"
                )
        if seed_cell is not None:
            env = BenchmarkSeeds(env, seed_cell)
        return FlattenGripperObservation(env)

    return _factory


@EnvConfig.register_subclass("miga")
@dataclass
class MigaEnvConfig(EnvConfig):
    """MiGA MuJoCo tasks for lerobot-eval (``lerobot-eval --env.type=miga``).

    One evaluation covers every (task, platform, gripper) cell that ``--env.task``,
    ``--env.grippers`` and ``--env.platforms`` select and the task supports, for instance
    ``--env.task=FlatCase --env.grippers=[franka_hand,ur10_suction_cup] --env.platforms=[franka_panda,ur10]``
    or ``--env.task=flat`` (every flat task with the default ``franka_hand`` on ``franka_panda``).
    Each flag's help (``lerobot-eval --env.type=miga --help``) is the comment above its field.

    Envs are created lazily: no env exists (and no worker process runs) until lerobot-eval first
    uses a cell, and each cell's envs are closed before the next starts. With
    ``--eval.use_async_envs=true`` the worker processes start with multiprocessing's
    ``forkserver`` method (LeRobot's lazy vector env), never a plain fork of lerobot-eval.
    """

    # What to evaluate: all (every benchmark task), a category (flat, stacked, constrained,
    # semantic: its benchmark tasks), a task name (e.g. FlatCase; miga_envs.list_tasks() lists them)
    # or its gymnasium id (miga/FlatCase-v0)
    task: str = "all"
    # Gripper instances to evaluate, e.g. [franka_hand,ur10_suction_cup] (the taxonomy's instances).
    # Within a category a (task, gripper) pair the task does not support is skipped; for a single
    # task it is refused
    grippers: list[str] = field(default_factory=lambda: ["franka_hand"])
    # Arms to evaluate, e.g. [franka_panda,ur10] (the taxonomy's platforms that have an arm model)
    platforms: list[str] = field(default_factory=lambda: ["franka_panda"])
    # Control steps per second: 20, the envs' fixed control rate. LeRobot reads it (e.g. as the
    # frame rate of videos it logs); another value does not change the simulation
    fps: int = 20
    # Side in pixels of the square front and wrist camera images: 16 to 512 (the frames lerobot-eval
    # keeps for its videos grow with its square)
    image_size: int = 128
    # rgb (front and wrist cameras plus state) or state (no cameras: nothing is rendered). rgbd is
    # refused: lerobot-eval keeps only the pixels cameras, so depth would reach no policy
    obs_type: str = "rgb"
    # What env.render() returns: rgb_array (the front camera image, for lerobot-eval's videos)
    render_mode: str = "rgb_array"
    # Control steps after which an episode is cut short (1 to 10000); unset: each task's own step limit
    episode_length: int | None = None
    # true: reset each episode with the benchmark protocol's seed of its cell (disjoint from every
    # seed miga-generate uses); false: lerobot-eval's own seeds, unchanged
    benchmark_seeds: bool = True
    # Object variant of every env: train (the training objects) or novel (zero-shot objects that
    # share their functional attributes; miga_envs.list_variants()). Every selected task must have it
    variant: str = "train"
    # true: the blind-gripper mode (the gripper drawn by no camera, one wrist-camera pose for every
    # gripper, gripper-agnostic state dims); a checkpoint trained on blind data needs it, a sighted
    # one refuses it
    hide_gripper: bool = False
    # Filled in from obs_type and image_size (the observation and action features lerobot-eval
    # maps to the policy's); not meant to be set
    features: dict[str, PolicyFeature] = field(default_factory=dict)
    # Filled in with features: each env feature's policy key (agent_pos -> observation.state, ...)
    features_map: dict[str, str] = field(default_factory=dict)
    # Cells lerobot-eval evaluates at once, in threads (1 or more; 1: one after the other, each closed
    # first)
    max_parallel_tasks: int = 1
    # true: skip gymnasium's passive env checker on every env; false: run it (slower)
    disable_env_checker: bool = True
    # With --eval.use_async_envs=true: the forkserver that starts the worker processes imports the env
    # code (torch, LeRobot, MuJoCo) once for the whole evaluation, instead of every worker of every
    # cell importing it again; false: each worker imports it
    preload_worker_modules: bool = True
    # With --eval.use_async_envs=true (LeRobot's default): worker processes only for cells of at least
    # this many envs (--eval.batch_size); a smaller batch runs in the evaluating process, which
    # starts a cell in about a second instead of several seconds of worker start-up (2 envs, 2 CPUs:
    # 8 cells in 19.5 s in-process, 53.5 s with preloaded workers). 1: workers for any batch above 1
    async_min_envs: int = 4

    def __post_init__(self) -> None:
        self._check_numbers()
        if self.obs_type not in ("rgb", "rgbd", "state"):
            raise MigaEnvConfigError(f"--env.obs_type must be one of rgb, rgbd, state; got {self.obs_type!r}")
        if self.render_mode != "rgb_array":  # else refused only when the first env is built
            raise MigaEnvConfigError(
                f"--env.render_mode={self.render_mode!r}: must be rgb_array (the front camera image, for "
                "lerobot-eval's videos), the envs' only render mode"
            )
        if self.obs_type == "rgbd":
            raise MigaEnvConfigError(
                "--env.obs_type=rgbd is not supported by lerobot-eval: its observation path "
                "(lerobot.envs.utils.preprocess_observation) keeps only the 'pixels' cameras, so depth "
                "would silently reach no policy; use --env.obs_type=rgb (front and wrist cameras + state) "
                "or --env.obs_type=state (MiGA datasets keep depth as observation.images.<camera>_depth)"
            )
        tax = default_taxonomy()
        for name in self.grippers:
            tax.instance(name)  # raises a TaxonomyError that lists the known instances
        for name in self.platforms:
            tax.platform(name)
        if not self.grippers or not self.platforms:
            raise MigaEnvConfigError("--env.grippers and --env.platforms must each name at least one entry")
        self.cells()  # an unknown task or an unsupported (task, gripper) pair: refused before any work
        lacking = [
            t["name"] for t in self.selected_tasks() if self.variant not in t.get("variants", ("train",))
        ]
        if lacking:
            have = sorted(
                set.intersection(*(set(t.get("variants", ("train",))) for t in self.selected_tasks()))
            )
            raise MigaEnvConfigError(
                f"--env.variant={self.variant!r}: tasks {lacking} have no such object variant; valid for "
                f"--env.task={self.task!r}: {', '.join(have)}"
            )
        size = self.image_size
        self.features = {ACTION: PolicyFeature(type=FeatureType.ACTION, shape=(7,))}
        self.features_map = {ACTION: ACTION, "agent_pos": OBS_STATE}
        self.features["agent_pos"] = PolicyFeature(type=FeatureType.STATE, shape=(8,))
        if self.obs_type != "state":
            for cam in ("front", "wrist"):
                self.features[f"pixels/{cam}"] = PolicyFeature(type=FeatureType.VISUAL, shape=(size, size, 3))
                self.features_map[f"pixels/{cam}"] = f"{OBS_IMAGES}.{cam}"

    def _check_numbers(self) -> None:
        """Refuse a numeric ``--env.*`` value outside its range, naming the flag and the range.

        Checked first, before the taxonomy or any task is read: ``--env.episode_length=0`` would
        otherwise silently mean "each task's own limit", a negative one fail inside gymnasium when the
        first env is built, and a huge ``--env.image_size`` end deep in the renderer.
        """

        def whole(value: Any) -> bool:  # bool is an int to Python; "true" is no count
            return isinstance(value, int) and not isinstance(value, bool)

        def refuse(flag: str, valid: str) -> MigaEnvConfigError:
            return MigaEnvConfigError(f"--env.{flag}={getattr(self, flag)!r}: must be {valid}")

        if not whole(self.image_size) or not IMAGE_SIZE_MIN <= self.image_size <= IMAGE_SIZE_MAX:
            raise refuse(
                "image_size",
                f"an integer in [{IMAGE_SIZE_MIN}, {IMAGE_SIZE_MAX}] (pixels per side of the square camera "
                f"images, e.g. 128; above {IMAGE_SIZE_MAX} the frames lerobot-eval keeps for its videos "
                "outgrow memory)",
            )
        length = self.episode_length
        if length is not None and (not whole(length) or not 1 <= length <= EPISODE_LENGTH_MAX):
            raise refuse(
                "episode_length",
                f"an integer in [1, {EPISODE_LENGTH_MAX}] (control steps after which an episode is cut "
                "short), or unset (each task's own step limit)",
            )
        if not whole(self.fps) or self.fps < 1:
            raise refuse("fps", "an integer >= 1 (e.g. 20, the envs' control rate)")
        if not whole(self.max_parallel_tasks) or self.max_parallel_tasks < 1:
            raise refuse("max_parallel_tasks", "an integer >= 1 (1: one cell after the other)")
        if not whole(self.async_min_envs) or self.async_min_envs < 1:
            raise MigaEnvConfigError(
                f"--env.async_min_envs={self.async_min_envs!r}: give 1 or more (1: worker processes for any "
                "batch above 1)"
            )

    @property
    def package_name(self) -> str:
        return "miga_envs"

    @property
    def gym_id(self) -> str:
        return self.selected_tasks()[0]["id"]

    @property
    def gym_kwargs(self) -> dict[str, Any]:
        return {
            "image_size": self.image_size,
            "obs_type": self.obs_type,
            "render_mode": self.render_mode,
            "variant": self.variant,
            "hide_gripper": self.hide_gripper,
        }

    def selected_tasks(self) -> list[dict]:
        """The registered tasks that ``task`` names (see the class docstring)."""
        import miga_envs

        tasks = miga_envs.list_tasks()
        if self.task == "all":
            chosen = [t for t in tasks if t["benchmark"]]
        elif self.task in CATEGORY_SELECTORS:
            chosen = [t for t in tasks if t["category"] == self.task and t["benchmark"]]
        else:
            chosen = [t for t in tasks if self.task in (t["name"], t["id"])]
        if not chosen:
            names = ", ".join(t["name"] for t in tasks)
            raise MigaEnvConfigError(
                f"--env.task={self.task!r} selects no task; valid: all, {', '.join(CATEGORY_SELECTORS)} "
                f"or a task name ({names})"
            )
        return chosen

    def cells(self) -> list[tuple[dict, str, str]]:
        """(task, platform, gripper) triples to evaluate, in a stable order (a cell the task refuses,
        ``Task.unsupported_cells``, is left out; an error when it is the only one asked for)."""
        import miga_envs

        tax = default_taxonomy()
        tasks = self.selected_tasks()
        single_task = len(tasks) == 1
        cells = []
        for task in tasks:
            task_cls = miga_envs.get_task_class(task["name"])
            for gripper in self.grippers:
                gtype = tax.type_of(gripper)
                if gtype not in task["supported_gripper_types"]:
                    if single_task:
                        raise TaxonomyError(
                            f"task {task['name']!r} does not support gripper {gripper!r} (type {gtype!r}); "
                            f"supported gripper types: {', '.join(task['supported_gripper_types'])}"
                        )
                    continue
                for platform in self.platforms:
                    refused = task_cls.cell_support(gripper, platform)
                    if refused is None:
                        cells.append((task, platform, gripper))
                    elif single_task and len(self.grippers) == 1 and len(self.platforms) == 1:
                        raise TaxonomyError(refused)
        if not cells:
            raise MigaEnvConfigError(
                f"no (task, gripper) pair of --env.task={self.task!r} supports grippers {self.grippers}"
            )
        return cells

    def gripper_vocabulary(self) -> dict[str, list[str]]:
        """The vocabulary the envs' ``gripper`` observations index into (``env.unwrapped.gripper_vocabulary``).

        The one the envs made by :meth:`create_envs` declared; before that, the one a state-only env
        of the first cell declares.
        """
        vocab = getattr(self, "_declared_vocabulary", None)
        if vocab is None:
            task, platform, gripper = self.cells()[0]
            kwargs = {**self.gym_kwargs, "obs_type": "state", "platform": platform, "gripper": gripper}
            env = _make_env(task["id"], kwargs, self.episode_length)()
            try:
                vocab = self._record_vocabulary(env.unwrapped.gripper_vocabulary, task["name"])
            finally:
                env.close()
        return vocab

    def _record_vocabulary(self, vocab: Any, where: str) -> dict[str, list[str]]:
        vocab = check_vocabulary_layout(vocab, f"{where}: env.unwrapped.gripper_vocabulary")
        known = getattr(self, "_declared_vocabulary", None)
        if known is not None and known != vocab:
            raise GripperVocabularyError(
                f"{where}: its envs declare the gripper vocabulary {vocab}, unlike the other cells' {known}; one "
                "evaluation needs one vocabulary (check MIGA_TAXONOMY_PATH is the same for every env)"
            )
        self._declared_vocabulary = vocab
        return vocab

    def create_envs(
        self, n_envs: int, use_async_envs: bool = False
    ) -> dict[str, dict[int, gym.vector.VectorEnv]]:
        """One lazy vector env of ``n_envs`` envs per cell (LeRobot's lazy vector env).

        Nothing is simulated and no worker process starts here: each cell's envs are built when
        lerobot-eval first resets them (worker processes with ``use_async_envs`` and ``n_envs > 1``,
        in-process envs otherwise) and lerobot-eval closes them before the next cell. The spaces
        are read from one env per task, built and closed in this process.
        """
        use_async = bool(use_async_envs and n_envs > 1 and n_envs >= self.async_min_envs)
        vocab = self.gripper_vocabulary()
        spaces: dict[str, tuple] = {}
        out: dict[str, dict[int, gym.vector.VectorEnv]] = {}
        for task, platform, gripper in self.cells():
            group = cell_name(task["name"], platform, gripper)
            kwargs = {**self.gym_kwargs, "platform": platform, "gripper": gripper}
            factory = _make_env(
                task["id"],
                kwargs,
                self.episode_length,
                seed_cell=group if self.benchmark_seeds else None,
                vocabulary=vocab,
                disable_env_checker=self.disable_env_checker,
            )
            vec = make_lazy_vector_env(
                [factory] * n_envs, use_async, spaces.get(task["name"]), preload=self.preload_worker_modules
            )
            spaces.setdefault(task["name"], (vec.observation_space, vec.action_space, vec.metadata))
            out[group] = {0: vec}
        return out

    def get_env_processors(self):
        pre = PolicyProcessorPipeline(steps=[MigaGripperIdsStep(vocabulary=self.gripper_vocabulary())])
        return pre, PolicyProcessorPipeline(steps=[])
