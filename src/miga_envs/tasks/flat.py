"""``flat`` (singulated) tasks: one object alone, whose geometry decides which contact works.

- :class:`FlatCase` (``miga/FlatCase-v0``): a thin flat box (a large DVD / game case, ~19.4 x 16.2 x 1.5 cm)
  lies on a low stand. A suction cup lifts it from above; fingers cannot get under a 1.5 cm plate
  lying on a surface, so a finger gripper or hand first pushes it over the stand's edge and then
  pinches the overhang from the side (closing axis vertical).
- :class:`FlatBall` (``miga/FlatBall-v0``): a felt-covered ball. A suction cup cannot seal on
  its porous surface, so only grippers that enclose it take it: two jaws across its equator,
  three or two soft fingers around it, a hand cupping it.
- :class:`FlatCan` (``miga/FlatCan-v0``): a cylinder (a can) lying on its side, free to roll.
  Fingers close across its diameter with the closing axis perpendicular to its axis (along the
  axis it is too long for any aperture); a suction cup seals only along the top line.

Six more (a sponge, a remote, a tin, a cutting board, a bottle, a bar of soap) live in
:mod:`miga_envs.tasks.flat_household` (:data:`miga_envs.tasks.TASK_MODULES` loads both);
docs/tasks_flat.md describes all nine.

Every task here and in :mod:`miga_envs.tasks.stacked` derives from
:class:`~miga_envs.tasks.base.LiftHoldTask`:
success is the target lifted by the task's height above its rest pose, touched by the gripper,
for ``hold_steps`` consecutive control steps, with every part of the task's constraint holding
throughout the episode (a constraint part that fails once stays failed).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from miga_envs.collision import DYNAMIC_CONAFFINITY, STATIC_CONTYPE
from miga_envs.contact import body_touches
from miga_envs.gripper_types import ALL_TYPES, FINGERED_TYPES
from miga_envs.registration import register_task
from miga_envs.tasks.base import FULL_SIZE_ARMS, LiftHoldTask, SceneLayout, refuse_cells
from miga_envs.tasks.helpers import (
    STAND_RGBA,
    add_free_geom,
    add_static_box,
    quat_mul,
    set_box,
    set_cylinder,
    set_sphere,
    yaw_quat,
)

#: collision bits of a porous object (a felt-covered ball): it touches the table, fixtures, other
#: objects and gripper links like any free object, but never a suction pad (``PAD`` bits), so an
#: ``adhesion`` cup finds nothing to hold: the vacuum leaks through the felt. Built from the
#: conventions of :mod:`miga_envs.collision` (STATIC's contype bit instead of DYNAMIC's).
POROUS_CONTYPE, POROUS_CONAFFINITY = STATIC_CONTYPE, DYNAMIC_CONAFFINITY
#: contact time constant of thin objects pinched between two fingers: with the stiffer
#: CONTACT_SOLREF (0.005 s, 2.5 physics steps) a 1.5 cm plate squeezed from both sides chatters
#: and can be ejected; MuJoCo's default 0.02 s holds it still
SOFT_SOLREF = (0.02, 1.0)


# --- FlatCase ------------------------------------------------------------------------------------
@register_task
class FlatCase(LiftHoldTask):
    """Lift a thin flat box (a DVD case) off a low stand.

    **Scene.** A stand (a static block 15 cm high, 30 x 22 cm top, centred at x = 0.46 m, y = 0)
    on the table; the case lies flat on it, its long side roughly along x.

    **Randomization** (per episode, from the env's seeded generator): case half sizes
    (9.7 +- 0.5, 8.1 +- 0.25, 0.75 +- 0.1) cm, mass 0.10-0.18 kg, yaw +-10 deg; it lies
    shifted toward one of the stand's two long edges (side drawn at random), its near edge
    1.5-4 cm inside that edge; x offset +-2 cm. (A DVD case is 13.5 cm wide; this one is 15.7-16.7
    cm, wider than the Robotiq 3F's 15.5 cm opening, which would otherwise straddle it from above.)

    **Success rule.** The case's centre rises ``success_height`` = 0.10 m above its rest height
    while a gripper geom touches it, for ``hold_steps`` = 10 consecutive control steps, and the
    constraint ``not_dropped`` holds throughout: the case never touches the table top or the
    floor (it must not be pushed off the stand). ``info`` reports ``is_success``, ``lift``,
    ``lifted``, ``held``, ``held_steps``, ``constraint_ok``, ``not_dropped``.

    **Gripper strategies.** suction: seal on the top face and lift (``suction_top``);
    parallel jaw, three finger, dexterous: the plate is too thin to pinch from above and too wide
    for an aperture across it, so push it over the stand's edge and pinch the overhang from the
    side (``push_to_edge_side_grasp``). Not supported: soft (its compliant fingers curl away from
    a 1.5 cm plate edge and cannot hold the cantilevered case).
    """

    name = "FlatCase"
    # tabletop arms: not the SO-101: its jaw cannot do the side pinch (the 5 joints cannot hold
    # the tcp horizontal), its cup seals but does not lift the case (0/20 each)
    # (`bench/bench_expert_success.py --tasks FlatCase --platforms so101 --episodes 20`, tasks
    # opened to so101 for the measurement)
    category = "flat"
    gripper_types = ("parallel_jaw", "three_finger", "suction", "dexterous")
    instruction_templates = (
        "pick up the flat case lying on the stand",
        "lift the DVD case off the stand",
        "take the thin case from the stand",
    )
    gripper_instructions = {
        "suction": "seal on the case's top face and lift it straight up off the stand",
        **dict.fromkeys(
            ("parallel_jaw", "three_finger", "dexterous"),
            "push the case over the stand's edge, then pinch the overhang from the side and lift it",
        ),
    }
    success_height = 0.10
    hold_steps = 10
    max_episode_steps = 300
    home_tcp = (0.45, 0.0, 0.38)
    target = "case"

    #: stand: centre (x, y), half sizes (x, y), height
    STAND_CENTER = (0.46, 0.0)
    STAND_HALF = (0.15, 0.11)
    STAND_HEIGHT = 0.15
    #: object parameters (the ``novel`` variant overrides them): mean half sizes, mass range,
    #: colour, friction
    CASE_HALF = (0.097, 0.081, 0.0075)
    CASE_MASS = (0.10, 0.18)
    CASE_RGBA = (0.15, 0.3, 0.75, 1.0)
    CASE_FRICTION = (0.8, 0.005, 0.0001)
    variants = {
        "novel": {
            "CASE_HALF": (0.0915, 0.0805, 0.0085),
            "CASE_MASS": (0.16, 0.26),
            "CASE_RGBA": (0.1, 0.1, 0.12, 1.0),
            "CASE_FRICTION": (0.65, 0.005, 0.0001),
        }
    }
    variant_descriptions = {
        "train": "a blue DVD case: 18.4-20.4 x 15.7-16.7 x 1.3-1.7 cm, 0.10-0.18 kg, friction 0.8",
        "novel": "a black game case: 17.3-19.3 x 15.6-16.6 x 1.5-1.9 cm, 0.16-0.26 kg, friction 0.65",
    }

    def build(self, spec: mujoco.MjSpec, layout: SceneLayout) -> None:
        self.layout = layout
        top = layout.table_top_z + self.STAND_HEIGHT
        self.stand_top_z = top
        stand = spec.worldbody.add_body(name="stand", pos=[*self.STAND_CENTER, top - self.STAND_HEIGHT / 2])
        add_static_box(stand, "stand_geom", (*self.STAND_HALF, self.STAND_HEIGHT / 2), (0, 0, 0), STAND_RGBA)
        add_free_geom(
            self,
            spec,
            "case",
            mujoco.mjtGeom.mjGEOM_BOX,
            self.CASE_HALF,
            0.18,
            (*self.STAND_CENTER, top + self.CASE_HALF[2]),
            rgba=self.CASE_RGBA,
            friction=self.CASE_FRICTION,
            solref=SOFT_SOLREF,
        )
        self.half_size = np.array(self.CASE_HALF)
        self.edge_side = 1.0

    def bind(self, model: mujoco.MjModel, scene) -> None:
        super().bind(model, scene)
        names = ("table_top", "floor")
        self.ground_geoms = np.array([mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, n) for n in names])
        self.stand_geom = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "stand_geom")

    def stand_edge_y(self, side: float | None = None) -> float:
        """y of the stand's long edge on ``side`` (+1 / -1; default: the episode's side)."""
        s = self.edge_side if side is None else side
        return self.STAND_CENTER[1] + s * self.STAND_HALF[1]

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        half = np.array(self.CASE_HALF) + rng.uniform(-1, 1, 3) * np.array([0.005, 0.0025, 0.001])
        mass = float(rng.uniform(*self.CASE_MASS))
        yaw = float(rng.uniform(-1, 1) * math.radians(10))
        side = 1.0 if rng.uniform() < 0.5 else -1.0
        inset = float(rng.uniform(0.015, 0.04))
        dx = float(rng.uniform(-0.02, 0.02))
        obj = self.objects["case"]
        set_box(model, obj, half, mass)
        self.commit_model_edits(model)
        self.half_size, self.edge_side = half, side
        # the case's extent across y at this yaw
        ext_y = abs(half[0] * math.sin(yaw)) + abs(half[1] * math.cos(yaw))
        y = self.stand_edge_y(side) - side * (inset + ext_y)
        obj.set_pose(data, (self.STAND_CENTER[0] + dx, y, self.stand_top_z + half[2] + 0.0005), yaw_quat(yaw))

    def constraint_parts(self, model: mujoco.MjModel, data: mujoco.MjData) -> dict[str, bool]:
        return {"not_dropped": not body_touches(model, data, self.objects["case"].body_id, self.ground_geoms)}

    def environment_state(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        """Case position (3), quaternion (4, wxyz), half sizes (3)."""
        o = self.objects["case"]
        return np.concatenate([o.pos(data), o.quat(data), self.half_size]).astype(np.float32)


# --- FlatBall ------------------------------------------------------------------------------------
@register_task
class FlatBall(LiftHoldTask):
    """Lift a felt-covered ball (a tennis ball) from the table.

    **Scene.** A felt-covered ball (tennis-ball sized) rests on the table near the workspace
    centre (rolling friction keeps it from drifting); three flat coasters lie around it as
    distractors.

    **Randomization.** Radius 3.1-3.4 cm, mass 0.04-0.09 kg, position +-4 cm (x, y) around
    (0.5, 0); the three coasters (3-4 cm discs, 4 mm thick, not graspable targets) at random
    angles 10-14 cm from the ball.

    **Success rule.** The ball's centre rises ``success_height`` = 0.12 m above its rest height
    while a gripper geom touches it, for ``hold_steps`` = 10 consecutive control steps; constraint
    ``coasters_still``: no coaster is moved more than 3 cm (the grasp must not sweep the table).
    ``info``: ``is_success``, ``lift``, ``lifted``, ``held``, ``held_steps``, ``constraint_ok``,
    ``coasters_still``.

    **Gripper strategies.** parallel jaw: pinch at the equator (``pinch_equator``); three finger
    and soft: close the fingers around it from slightly above the equator (``envelop``);
    dexterous: cup it in the hand (``power_grasp``). Not supported: suction. The felt cover is
    porous, so a vacuum cup cannot hold a pressure difference on it; the model: the ball's
    collision bits (:data:`POROUS_CONTYPE`) never meet a suction pad's, so the cup's rim touches
    it but the adhesion lip has nothing to pull (``tests/tasks/test_flat_tasks.py`` runs a cup on
    it: no seal, no lift).
    """

    name = "FlatBall"
    # tabletop arms: the SO-101 (its jaw, the Koch jaw, its soft fingers) lifts the ball: 20/20
    # each (`bench/bench_expert_success.py --tasks FlatBall --platforms so101 --episodes 20`,
    # tasks opened to so101 for the measurement)
    tabletop_platforms = ("so101",)
    category = "flat"
    gripper_types = FINGERED_TYPES
    instruction_templates = (
        "pick up the tennis ball",
        "lift the ball off the table",
        "grasp the ball and raise it",
    )
    gripper_instructions = {
        "parallel_jaw": "pinch the ball between the jaws at its equator and lift it",
        **dict.fromkeys(
            ("three_finger", "soft"),
            "close the fingers around the ball from just above its equator and lift it",
        ),
        "dexterous": "cup the ball in the hand, palm above and fingers around it, and lift it",
    }
    success_height = 0.12
    hold_steps = 10
    max_episode_steps = 160
    target = "ball"
    # the one-fixed-jaw tabletop jaws on the xArm7: the ball rolls out of the pinch in the lift
    # (bench_expert_success.py --tasks FlatBall --platforms xarm7 --episodes 20: 14/20 each)
    unsupported_cells = refuse_cells(
        ("so101_jaw", "koch_jaw"),
        ("xarm7",),
        "the ball rolls out of the one-fixed-jaw pinch in the lift (14/20)",
    )
    N_COASTERS = 3
    #: object parameters (the ``novel`` variant overrides them): radius and mass ranges,
    #: colour, friction
    RADIUS = (0.031, 0.034)
    MASS = (0.04, 0.09)
    BALL_RGBA = (0.95, 0.85, 0.2, 1.0)
    BALL_FRICTION = (1.0, 0.005, 0.0005)
    variants = {
        "novel": {
            "RADIUS": (0.0275, 0.030),
            "MASS": (0.08, 0.13),
            "BALL_RGBA": (0.9, 0.35, 0.55, 1.0),
            "BALL_FRICTION": (0.8, 0.005, 0.0005),
        }
    }
    variant_descriptions = {
        "train": "a yellow felt tennis ball: radius 3.1-3.4 cm, 0.04-0.09 kg, friction 1.0",
        "novel": "a smaller, heavier pink felt ball: radius 2.75-3.0 cm, 0.08-0.13 kg, friction 0.8",
    }

    def build(self, spec: mujoco.MjSpec, layout: SceneLayout) -> None:
        self.center = layout.workspace_center
        self.table_z = layout.table_top_z
        r = self.RADIUS[1]
        add_free_geom(
            self,
            spec,
            "ball",
            mujoco.mjtGeom.mjGEOM_SPHERE,
            (r, 0, 0),
            0.06,
            self.center + np.array([0, 0, r]),
            rgba=self.BALL_RGBA,
            friction=self.BALL_FRICTION,
        )
        for i in range(self.N_COASTERS):
            add_free_geom(
                self,
                spec,
                f"coaster{i}",
                mujoco.mjtGeom.mjGEOM_CYLINDER,
                (0.02, 0.002, 0),
                0.01,
                self.center + np.array([0.12, 0.04 * i, 0.002]),
                rgba=(0.3, 0.55, 0.35, 1.0),
            )
        self.radius = r

    def bind(self, model: mujoco.MjModel, scene) -> None:
        super().bind(model, scene)
        # rolling friction on the ball (condim 6) so a nudge does not send it across the table
        g = int(self.objects["ball"].geom_ids[0])
        model.geom_condim[g] = 6
        # the felt cover is porous: no suction pad can seal on it (see POROUS_CONTYPE)
        model.geom_contype[g] = POROUS_CONTYPE
        model.geom_conaffinity[g] = POROUS_CONAFFINITY

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        r = float(rng.uniform(*self.RADIUS))
        mass = float(rng.uniform(*self.MASS))
        xy = self.center[:2] + rng.uniform(-0.04, 0.04, 2)
        ball = self.objects["ball"]
        set_sphere(model, ball, r, mass)
        self.radius = r
        ball.set_pose(data, (*xy, self.table_z + r + 0.0005))
        angles = rng.uniform(0, 2 * math.pi) + np.arange(self.N_COASTERS) * 2 * math.pi / self.N_COASTERS
        angles = angles + rng.uniform(-0.4, 0.4, self.N_COASTERS)
        for i, a in enumerate(angles):
            d = float(rng.uniform(0.10, 0.14))
            cr = float(rng.uniform(0.015, 0.02))
            c = self.objects[f"coaster{i}"]
            set_cylinder(model, c, cr, 0.002, 0.01)
            c.set_pose(data, (xy[0] + d * math.cos(a), xy[1] + d * math.sin(a), self.table_z + 0.0025))
        self.commit_model_edits(model)

    def constraint_parts(self, model: mujoco.MjModel, data: mujoco.MjData) -> dict[str, bool]:
        moved = max(
            float(
                np.linalg.norm(
                    self.objects[f"coaster{i}"].pos(data)[:2] - self.objects[f"coaster{i}"].rest_pos[:2]
                )
            )
            for i in range(self.N_COASTERS)
        )
        return {"coasters_still": moved <= 0.03}

    def environment_state(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        """Ball pose (7) and radius (1), then each coaster's pose (7)."""
        parts = [self.objects["ball"].pos(data), self.objects["ball"].quat(data), [self.radius]]
        for i in range(self.N_COASTERS):
            o = self.objects[f"coaster{i}"]
            parts += [o.pos(data), o.quat(data)]
        return np.concatenate(parts).astype(np.float32)


# --- FlatCan -------------------------------------------------------------------------------------
@register_task
class FlatCan(LiftHoldTask):
    """Lift a can (a cylinder) lying on its side.

    **Scene.** The can lies on the table near the workspace centre, its axis horizontal at a
    random yaw; rolling friction keeps it from rolling away on a nudge.

    **Randomization.** Radius 3.0-3.4 cm, length 12-15 cm, mass 0.15-0.35 kg, yaw +-60 deg,
    position +-4 cm (x, y) around (0.5, 0).

    **Success rule.** The can's centre rises ``success_height`` = 0.12 m above its rest height
    while a gripper geom touches it, for ``hold_steps`` = 10 consecutive steps; constraint
    ``stays_level``: the can's axis stays within 35 deg of horizontal (held by one end it would
    swing down and slip). ``info``: ``is_success``, ``lift``, ``lifted``, ``held``, ``held_steps``,
    ``constraint_ok``, ``stays_level``.

    **Gripper strategies.** parallel jaw, three finger, soft: close across the diameter at the
    can's middle, closing axis perpendicular to the can's axis (``pinch_across``): along the axis
    it is longer than any aperture; dexterous: a power grasp across the middle
    (``power_grasp``); suction: seal on the top line of the curved side at the middle
    (``suction_top_line``): only the lip pads along the axis touch.
    """

    name = "FlatCan"
    # tabletop arms: the SO-101 (its jaw, the Koch jaw, its soft fingers, its suction cup)
    # lifts the can: 20/20 each (`bench/bench_expert_success.py --tasks FlatCan --platforms
    # so101 --episodes 20`, tasks opened to so101 for the measurement)
    tabletop_platforms = ("so101",)
    category = "flat"
    gripper_types = ALL_TYPES
    instruction_templates = (
        "pick up the can lying on its side",
        "lift the fallen can",
    )
    gripper_instructions = {
        **dict.fromkeys(
            ("parallel_jaw", "three_finger", "soft"),
            "close across the can's diameter at its middle, the closing axis perpendicular to the can's axis, and lift it",
        ),
        "suction": "seal on the top line of the can's side and lift it",
        "dexterous": "wrap the hand around the can's middle and lift it",
    }
    success_height = 0.12
    hold_steps = 10
    max_episode_steps = 160
    target = "can"
    # the one-fixed-jaw tabletop jaws on the full-size arms (they hold it on the SO-101: 20/20):
    # the can slips out in the lift, franka_panda 7/20 (so101_jaw) and 9/20 (koch_jaw), xArm7 9/20
    # each (bench_expert_success.py --tasks FlatCan --episodes 20)
    unsupported_cells = refuse_cells(
        ("so101_jaw", "koch_jaw"),
        FULL_SIZE_ARMS,
        "on a full-size arm the can slips out of the one-fixed-jaw pinch in the lift (7-9/20)",
    )
    #: object parameters (the ``novel`` variant overrides them): radius, half length and mass
    #: ranges, colour, friction
    RADIUS = (0.030, 0.034)
    HALF_LENGTH = (0.06, 0.075)
    MASS = (0.15, 0.35)
    CAN_RGBA = (0.75, 0.1, 0.12, 1.0)
    CAN_FRICTION = (1.0, 0.005, 0.002)
    variants = {
        "novel": {
            "RADIUS": (0.028, 0.0305),
            "HALF_LENGTH": (0.078, 0.085),
            "MASS": (0.25, 0.40),
            "CAN_RGBA": (0.75, 0.78, 0.82, 1.0),
            "CAN_FRICTION": (0.8, 0.005, 0.002),
        }
    }
    variant_descriptions = {
        "train": "a red can: radius 3.0-3.4 cm, 12-15 cm long, 0.15-0.35 kg, friction 1.0",
        "novel": "a slim silver energy-drink can: radius 2.8-3.05 cm, 15.6-17 cm long, 0.25-0.40 kg, friction 0.8",
    }

    def build(self, spec: mujoco.MjSpec, layout: SceneLayout) -> None:
        self.center = layout.workspace_center
        self.table_z = layout.table_top_z
        self.radius, self.half_length = 0.032, 0.07
        # cylinder axis is the body z axis; lying: body turned by 90 deg about its x axis
        add_free_geom(
            self,
            spec,
            "can",
            mujoco.mjtGeom.mjGEOM_CYLINDER,
            (self.radius, self.half_length, 0),
            0.25,
            self.center + np.array([0, 0, self.radius]),
            rgba=self.CAN_RGBA,
        )

    def bind(self, model: mujoco.MjModel, scene) -> None:
        super().bind(model, scene)
        g = int(self.objects["can"].geom_ids[0])
        model.geom_condim[g] = 6  # rolling friction: a lying can does not roll away on a nudge
        model.geom_friction[g] = self.CAN_FRICTION

    def axis(self, data: mujoco.MjData) -> np.ndarray:
        """The can's axis (unit, world frame)."""
        q = self.objects["can"].quat(data)
        m = np.zeros(9)
        mujoco.mju_quat2Mat(m, q)
        return m.reshape(3, 3)[:, 2]

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        r = float(rng.uniform(*self.RADIUS))
        hl = float(rng.uniform(*self.HALF_LENGTH))
        mass = float(rng.uniform(*self.MASS))
        yaw = float(rng.uniform(-1, 1) * math.radians(60))
        xy = self.center[:2] + rng.uniform(-0.04, 0.04, 2)
        can = self.objects["can"]
        set_cylinder(model, can, r, hl, mass)
        self.radius, self.half_length = r, hl
        # body z (the axis) horizontal along yaw: turn z onto x (about y), then yaw about z
        q_lie = np.array([math.cos(math.pi / 4), 0.0, math.sin(math.pi / 4), 0.0])
        can.set_pose(data, (*xy, self.table_z + r + 0.0005), quat_mul(yaw_quat(yaw), q_lie))
        self.commit_model_edits(model)

    def constraint_parts(self, model: mujoco.MjModel, data: mujoco.MjData) -> dict[str, bool]:
        tilt = math.degrees(math.asin(min(1.0, abs(float(self.axis(data)[2])))))
        return {"stays_level": tilt <= 35.0}

    def environment_state(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        """Can pose (7), radius, half length."""
        o = self.objects["can"]
        return np.concatenate([o.pos(data), o.quat(data), [self.radius, self.half_length]]).astype(np.float32)
