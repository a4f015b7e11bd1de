"""Scripted, gripper-specific experts for the MiGA tasks.

Using an expert
---------------
::

    import gymnasium as gym, miga_envs

    env = gym.make("miga/FlatCase-v0", platform="ur10", gripper="robotiq_2f85", obs_type="state")
    obs, info = env.reset(seed=3)
    expert = miga_envs.make_expert(env, noise=0.3, seed=3)      # after reset
    while True:
        action = expert.act(obs)                  # float32 (7,), inside env.action_space
        obs, r, term, trunc, info = env.step(action)
        print(expert.substep)                     # "approach", "push_to_edge", ... (this step's label)
        if term or trunc or expert.done:
            break

``make_expert(env, noise=0.0, seed=None, failure=None, strategy=None)``:

- ``noise`` (>= 0): 0 is the nominal demonstration; 1 adds ~3 mm / step Gaussian action noise on
  free-space moves, waypoint jitter (phases declare how much) and +-15 % speed per episode;
- ``seed``: the expert's own generator (noise, failure choices);
- ``failure``: ``"early_release"`` (the gripper opens / vents part-way up the lift; the
  sub-step label becomes ``"early_release"``), ``"missed_grasp"`` (the move onto the grasp pose
  stops 6 cm short along the approach axis, so the gripper closes on air), ``"wrong_strategy"``
  (a strategy written for another gripper type of the task is used); ``expert.failure_mode``
  names it, empty for a nominal expert;
- ``strategy``: pick a strategy by name (any strategy of the task, also one written for another
  gripper type: the cross-strategy experiment); default: the task's default strategy for the
  env's gripper type. No strategy for the (task, type): :class:`ExpertError` listing what exists.

An expert has ``act(obs)``, ``substep`` (label of the last action's phase), ``substeps``
(ordered labels of the plan), ``substep_descriptions``, ``strategy`` (name), ``done`` (every
phase finished; it then holds), ``failure_mode``, ``profile`` (:class:`GripperProfile`) and
``reset()``. A new episode (the env's step counter went back to 0) re-plans by itself.

Writing a strategy
------------------
A strategy is a function ``build(ex) -> list[Phase]`` registered for a task and its gripper
types; it runs at the start of every episode and may read privileged state through the expert
(``ex.obj_pos(name)``, ``ex.obj_quat(name)``, ``ex.obj_mat(name)``, ``ex.tcp_pos``,
``ex.tcp_mat``, ``ex.table_top_z``, ``ex.task`` (the Task object: sizes, fixtures),
``ex.profile``, ``ex.memory`` (a dict for the episode), ``ex.rng``)::

    from miga_envs.experts import Actuate, Hold, MoveTo, register_strategy
    from miga_envs.experts.primitives import down_mat

    @register_strategy("MyTask", "pinch_top", ("parallel_jaw", "three_finger"))
    def pinch_top(ex):
        p = ex.obj_pos("box")
        R = down_mat(0.0)
        up = p + [0, 0, 0.10]
        return [
            MoveTo("approach", up, R, grip=-1, free=True, jitter=0.005),
            MoveTo("descend", p, R, grip=-1, speed=0.015, role="reach"),
            Actuate("grasp", grip=+1),                  # waits ex.profile.close_steps
            MoveTo("lift", p + [0, 0, 0.15], R, grip=+1, speed=0.015, role="lift"),
            Hold("hold", 20, grip=+1),
        ]

Every phase label a strategy can emit must be a label of the sub-step vocabulary,
``miga_taxonomy.default_taxonomy().substep_vocabulary()`` (the ``[substep.<label>]`` entries of
the taxonomy file; append a new label there with a generic description): datasets store
``substep_index`` as an index into that vocabulary.

Phases (:mod:`miga_envs.experts.base`):

- :class:`MoveTo` ``(label, pos, rot=None, grip=-1, *, speed, rot_speed, tol, rot_tol, settle,
  max_steps, track, jitter, free, role, until)``: P-control of the measured tcp to a pose
  (targets may be callables of the expert, resolved at the phase start or every step with
  ``track=True``); ``role="reach"`` marks the move onto the grasp pose (``missed_grasp`` acts
  there), ``role="lift"`` the lift (``early_release`` acts there);
- :class:`Actuate` ``(label, grip, steps=None)``: arm still, set the gripper command, wait
  (default: the gripper's close / open time);
- :class:`Hold` ``(label, steps, grip=None)``: keep everything as it is;
- :class:`Call` ``(label, fn)``: run ``fn(ex)`` between phases (no control step);
- :class:`Later` ``(build, ex)``: phases planned from the live state when the plan reaches it
  (e.g. pick the box once the board covering it is gone); ``ex`` previews the labels;
- every phase takes ``until=f(ex) -> bool`` to end early, and ``max_steps``.

Registry: :func:`register_strategy`, :func:`list_strategies`, :func:`strategies_for`,
:func:`get_strategy`; :data:`STRATEGIES` maps ``(task, name)`` to :class:`Strategy`. Built-in
strategies live beside their task, in the task's module (``miga_envs.tasks.flat.flat_case``:
the ``FlatCase`` class and its strategies), and register with it.

Primitives (:mod:`miga_envs.experts.primitives`): rotations (``down_mat(yaw)``,
``side_mat(approach_xy)``, ``tilt_about``, ``yaw_of_quat``, ``nearest_equivalent_yaw``,
``yaw_near``), ``gripper_profile(env)`` (tip depth, extents, close time, aperture, symmetry,
and the gripper class's grasp parameters: ``ex.profile.need("finger_half_width")``, a
``GripperError`` naming the gripper when it has none), ``command_for_half_gap``,
``top_grasp_height``, ``closing_yaw_for_box``, and the phase recipes every category shares:
``top_pick_phases``, ``side_pick_phases``, ``push_to_edge_side_grasp_phases``,
``suction_plate_phases``.
"""

from miga_envs.experts.base import (
    FAILURE_DESCRIPTIONS,
    FAILURE_MODES,
    STRATEGIES,
    Actuate,
    Call,
    Expert,
    ExpertError,
    Hold,
    Later,
    MoveTo,
    Phase,
    Strategy,
    get_strategy,
    list_strategies,
    make_expert,
    register_strategy,
    strategies_for,
)
from miga_envs.experts.primitives import GripperProfile, gripper_profile

__all__ = [
    "FAILURE_DESCRIPTIONS",
    "FAILURE_MODES",
    "STRATEGIES",
    "Actuate",
    "Call",
    "Expert",
    "ExpertError",
    "GripperProfile",
    "Hold",
    "Later",
    "MoveTo",
    "Phase",
    "Strategy",
    "get_strategy",
    "gripper_profile",
    "list_strategies",
    "load_all_strategies",
    "make_expert",
    "register_strategy",
    "strategies_for",
]


def load_all_strategies() -> None:
    """Import every built-in strategy module (what :func:`make_expert` does on first use)."""
    from miga_envs.experts.base import load_builtin_strategies

    load_builtin_strategies()
