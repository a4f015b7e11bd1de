"""The generic MiGA environment: one :class:`MigaEnv` class runs every task on every arm with
every gripper."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import mujoco
import numpy as np
from gymnasium import spaces

from miga_envs.control import ACTION_HIGH, ACTION_LOW, DiffIKController, IKConfig, mat_to_axis_angle
from miga_envs.errors import InvalidActionError, InvalidEnvArgumentError, ResetNeededError
from miga_envs.grippers import Gripper, SuctionCup, make_gripper
from miga_envs.grippers._servo import ServoGripper
from miga_envs.registration import get_task_class
from miga_envs.rendering import RGBDRenderer
from miga_envs.robots import ARMS, check_gripper_fit, make_arm
from miga_envs.scene import BLIND_TCP_OFFSET, CAMERAS, DEPTH_FAR, build_scene
from miga_envs.tasks.base import LiftHoldTask, Task
from miga_envs.tasks.helpers import CONTACT_SOLREF
from miga_taxonomy import TaxonomyError, default_taxonomy
from miga_taxonomy.keys import EEF_DELTA_ACTION_NAMES, EEF_STATE_NAMES, ENV_GRIPPER_KEY, GRIPPER_LEVELS

OBS_TYPES = ("rgbd", "rgb", "state")
#: action / state layouts: the 7-D end-effector delta, or LeRobot's joint-position layout
ACTION_LAYOUTS = ("eef_delta", "joint_pos")
#: joint_pos layout: ``gripper.pos`` runs from 0 (closed / suction on) to 100 (open / released)
GRIPPER_POS_OPEN = 100.0
_OBS_ALIASES = {"pixels_depth_agent_pos": "rgbd", "pixels_agent_pos": "rgb", "pixels": "rgb"}
#: downward tcp orientation at home: gripper x -> world +x, gripper z -> world -z
#: bound of the non-image Box spaces (finite, as gymnasium's checker wants): metres, radians,
#: quaternion components and gripper states all stay far inside it
BOUND = 100.0
#: fraction of the control period over which the joint targets ramp to the IK solution (the
#: whole period: a shorter ramp moves the tcp in bursts at a multiple of the commanded speed,
#: and objects held by friction slip)
RAMP = 1.0
HOME_TCP_MAT = np.diag([1.0, -1.0, -1.0])
#: the ``info`` keys the env adds to the task's rule parts every step (the contact signal)
CONTACT_INFO_KEYS = ("gripper_contact", "suction_sealed")
#: extra seed word of the instruction-template generator (independent of the objects' stream)
LANGUAGE_STREAM = 0x1A6E
#: numpy dtype kinds an action may have (float, signed and unsigned int) and the names of the others
_ACTION_KINDS = "fiu"
_KIND_NAMES = {
    "b": "bool",
    "c": "complex",
    "U": "string",
    "S": "bytes",
    "O": "object",
    "M": "datetime",
    "m": "timedelta",
    "V": "structured",
}
_VALID_ACTION = (
    "valid: 7 finite real numbers (a float or int array of shape (7,), a list or a tuple), "
    "e.g. np.zeros(7, np.float32)"
)


def _short(value: Any, limit: int = 80) -> str:
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


#: valid side (pixels) of the square camera images
IMAGE_SIZE_RANGE = (16, 2048)
#: valid physics step (seconds). Above the top, MuJoCo silently raises every contact time constant
#: to two physics steps, so the stiffest contacts the tasks are tuned for (CONTACT_SOLREF's 5 ms)
#: would go soft; below the bottom a 20 Hz control step would run over 500 physics steps (20x the
#: default's cost) for an accuracy no task needs
TIMESTEP_RANGE = (1e-4, CONTACT_SOLREF[0] / 2)
#: slowest control rate (Hz): the action's per-step bounds (5 cm, 0.3 rad) and the joint-velocity
#: bound are applied per control step, so a slower rate moves the arm in ever longer jumps, and a
#: step at a tiny rate would run millions of physics steps (the fastest rate is 1 / timestep)
MIN_CONTROL_FREQ = 1.0
#: most zero-action control steps a reset may run: 50 s of settling at 20 Hz; more makes every
#: reset take minutes (and hides a scene that never comes to rest)
MAX_SETTLE_STEPS = 1000
#: IKConfig field -> (low, high, low included, integer, what it is): the controller's valid ranges
_IK_RANGES: dict[str, tuple[float, float, bool, bool, str]] = {
    "damping": (0.0, 1.0, False, False, "damped-least-squares lambda, e.g. 0.03; 0 is singular"),
    "iterations": (1, 100, True, True, "Gauss-Newton iterations per control step, e.g. 3"),
    "rot_weight": (0.0, 10.0, True, False, "metres per radian of orientation error, e.g. 0.5"),
    "nullspace_gain": (0.0, 1.0, True, False, "pull toward the home posture, e.g. 0.2"),
    "max_joint_step": (0.0, np.pi, False, False, "radians per control step, e.g. 0.35"),
    "limit_margin": (0.0, 0.5, True, False, "radians kept away from the joint limits, e.g. 0.03"),
}


def _shown(value: Any) -> str:
    """``value`` as an error message writes it (a numpy scalar as its plain number)."""
    if isinstance(value, np.generic):
        value = value.item()
    return _short(value, 40)


def _is_real(value: Any) -> bool:
    """A real number (Python or numpy int / float), not a bool (``True`` is an int to Python)."""
    return isinstance(value, int | float | np.integer | np.floating) and not isinstance(
        value, bool | np.bool_
    )


def _is_whole(value: Any) -> bool:
    return isinstance(value, int | np.integer) and not isinstance(value, bool | np.bool_)


def _in_range(value: Any, low: float, high: float, low_included: bool = True, whole: bool = False) -> bool:
    if not (_is_whole(value) if whole else _is_real(value)) or not np.isfinite(value):
        return False
    return (low <= value if low_included else low < value) and value <= high


def _interval(low: float, high: float, low_included: bool = True) -> str:
    return f"{'[' if low_included else '('}{low:g}, {high:g}]"


def check_env_numbers(
    image_size: Any, control_freq: Any, timestep: Any, settle_steps: Any, ik_config: Any
) -> int:
    """Range-check :class:`MigaEnv`'s numeric arguments; the physics steps per control step.

    Each refusal is one :class:`~miga_envs.errors.InvalidEnvArgumentError` (a ``ValueError``)
    naming the argument, its value and the valid range, raised before anything is built: a
    negative or zero ``timestep`` / ``control_freq`` would otherwise fill every state with NaN
    or divide by zero, and a negative ``settle_steps`` would silently settle nothing.
    """

    def refuse(name: str, value: Any, valid: str) -> InvalidEnvArgumentError:
        return InvalidEnvArgumentError(f"{name}={_shown(value)}: must be {valid}")

    lo, hi = IMAGE_SIZE_RANGE
    if not _in_range(image_size, lo, hi, whole=True):
        raise refuse(
            "image_size",
            image_size,
            f"an integer in [{lo}, {hi}] (pixels per side of the square camera images, e.g. 128)",
        )
    lo, hi = TIMESTEP_RANGE
    if not _in_range(timestep, lo, hi):
        raise refuse(
            "timestep",
            timestep,
            f"a finite number in [{lo:g}, {hi:g}] (seconds per physics step, e.g. 0.002)",
        )
    top = 1.0 / float(timestep)
    if not _in_range(control_freq, MIN_CONTROL_FREQ, np.inf):
        raise refuse(
            "control_freq",
            control_freq,
            f"a finite number >= {MIN_CONTROL_FREQ:g} (control steps per second, e.g. 20; at most "
            f"1/timestep = {top:.10g} with timestep={_shown(timestep)})",
        )
    steps = 1.0 / (float(control_freq) * float(timestep))  # physics steps per control step
    pair = f"control_freq={_shown(control_freq)} with timestep={_shown(timestep)}"
    if steps < 1.0 - 1e-6:
        raise InvalidEnvArgumentError(
            f"{pair}: the control period {1.0 / float(control_freq):.6g} s is shorter than one physics "
            f"step; valid: control_freq <= {top:.10g} (1/timestep), e.g. 20"
        )
    n_sub = round(steps)
    if abs(n_sub - steps) > 1e-6 * steps:
        below, above = int(np.floor(steps)), int(np.ceil(steps))
        raise InvalidEnvArgumentError(
            f"{pair}: the control period is {steps:.4g} physics steps, not a whole number; valid: "
            f"1/timestep divided by a whole number of steps, e.g. control_freq={top / below:.10g} "
            f"({below} steps) or {top / above:.10g} ({above} steps)"
        )
    if settle_steps is not None and not _in_range(settle_steps, 0, MAX_SETTLE_STEPS, whole=True):
        raise refuse(
            "settle_steps",
            settle_steps,
            f"an integer in [0, {MAX_SETTLE_STEPS}] (zero-action control steps inside reset, e.g. 5) "
            "or None (the task's own)",
        )
    if ik_config is not None:
        if not isinstance(ik_config, IKConfig):
            raise InvalidEnvArgumentError(
                f"ik_config={_shown(ik_config)}: must be a miga_envs.control.IKConfig or None"
            )
        for name, (lo, hi, low_in, whole, what) in _IK_RANGES.items():
            value = getattr(ik_config, name)
            if not _in_range(value, lo, hi, low_in, whole):
                kind = "an integer" if whole else "a finite number"
                raise refuse(f"ik_config.{name}", value, f"{kind} in {_interval(lo, hi, low_in)} ({what})")
    return n_sub


def action_array(action: Any, dim: int = 7) -> np.ndarray:
    """``action`` as a float64 ``(dim,)`` array, or :class:`InvalidActionError` naming what is wrong.

    Accepted: float or int arrays of shape ``(dim,)``, lists and tuples of ``dim`` real numbers.
    Refused (before anything is cast, so numpy never warns): complex, bool, string, bytes, object
    and other non-numeric dtypes, ragged sequences, any other shape, NaN and inf.
    """
    unchanged = "the simulation state was left unchanged"
    valid = _VALID_ACTION.replace("7", str(dim)) if dim != 7 else _VALID_ACTION
    try:
        a = np.asarray(action)
    except (ValueError, TypeError) as err:
        raise InvalidActionError(
            f"action {_short(action)} is not an array ({err}); {valid}; {unchanged}"
        ) from err
    if a.dtype.kind not in _ACTION_KINDS:
        kind = _KIND_NAMES.get(a.dtype.kind, a.dtype.kind)
        raise InvalidActionError(
            f"action {_short(action)} has a {kind} dtype ({a.dtype}); {valid}; {unchanged}"
        )
    if a.shape != (dim,):
        raise InvalidActionError(
            f"action {_short(action)} has shape {a.shape}, not ({dim},); {valid}; {unchanged}"
        )
    a = a.astype(np.float64)
    if not np.all(np.isfinite(a)):
        raise InvalidActionError(f"action {a.tolist()} contains NaN or inf; {valid}; {unchanged}")
    return a


def _make_gripper(gripper: str | Gripper) -> Gripper:
    if isinstance(gripper, Gripper):
        default_taxonomy().instance(gripper.name)
        return gripper
    if not isinstance(gripper, str):
        raise TypeError(f"gripper must be an instance name or a Gripper, got {type(gripper).__name__}")
    default_taxonomy().instance(gripper)  # unknown name: TaxonomyError listing the known instances
    return make_gripper(gripper)


class MigaEnv(gym.Env):
    """A MiGA task with a chosen platform arm and gripper instance (MuJoCo).

    ## Description

    A table scene with one arm (``franka_panda``, ``ur10``, ``ur5`` or ``xarm7``) and one gripper
    instance of the MiGA taxonomy attached at the arm's flange; the task (e.g. ``Minimal``: one
    5 cm, 200 g cube) adds its objects and its success rule. The arm is driven in Cartesian space
    through damped-least-squares differential IK onto joint position servos, at ``control_freq``
    Hz (20 by default, 25 physics substeps of 2 ms).

    ## Action Space

    ``Box(7,)``, float32: eef delta position in the world frame (3, metres, bounded by +-0.05 per
    step), eef delta rotation as a world-frame axis-angle (3, radians, +-0.3 per step), gripper
    command in [-1, 1] (-1 open / release, +1 close / suction on; each gripper maps it to its
    actuators). A list or tuple of 7 numbers, or any float / int array of shape ``(7,)``, is
    accepted; out-of-range actions are clipped to the box. NaN or inf, another shape, or a
    complex, bool, string or object dtype raise :class:`~miga_envs.errors.InvalidActionError`
    (a ``ValueError``) without touching the simulation; so does ``step()`` before the first
    ``reset()`` (:class:`~miga_envs.errors.ResetNeededError`, gymnasium's ``ResetNeeded``).

    | index | meaning | low | high |
    |---|---|---|---|
    | 0-2 | tcp delta x, y, z (m) | -0.05 | 0.05 |
    | 3-5 | tcp delta axis-angle (rad) | -0.3 | 0.3 |
    | 6 | gripper command | -1 | 1 |

    ## Observation Space

    A ``Dict``:

    - ``pixels``: ``{"front", "wrist"}`` uint8 ``(H, W, 3)`` (not with ``obs_type="state"``);
    - ``depth``: ``{"front", "wrist"}`` float32 ``(H, W)``, metres along the optical axis (only
      with ``obs_type="rgbd"``);
    - ``agent_pos``: float32 ``(8,)`` = tcp position (3, world frame), tcp orientation as an
      axis-angle (3), gripper state (2, from the gripper model);
    - ``gripper``: ``{"platform", "type", "instance"}`` int64 ``(1,)``, indices into the declared
      vocabulary ``env.unwrapped.gripper_vocabulary`` (level -> names in index order: the
      package taxonomy's, ``miga_taxonomy.default_taxonomy().vocabulary()``, at construction);
    - ``environment_state``: float32 ``(n,)``, privileged object poses (position and wxyz
      quaternion per task object).

    ## Rewards

    Sparse by default: 1.0 on a step where the task's success rule holds, else 0.0 (a task may
    override :meth:`Task.reward`). ``info["is_success"]`` carries the rule, with its parts (e.g.
    ``lift``, ``lifted``, ``held``).

    ## Info

    The task's rule and its parts (:meth:`Task.evaluate`), plus the env's contact signal about
    :attr:`target_object` (the object the rule is about), on every reset and step:

    - ``gripper_contact`` (bool): a gripper geom is in active contact with the target, or the
      suction cup holds it sealed (the signal a policy-side tool may read instead of the
      gripper's internals);
    - ``suction_sealed`` (bool): the vacuum is on and at least half of the cup's lip sits on the
      target (``SuctionCup.is_grasping``); always False for a finger gripper;
    - ``sim_unstable`` (True, only on the step the physics became unstable; the step truncates).

    ``env.unwrapped.elapsed_steps`` counts the control steps since the last reset (read-only; an
    expert uses it to notice a new episode).

    ## Starting State

    The arm starts in a home posture (solved per arm and gripper) that puts the tcp at the task's
    home point (by default 0.25 m above the table centre, pointing down), the gripper open; the
    task places and randomizes its objects with the env's seeded generator, then
    ``settle_steps`` zero-action control steps (gripper open) let everything come to rest. Same
    seed, same episode.

    ## Episode End

    Terminates on success (``terminate_on_success=True``); truncates after the task's
    ``max_episode_steps`` (gymnasium's ``TimeLimit`` added by ``gymnasium.make``), and at once if
    the physics became unstable (MuJoCo's bad-acceleration warning; ``info["sim_unstable"]``).

    ## Language

    - ``task_description`` (what LeRobot feeds a policy as ``task``): the objective only, e.g.
      "take the thin case from the stand". It names no gripper, no gripper type and no
      strategy, and it is the same for every gripper on a task: the template is drawn per
      reset from a generator seeded by the reset seed alone (not the objects' stream, not the
      gripper).
    - ``gripper_description``: the gripper-specific language of the (gripper, task) pair, e.g.
      "use the single vacuum suction cup for the UR10 to seal on the case's top face and lift it
      straight up off the stand" (instance description plus the type's way of doing the task;
      fixed per pair). Only a policy that is meant to read the gripper as text should get it.

    ## Arguments

    ``gymnasium.make("miga/<Task>-v0", platform="franka_panda", gripper="franka_hand",
    image_size=128, render_mode="rgb_array", obs_type="rgbd")``

    | argument | default | meaning |
    |---|---|---|
    | ``platform`` | ``"franka_panda"`` | arm (taxonomy platform name) |
    | ``gripper`` | ``"franka_hand"`` | gripper instance name (or a ``Gripper`` object) |
    | ``image_size`` | 128 | square camera images (pixels, 16 to 2048) |
    | ``obs_type`` | ``"rgbd"`` | ``"rgbd"``, ``"rgb"`` (no depth) or ``"state"`` (renders nothing) |
    | ``render_mode`` | ``None`` | ``"rgb_array"``: ``render()`` returns the front camera image |
    | ``control_freq`` | 20 | control steps per second (>= 1; the control period is a whole number of physics steps) |
    | ``timestep`` | 0.002 | seconds per physics step (0.0001 to 0.0025) |
    | ``settle_steps`` | task's (5) | zero-action steps inside ``reset`` (0 to 1000) |
    | ``terminate_on_success`` | True | end the episode on success |
    | ``variant`` | ``"train"`` | object variant: ``"train"`` (training objects) or ``"novel"`` (zero-shot objects; ``Task.variant_names()``) |
    | ``hide_gripper`` | False | the blind-gripper mode (below) |
    | ``task_kwargs`` | ``{}`` | options for the task's constructor |
    | ``arm_kwargs`` | ``{}`` | options for the arm (e.g. ``mesh="collision"`` for the Panda) |

    A value outside its range (or a ``control_freq`` whose period is not a whole number of
    ``timestep`` steps) raises :class:`~miga_envs.errors.InvalidEnvArgumentError` (a
    ``ValueError``) naming the argument and the valid range, before anything is built.

    ## Blind-gripper mode

    ``hide_gripper=True`` keeps the gripper's identity out of the cameras and the state, so that a
    policy can only know the gripper from the ``gripper`` ids (or the gripper description) it is
    given: the gripper's geoms are drawn by no camera (rendering only: the physics, contacts and
    success rules are unchanged), the wrist camera takes one pose in the flange frame for every
    gripper (:data:`~miga_envs.scene.BLIND_WRIST_CAMERA_POS`), the arm is driven, homed and
    observed at one flange-frame control point (:data:`~miga_envs.scene.BLIND_TCP_OFFSET` out on
    the flange axis) instead of the gripper's tcp, so its posture does not show the tool's length,
    and ``agent_pos``'s gripper dims (6-7; ``gripper.pos`` in the ``joint_pos`` layout) become the
    last gripper command and a constant 0 instead of the gripper model's own state. A reset is then
    the same observation for every gripper. What can still tell the gripper: the policy's own
    actions and how the objects respond to them (a seal and a grasp move an object differently).

    ## Version History

    - v0.1: ``hide_gripper`` (the blind-gripper mode).

    - v0: initial release (4 arms, 8 grippers, ``Minimal``); gripper-agnostic
      ``task_description``, ``gripper_description`` and ``gripper_vocabulary`` added.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 20}

    def __init__(
        self,
        task: str | type[Task] = "Minimal",
        platform: str = "franka_panda",
        gripper: str | Gripper = "franka_hand",
        image_size: int = 128,
        obs_type: str = "rgbd",
        render_mode: str | None = None,
        control_freq: float = 20.0,
        timestep: float = 0.002,
        settle_steps: int | None = None,
        terminate_on_success: bool = True,
        task_kwargs: dict | None = None,
        arm_kwargs: dict | None = None,
        ik_config: IKConfig | None = None,
        action_layout: str = "eef_delta",
        variant: str = "train",
        hide_gripper: bool = False,
    ) -> None:
        # --- validate every argument before any heavy work -------------------------------------
        obs_type = _OBS_ALIASES.get(obs_type, obs_type) if isinstance(obs_type, str) else obs_type
        if obs_type not in OBS_TYPES:
            raise InvalidEnvArgumentError(
                f"unknown obs_type {_shown(obs_type)}; valid: {', '.join(OBS_TYPES)}"
            )
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise InvalidEnvArgumentError(
                f"unknown render_mode {_shown(render_mode)}; valid: {self.metadata['render_modes']} or None"
            )
        n_sub = check_env_numbers(image_size, control_freq, timestep, settle_steps, ik_config)
        if action_layout not in ACTION_LAYOUTS:
            raise InvalidEnvArgumentError(
                f"unknown action_layout {_shown(action_layout)}; valid: {', '.join(ACTION_LAYOUTS)}"
            )
        tax = default_taxonomy()
        tax.platform(platform)
        gripper_name = gripper.name if isinstance(gripper, Gripper) else gripper
        if not isinstance(gripper_name, str):
            raise TypeError(f"gripper must be an instance name or a Gripper, got {gripper!r}")
        tax.instance(gripper_name)
        task_cls = get_task_class(task) if isinstance(task, str) else task
        task_cls.check_language()
        task_cls.check_variant(variant)  # ValueError naming the task's variants
        if task_kwargs and "variant" in task_kwargs:
            raise InvalidEnvArgumentError("pass the object variant as `variant=`, not inside `task_kwargs`")
        if platform not in ARMS:
            make_arm(platform)  # TaxonomyError: the platform has no arm model (lists those that do)
        if platform not in task_cls.supported_platforms():
            raise TaxonomyError(
                f"task {task_cls.name!r} does not support platform {platform!r} (its workspace is out "
                f"of that arm's reach or the arm has no model); supported platforms: "
                f"{', '.join(task_cls.supported_platforms())}"
            )
        gtype = tax.type_of(gripper_name)
        refused = task_cls.cell_support(gripper_name, platform)  # type supported, cell not refused
        if refused is not None:
            raise TaxonomyError(refused)
        check_gripper_fit(platform, gripper_name)  # TaxonomyError: over the arm's payload

        self.render_mode = render_mode
        self.obs_type = obs_type
        self.image_size = int(image_size)
        self.control_freq = float(control_freq)
        self.n_substeps = int(n_sub)
        self.terminate_on_success = bool(terminate_on_success)
        self.platform = platform
        self.gripper_name = gripper_name
        self.action_layout = action_layout
        if not isinstance(hide_gripper, bool):
            raise InvalidEnvArgumentError(f"hide_gripper={_shown(hide_gripper)}: must be True or False")
        #: the blind-gripper mode (see the class docstring)
        self.hide_gripper = hide_gripper

        # --- build ----------------------------------------------------------------------------
        self.arm = make_arm(platform, **(arm_kwargs or {}))
        self.gripper = _make_gripper(gripper)
        self.task_def: Task = task_cls(variant=variant, **(task_kwargs or {}))
        self.scene = build_scene(
            self.arm,
            self.gripper,
            self.task_def,
            image_size=self.image_size,
            timestep=float(timestep),
            hide_gripper=hide_gripper,
        )
        self.model = self.scene.model
        self.data = mujoco.MjData(self.model)
        self.settle_steps = self.task_def.settle_steps if settle_steps is None else int(settle_steps)

        # the env attributes LeRobot reads; the objective is re-drawn on every reset
        self.task = task_cls.name
        #: the object variant ("train": the training objects; "novel": zero-shot objects)
        self.variant = variant
        self.task_description = self.task_def.instruction()
        self.gripper_description = self.task_def.gripper_description(gripper_name)
        self.category = task_cls.category
        self.supported_gripper_types = task_cls.supported_gripper_types()
        # the vocabulary the `gripper` observation indexes into, declared by name
        self.gripper_vocabulary: dict[str, list[str]] = tax.vocabulary()
        names = {"platform": platform, "type": gtype, "instance": gripper_name}
        self.gripper_index = {
            level: np.array([self.gripper_vocabulary[level].index(names[level])], dtype=np.int64)
            for level in GRIPPER_LEVELS
        }
        self._language_rng: np.random.Generator | None = None

        # --- controller and home posture ----------------------------------------------------------
        layout = self.scene.layout
        ws_low, ws_high = self.task_def.workspace(layout)
        hx, hy, hz = self.task_def.home_tcp
        tool = BLIND_TCP_OFFSET if hide_gripper else self._tool_length()
        if self.arm.max_home_height is not None:
            excess = max(0.0, tool - self.arm.home_tool_length)
            hz = min(hz, self.arm.max_home_height - excess)
        if hide_gripper:
            # the control point sits BLIND_TCP_OFFSET out of the flange whatever the tool: let it go
            # as low as the shortest tool's tcp needs (the floor guard still keeps the gripper's
            # geometry above the table)
            ws_low = np.asarray(ws_low, float) - np.array([0.0, 0.0, BLIND_TCP_OFFSET])
        self.home_tcp_pos = np.array([hx, hy, layout.table_top_z + hz])
        self.controller = DiffIKController(
            self.model,
            self.arm.qpos_adr,
            self.arm.dof_adr,
            self.arm.joint_range,
            self.scene.control_site_id,
            np.asarray(self.arm.nominal_home, dtype=float),
            ws_low,
            ws_high,
            ik_config,
            keypoints=self.scene.control_keypoints,
            floor_z=self.task_def.floor_z(layout),
            max_joint_step=np.asarray(self.arm.max_joint_velocity, dtype=float) / self.control_freq
            if self.arm.max_joint_velocity
            else None,
        )
        mujoco.mj_resetData(self.model, self.data)
        q_home, err = self.controller.solve_home(
            self.data, self.home_tcp_pos, HOME_TCP_MAT, np.asarray(self.arm.nominal_home)
        )
        if err > 2e-3:
            raise RuntimeError(
                f"{platform} + {gripper_name}: the home tcp point {self.home_tcp_pos.tolist()} is out of reach "
                f"(IK error {err * 1000:.1f} mm)"
            )
        self.home_qpos = q_home
        self.controller.home = q_home.copy()

        # --- spaces ---------------------------------------------------------------------------
        if action_layout == "joint_pos":
            lo_deg = np.degrees(self.controller.lo)
            hi_deg = np.degrees(self.controller.hi)
            self.action_space = spaces.Box(
                np.append(lo_deg, 0.0).astype(np.float32),
                np.append(hi_deg, GRIPPER_POS_OPEN).astype(np.float32),
                dtype=np.float32,
            )
            self.action_names: tuple[str, ...] = self.arm.joint_pos_names
            self.state_names: tuple[str, ...] = self.arm.joint_pos_names
        else:
            self.action_space = spaces.Box(ACTION_LOW.copy(), ACTION_HIGH.copy(), dtype=np.float32)
            self.action_names = EEF_DELTA_ACTION_NAMES
            self.state_names = EEF_STATE_NAMES
        self._gripper_command = -1.0
        n_env = len(self.task_def.environment_state(self.model, self.data))
        obs: dict[str, spaces.Space] = {
            "agent_pos": spaces.Box(-BOUND * 10, BOUND * 10, (len(self.state_names),), dtype=np.float32),
            ENV_GRIPPER_KEY: spaces.Dict(
                {
                    level: spaces.Box(0, len(self.gripper_vocabulary[level]) - 1, (1,), dtype=np.int64)
                    for level in GRIPPER_LEVELS
                }
            ),
            "environment_state": spaces.Box(-BOUND, BOUND, (n_env,), dtype=np.float32),
        }
        size = self.image_size
        if obs_type in ("rgb", "rgbd"):
            obs["pixels"] = spaces.Dict(
                {c: spaces.Box(0, 255, (size, size, 3), dtype=np.uint8) for c in CAMERAS}
            )
        if obs_type == "rgbd":
            far = np.float32(DEPTH_FAR * 1.001)
            obs["depth"] = spaces.Dict(
                {c: spaces.Box(0.0, far, (size, size), dtype=np.float32) for c in CAMERAS}
            )
        self.observation_space = spaces.Dict(obs)

        self._renderer: RGBDRenderer | None = None
        self._frames: dict | None = None  # last rendered frames, valid for self._frame_step
        self._frame_step = -1
        self._steps = 0
        self._needs_reset = True  # step() refuses to run until the first reset()
        target = self.target_object
        self._target_body = None if target is None else self.task_def.objects[target].body_id

    # --- properties for experts and tools -------------------------------------------------------
    @property
    def control_dt(self) -> float:
        return 1.0 / self.control_freq

    @property
    def table_top_z(self) -> float:
        return self.scene.layout.table_top_z

    @property
    def elapsed_steps(self) -> int:
        """Control steps since the last :meth:`reset` (0 right after it; read-only)."""
        return self._steps

    @property
    def target_object(self) -> str | None:
        """Name of the task object the success rule is about: a lift-and-hold task's ``target``,
        else the task's only object (``None`` for a task with several and no target)."""
        if isinstance(self.task_def, LiftHoldTask):
            return self.task_def.target
        objects = list(self.task_def.objects)
        return objects[0] if len(objects) == 1 else None

    def control_target(self, pos: np.ndarray, mat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The pose of the controlled site (:attr:`Scene.control_site_id`) when the tcp is at
        (``pos``, ``mat``): the tcp pose itself, except in the blind mode, whose control point is a
        fixed flange-frame point (for an expert's IK checks, which plan tcp poses)."""
        pos, mat = np.asarray(pos, float), np.asarray(mat, float)
        if self.scene.control_site_id == self.gripper.tcp_site_id:
            return pos, mat
        offset, rot = self.scene.control_in_tcp
        return pos + mat @ offset, mat @ rot

    def tcp_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Measured tcp position (3,) and rotation matrix (3, 3), world frame."""
        sid = self.gripper.tcp_site_id
        return self.data.site_xpos[sid].copy(), self.data.site_xmat[sid].reshape(3, 3).copy()

    def object_pose(self, name: str) -> tuple[np.ndarray, np.ndarray]:
        """Position (3,) and wxyz quaternion (4,) of the task object ``name``."""
        if name not in self.task_def.objects:
            raise KeyError(
                f"task {self.task!r} has no object {name!r}; objects: {', '.join(self.task_def.objects)}"
            )
        obj = self.task_def.objects[name]
        return obj.pos(self.data), obj.quat(self.data)

    # --- gymnasium API --------------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        d.qpos[self.arm.qpos_adr] = self.home_qpos
        d.ctrl[self.arm.actuator_ids] = self.home_qpos
        d.ctrl[self.gripper.actuator_ids] = self.gripper.format_action(-1.0)
        self.task_def.reset(m, d, self.np_random)
        mujoco.mj_forward(m, d)
        self.controller.reset_goal(d)
        settle = np.zeros(7)
        settle[6] = -1.0
        self._gripper_command = -1.0
        for _ in range(self.settle_steps):
            self._control_step(settle)
        self.controller.reset_goal(d)
        self.task_def.on_settled(m, d)
        if seed is not None:
            self._language_rng = np.random.default_rng([int(seed), LANGUAGE_STREAM])
        elif self._language_rng is None:
            self._language_rng = np.random.default_rng()
        self.task_description = self.task_def.instruction(self._language_rng)
        self._steps = 0
        self._needs_reset = False
        self._frames, self._frame_step = None, -1
        info = self._info()
        return self._obs(), info

    def step(self, action):
        if self._needs_reset:
            raise ResetNeededError(
                f"{type(self).__name__}.step() before reset(): call env.reset(seed=...) first "
                "(nothing was stepped; the simulation state was left unchanged)"
            )
        a = action_array(action, self.action_space.shape[0])
        a = np.clip(a, self.action_space.low, self.action_space.high)
        if self.action_layout == "joint_pos":
            a = self._joint_action(a)
        bad_before = int(self.data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number)
        self._control_step(a)
        self._steps += 1
        info = self._info()
        reward = float(self.task_def.reward(info))
        terminated = bool(self.terminate_on_success and info["is_success"])
        # MuJoCo resets the state by itself when the simulation blows up: never continue silently
        unstable = int(self.data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number) > bad_before
        if unstable:
            info["sim_unstable"] = True
        return self._obs(), reward, terminated, unstable, info

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        if self._frames is None or self._frame_step != self._steps:
            self._frames = self._render_frames()
            self._frame_step = self._steps
        return self._frames["front"][0]

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # --- internals ------------------------------------------------------------------------------
    def _tool_length(self) -> float:
        """How far (m) the tcp sits out of the flange, along the flange's z axis."""
        d = mujoco.MjData(self.model)
        mujoco.mj_kinematics(self.model, d)
        flange = self.arm.flange_site_id
        rel = d.site_xpos[self.gripper.tcp_site_id] - d.site_xpos[flange]
        return float((d.site_xmat[flange].reshape(3, 3).T @ rel)[2])

    def _joint_action(self, a: np.ndarray) -> np.ndarray:
        """A joint_pos action (degrees, gripper.pos) as joint targets (rad) + gripper command."""
        q = np.radians(a[: self.arm.dof])
        command = 1.0 - 2.0 * float(a[-1]) / GRIPPER_POS_OPEN
        return np.append(q, command)

    def _control_step(self, a: np.ndarray) -> None:
        m, d = self.model, self.data
        if len(a) == self.arm.dof + 1 and self.action_layout == "joint_pos":
            # joint targets go to the servos like a real position-controlled arm's, bounded per
            # step by the published joint velocities
            q_now = d.qpos[self.arm.qpos_adr]
            step = a[: self.arm.dof] - q_now
            bound = self.controller.max_step
            ratio = float(np.max(np.abs(step) / bound))
            q_target = np.clip(
                q_now + (step / ratio if ratio > 1.0 else step), self.controller.lo, self.controller.hi
            )
            a = np.append(np.zeros(6), a[-1])
        else:
            self.controller.apply_delta(d, a[:3], a[3:6])
            q_target = self.controller.solve(d)
        self._gripper_command = float(a[6])
        d.ctrl[self.gripper.actuator_ids] = self.gripper.format_action(float(a[6]))
        act = self.arm.actuator_ids
        q_prev = d.ctrl[act].copy()
        ramp = max(1, int(RAMP * self.n_substeps))
        for i in range(self.n_substeps):
            if i < ramp:
                d.ctrl[act] = q_prev + ((i + 1) / ramp) * (q_target - q_prev)
            mujoco.mj_step(m, d)
        # positions, com quantities and cameras of the final state (for obs, render and IK)
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_camlight(m, d)

    def _info(self) -> dict:
        info = dict(self.task_def.evaluate(self.model, self.data))
        info["is_success"] = bool(info["is_success"])
        clash = [k for k in CONTACT_INFO_KEYS if k in info]
        if clash:
            raise RuntimeError(f"task {self.task!r} reports {clash} in info: those keys are the env's")
        info.update(self._contact_info())
        return info

    def _contact_info(self) -> dict[str, bool]:
        """The contact signal about :attr:`target_object` (see the class docstring, ## Info)."""
        body = self._target_body
        if body is None:
            return dict.fromkeys(CONTACT_INFO_KEYS, False)
        sealed = isinstance(self.gripper, SuctionCup) and self.gripper.is_grasping(self.data, body)
        touching = self.task_def.gripper_touches(self.data, body)
        return {"gripper_contact": bool(touching or sealed), "suction_sealed": bool(sealed)}

    def _render_frames(self) -> dict:
        if self._renderer is None:
            self._renderer = RGBDRenderer(
                self.model,
                self.image_size,
                self.image_size,
                self.scene.camera_ids,
                depth=self.obs_type == "rgbd",
            )
        return self._renderer.render(self.data)

    def _obs(self) -> dict[str, Any]:
        obs: dict[str, Any] = {
            "agent_pos": self._agent_pos(),
            ENV_GRIPPER_KEY: {k: v.copy() for k, v in self.gripper_index.items()},
            "environment_state": self.task_def.environment_state(self.model, self.data).astype(np.float32),
        }
        if self.obs_type != "state":
            frames = self._render_frames()
            self._frames, self._frame_step = frames, self._steps
            obs["pixels"] = {c: frames[c][0] for c in CAMERAS}
            if self.obs_type == "rgbd":
                obs["depth"] = {c: frames[c][1] for c in CAMERAS}
        return obs

    def joint_pos_state(self) -> np.ndarray:
        """The ``joint_pos`` layout's ``agent_pos`` (measured joints in degrees, then ``gripper.pos``),
        whichever layout this env is driven in (``miga-generate --action_layout=joint_pos`` records it
        while the experts drive ``eef_delta``)."""
        q = np.degrees(self.data.qpos[self.arm.qpos_adr])
        if isinstance(self.gripper, ServoGripper) and not self.hide_gripper:  # measured: the opening
            frac = self.gripper.opening(self.data)
        else:  # a cup or an air-driven soft gripper: the command is its state
            frac = (1.0 - self._gripper_command) / 2.0
        return np.append(q, GRIPPER_POS_OPEN * frac).astype(np.float32)

    def joint_pos_command(self) -> np.ndarray:
        """The last control step's command in the ``joint_pos`` layout: the arm's servo targets
        (degrees) and the commanded ``gripper.pos``, whichever layout drove the step."""
        q = np.degrees(self.data.ctrl[self.arm.actuator_ids])
        return np.append(q, GRIPPER_POS_OPEN * (1.0 - self._gripper_command) / 2.0).astype(np.float32)

    def _agent_pos(self) -> np.ndarray:
        if self.action_layout == "joint_pos":
            return self.joint_pos_state()
        sid = self.scene.control_site_id  # the tcp; in the blind mode the flange-frame control point
        pos, mat = self.data.site_xpos[sid].copy(), self.data.site_xmat[sid].reshape(3, 3)
        if self.hide_gripper:
            # the grippers' different dynamics leave ~1e-14 of noise in the pose, which at a downward
            # pose (axis-angle norm pi) decides the axis-angle's sign and survives float32 near 0: a
            # per-gripper signature at reset. Rounded far below any motion (1 nm), the same pose
            # gives the same numbers
            pos, mat = np.round(pos, 9) + 0.0, np.round(mat, 9) + 0.0  # + 0.0: no negative zeros
            # the same two numbers whatever the gripper: its command, a constant
            gstate = np.array([self._gripper_command, 0.0], dtype=np.float32)
        else:
            gstate = np.asarray(self.gripper.state(self.data), dtype=np.float32).reshape(2)
        return np.concatenate([pos, mat_to_axis_angle(mat), gstate]).astype(np.float32)

    # --- pickling (the GL context stays behind; it is recreated on the next render) --------------
    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        state["_renderer"] = None
        state["_frames"], state["_frame_step"] = None, -1
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
