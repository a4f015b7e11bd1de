"""More ``flat`` (singulated) tasks: everyday objects alone on the table or a stand, each with a
property that decides which contact works.

- :class:`FlatSponge` (``miga/FlatSponge-v0``): a kitchen sponge, porous foam: a suction cup
  cannot hold a pressure difference on it; fingers close across its width.
- :class:`FlatRemote` (``miga/FlatRemote-v0``): a TV remote lying flat, longer than every
  aperture: fingers close across its width, a cup seals on its flat face.
- :class:`FlatTin` (``miga/FlatTin-v0``): a round biscuit tin wider than a parallel jaw's
  opening: a cup seals on the lid, wide grippers close around the rim.
- :class:`FlatBoard` (``miga/FlatBoard-v0``): a cutting board on a stand, wider than every
  aperture and too thin to pinch from above: a cup seals on its face, fingers push it over the
  stand's edge and pinch the overhang (as :class:`~miga_envs.tasks.flat.FlatCase`).
- :class:`FlatBottle` (``miga/FlatBottle-v0``): a tall bottle standing upright that must stay
  upright: fingers close across its body as deep as their housing allows, a cup seals on the cap.
- :class:`FlatSoap` (``miga/FlatSoap-v0``): a wet bar of soap (friction 0.3): a cup does not
  care, stiff jaws squeeze it, three curled fingers reach under its edges.

All derive from :class:`~miga_envs.tasks.base.LiftHoldTask` (the one success rule).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from miga_envs.gripper_types import FINGERED_TYPES
from miga_envs.registration import register_task
from miga_envs.tasks.base import FULL_SIZE_ARMS, LiftHoldTask, SceneLayout, refuse_cells
from miga_envs.tasks.flat import POROUS_CONAFFINITY, POROUS_CONTYPE, SOFT_SOLREF, FlatCase
from miga_envs.tasks.helpers import add_free_geom, set_box, set_cylinder, tilt_deg, yaw_quat


class _TableBoxTask(LiftHoldTask):
    """A box-shaped object alone on the table near the workspace centre (shared scene code).

    Subclasses set ``target`` and the object parameters ``HALF`` (mean half sizes), ``HALF_JITTER``
    (+- per axis), ``MASS`` (range), ``RGBA``, ``FRICTION``, ``YAW`` (+- range, rad).
    """

    category = "flat"
    success_height = 0.12
    hold_steps = 10
    max_episode_steps = 160
    HALF = (0.05, 0.03, 0.02)
    HALF_JITTER = (0.0, 0.0, 0.0)
    MASS = (0.05, 0.1)
    RGBA = (0.8, 0.2, 0.2, 1.0)
    FRICTION = (1.0, 0.005, 0.0001)
    YAW = math.pi / 2
    #: position range (+- m, x and y) around (0.5, 0)
    SHIFT = 0.04

    def build(self, spec: mujoco.MjSpec, layout: SceneLayout) -> None:
        self.center = layout.workspace_center
        self.table_z = layout.table_top_z
        self.half_size = np.array(self.HALF, dtype=float)
        add_free_geom(
            self,
            spec,
            self.target,
            mujoco.mjtGeom.mjGEOM_BOX,
            self.HALF,
            float(np.mean(self.MASS)),
            self.center + np.array([0, 0, self.HALF[2]]),
            rgba=self.RGBA,
            friction=self.FRICTION,
        )

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        half = np.array(self.HALF) + rng.uniform(-1, 1, 3) * np.array(self.HALF_JITTER)
        mass = float(rng.uniform(*self.MASS))
        yaw = float(rng.uniform(-1, 1) * self.YAW)
        xy = self.center[:2] + rng.uniform(-self.SHIFT, self.SHIFT, 2)
        obj = self.objects[self.target]
        set_box(model, obj, half, mass)
        self.commit_model_edits(model)
        self.half_size = half
        obj.set_pose(data, (*xy, self.table_z + half[2] + 0.0005), yaw_quat(yaw))

    def environment_state(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        """Object position (3), quaternion (4, wxyz), half sizes (3)."""
        o = self.objects[self.target]
        return np.concatenate([o.pos(data), o.quat(data), self.half_size]).astype(np.float32)


# --- FlatSponge ------------------------------------------------------------------------------------
@register_task
class FlatSponge(_TableBoxTask):
    """Lift a kitchen sponge (a porous foam block) from the table.

    **Scene.** A sponge lies flat on the table near the workspace centre.

    **Randomization.** Half sizes (5.5 +- 0.3, 3.4 +- 0.2, 2.2 +- 0.2) cm, mass 0.02-0.05 kg,
    yaw +-90 deg, position +-4 cm (x, y) around (0.5, 0).

    **Success rule.** The sponge's centre rises ``success_height`` = 0.12 m above its rest
    height while a gripper geom touches it, for ``hold_steps`` = 10 consecutive control steps;
    constraint ``stays_flat``: it never tilts more than 35 deg (a grasp by one corner swings
    it). ``info``: ``is_success``, ``lift``, ``lifted``, ``held``, ``held_steps``,
    ``constraint_ok``, ``stays_flat``.

    **Gripper strategies.** parallel jaw: close across the sponge's narrow side at mid height
    (``pinch_width``): it is longer than the jaws open; three finger and soft: close the
    fingers around it from just above its middle (``envelop``); dexterous: cup it in the hand
    (``power_grasp``, the hand's power-grasp offset). Not supported: suction. The open-cell
    foam lets air through, so a cup cannot hold a vacuum on it; the model: the sponge carries
    the porous collision bits (:data:`~miga_envs.tasks.flat.POROUS_CONTYPE`) that never meet a
    suction pad's, so the lip has nothing to pull (``tests/tasks/test_flat_household.py`` runs a
    cup on it: no lift).
    """

    name = "FlatSponge"
    gripper_types = FINGERED_TYPES
    instruction_templates = (
        "pick up the sponge",
        "lift the kitchen sponge off the table",
        "grasp the sponge and raise it",
    )
    gripper_instructions = {
        "parallel_jaw": "close the jaws across the sponge's narrow side and lift it",
        **dict.fromkeys(
            ("three_finger", "soft"),
            "close the fingers around the sponge from just above its middle and lift it",
        ),
        "dexterous": "cup the sponge in the hand, palm on top and fingers around it, and lift it",
    }
    target = "sponge"
    # bench_expert_success.py --tasks FlatSponge --platforms xarm7 --episodes 20
    unsupported_cells = refuse_cells(
        ("so101_jaw", "koch_jaw"),
        ("xarm7",),
        "the sponge slips out of the one-fixed-jaw pinch in the lift (14-16/20)",
    )
    HALF = (0.055, 0.034, 0.022)
    HALF_JITTER = (0.003, 0.002, 0.002)
    MASS = (0.02, 0.05)
    RGBA = (0.95, 0.8, 0.2, 1.0)
    FRICTION = (1.2, 0.005, 0.0001)
    variants = {
        "novel": {
            "HALF": (0.052, 0.033, 0.023),
            "MASS": (0.03, 0.06),
            "RGBA": (0.25, 0.55, 0.9, 1.0),
            "FRICTION": (1.25, 0.005, 0.0001),
        }
    }
    variant_descriptions = {
        "train": "a yellow foam sponge: 10.4-11.6 x 6.4-7.2 x 4.0-4.8 cm, 0.02-0.05 kg, friction 1.2",
        "novel": "a blue foam scrubbing block: 9.8-11.0 x 6.2-7.0 x 4.2-5.0 cm, 0.03-0.06 kg, friction 1.25",
    }

    def bind(self, model: mujoco.MjModel, scene) -> None:
        super().bind(model, scene)
        g = int(self.objects["sponge"].geom_ids[0])
        # open-cell foam: no suction pad can seal on it (see POROUS_CONTYPE)
        model.geom_contype[g] = POROUS_CONTYPE
        model.geom_conaffinity[g] = POROUS_CONAFFINITY

    def constraint_parts(self, model: mujoco.MjModel, data: mujoco.MjData) -> dict[str, bool]:
        return {"stays_flat": tilt_deg(self.objects["sponge"].quat(data)) <= 35.0}


# --- FlatRemote -------------------------------------------------------------------------------------
@register_task
class FlatRemote(_TableBoxTask):
    """Lift a TV remote lying flat on the table.

    **Scene.** The remote (a long, narrow box) lies on the table near the workspace centre at a
    random yaw.

    **Randomization.** Half sizes (8.75 +- 0.5, 2.4 +- 0.15, 1.1 +- 0.1) cm, mass 0.10-0.18 kg,
    yaw +-90 deg, position +-4 cm (x, y) around (0.5, 0).

    **Success rule.** The remote's centre rises ``success_height`` = 0.12 m above its rest
    height while a gripper geom touches it, for ``hold_steps`` = 10 consecutive control steps;
    constraint ``stays_level``: its long axis stays within 30 deg of horizontal (held by one
    end it swings down and slips out). ``info``: ``is_success``, ``lift``, ``lifted``, ``held``,
    ``held_steps``, ``constraint_ok``, ``stays_level``.

    **Gripper strategies.** parallel jaw, soft: close across the remote's width at its middle,
    at mid height (``pinch_width``): at 16.5-18.5 cm it is longer than every aperture, and off the
    middle it tips; three finger: close across the width from the top face (``envelop_width``):
    the Robotiq 3F's fingertips swing inward and down as they close, so from mid height they
    pass under the 2.2 cm body (0/3 there), from the top face they close on its long edges;
    suction: seal on the flat top face at the centre of mass (``suction_face``). Not supported:
    dexterous: the Shadow hand's power synergy cages objects of about 4 cm and more between its
    fingers and thumb; over a 2.2 cm remote on the table its thumb closes above it (0/3 at every
    tried grasp offset; the Inspire hand lifts it, 5/5).
    """

    name = "FlatRemote"
    gripper_types = ("parallel_jaw", "three_finger", "soft", "suction")
    instruction_templates = (
        "pick up the remote control",
        "lift the TV remote off the table",
    )
    gripper_instructions = {
        **dict.fromkeys(
            ("parallel_jaw", "three_finger", "soft"),
            "close across the remote's width at its middle and lift it level",
        ),
        "suction": "seal on the middle of the remote's top face and lift it level",
        "dexterous": "wrap the hand across the remote's middle and lift it level",
    }
    target = "remote"
    # bench_expert_success.py --tasks FlatRemote --platforms xarm7 --episodes 20
    unsupported_cells = refuse_cells(
        ("so101_jaw",), ("xarm7",), "the remote slips out of the one-fixed-jaw pinch in the lift (17/20)"
    )
    HALF = (0.0875, 0.024, 0.011)
    HALF_JITTER = (0.005, 0.0015, 0.001)
    MASS = (0.10, 0.18)
    RGBA = (0.12, 0.12, 0.14, 1.0)
    FRICTION = (0.9, 0.005, 0.0001)
    variants = {
        "novel": {
            "HALF": (0.080, 0.021, 0.012),
            "MASS": (0.12, 0.20),
            "RGBA": (0.85, 0.85, 0.88, 1.0),
            "FRICTION": (0.75, 0.005, 0.0001),
        }
    }
    variant_descriptions = {
        "train": "a black TV remote: 16.5-18.5 x 4.5-5.1 x 2.0-2.4 cm, 0.10-0.18 kg, friction 0.9",
        "novel": "a white air-conditioner remote: 15.0-17.0 x 3.9-4.5 x 2.2-2.6 cm, 0.12-0.20 kg, friction 0.75",
    }

    def constraint_parts(self, model: mujoco.MjModel, data: mujoco.MjData) -> dict[str, bool]:
        m = np.zeros(9)
        mujoco.mju_quat2Mat(m, self.objects["remote"].quat(data))
        long_axis = m.reshape(3, 3)[:, 0]
        return {"stays_level": math.degrees(math.asin(min(1.0, abs(float(long_axis[2]))))) <= 30.0}


# --- FlatTin ----------------------------------------------------------------------------------------
@register_task
class FlatTin(LiftHoldTask):
    """Lift a round biscuit tin from the table.

    **Scene.** A flat round tin (a short cylinder, lid up) stands on the table near the
    workspace centre.

    **Randomization.** Radius 4.4-4.6 cm, half height 1.6-2.0 cm, mass 0.15-0.30 kg, yaw (a
    round tin: irrelevant), position +-4 cm (x, y) around (0.5, 0).

    **Success rule.** The tin's centre rises ``success_height`` = 0.12 m above its rest height
    while a gripper geom touches it, for ``hold_steps`` = 10 consecutive control steps;
    constraint ``stays_level``: its lid never tilts more than 30 deg (the biscuits slide).
    ``info``: ``is_success``, ``lift``, ``lifted``, ``held``, ``held_steps``, ``constraint_ok``,
    ``stays_level``.

    **Gripper strategies.** suction: seal on the middle of the lid (``suction_lid``); three
    finger, soft: spread the fingers around the rim and close from just above the tin's middle
    (``envelop_rim``): the Robotiq 3F opens 15.5 cm, the soft gripper 10 cm. Not supported:
    parallel jaw: at 8.8-9.2 cm across, the tin is wider than a Franka Hand's 8 cm or a
    2F-85's 8.6 cm opening (``tests/tasks/test_flat_household.py`` closes a Franka Hand on
    it: no lift); dexterous: the Shadow hand's power synergy does not cage a 3-4 cm high disc
    this wide (0/3 at each of 9 grasp offsets tried, on a first 9.2-9.8 cm tin).
    """

    name = "FlatTin"
    category = "flat"
    gripper_types = ("three_finger", "soft", "suction")
    instruction_templates = (
        "pick up the biscuit tin",
        "lift the round tin off the table",
    )
    gripper_instructions = {
        "suction": "seal on the middle of the tin's lid and lift it",
        "three_finger": "spread the fingers around the tin's rim, close them and lift it level",
        "dexterous": "span the lid with the hand, curl the fingers under the rim and lift it level",
    }
    success_height = 0.12
    hold_steps = 10
    max_episode_steps = 160
    target = "tin"
    RADIUS = (0.044, 0.046)
    HALF_HEIGHT = (0.016, 0.020)
    MASS = (0.15, 0.30)
    RGBA = (0.2, 0.35, 0.65, 1.0)
    FRICTION = (0.8, 0.005, 0.0001)
    variants = {
        "novel": {
            "RADIUS": (0.0435, 0.0455),
            "HALF_HEIGHT": (0.022, 0.026),
            "MASS": (0.20, 0.35),
            "RGBA": (0.75, 0.15, 0.15, 1.0),
            "FRICTION": (0.7, 0.005, 0.0001),
        }
    }
    variant_descriptions = {
        "train": "a blue biscuit tin: 8.8-9.2 cm across, 3.2-4.0 cm high, 0.15-0.30 kg, friction 0.8",
        "novel": "a red sweets tin: 8.7-9.1 cm across, 4.4-5.2 cm high, 0.20-0.35 kg, friction 0.7",
    }

    def build(self, spec: mujoco.MjSpec, layout: SceneLayout) -> None:
        self.center = layout.workspace_center
        self.table_z = layout.table_top_z
        self.radius, self.half_height = self.RADIUS[1], self.HALF_HEIGHT[1]
        add_free_geom(
            self,
            spec,
            "tin",
            mujoco.mjtGeom.mjGEOM_CYLINDER,
            (self.radius, self.half_height, 0),
            0.2,
            self.center + np.array([0, 0, self.half_height]),
            rgba=self.RGBA,
            friction=self.FRICTION,
        )

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        r = float(rng.uniform(*self.RADIUS))
        hh = float(rng.uniform(*self.HALF_HEIGHT))
        mass = float(rng.uniform(*self.MASS))
        xy = self.center[:2] + rng.uniform(-0.04, 0.04, 2)
        tin = self.objects["tin"]
        set_cylinder(model, tin, r, hh, mass)
        self.commit_model_edits(model)
        self.radius, self.half_height = r, hh
        tin.set_pose(data, (*xy, self.table_z + hh + 0.0005), yaw_quat(float(rng.uniform(-math.pi, math.pi))))

    def constraint_parts(self, model: mujoco.MjModel, data: mujoco.MjData) -> dict[str, bool]:
        return {"stays_level": tilt_deg(self.objects["tin"].quat(data)) <= 30.0}

    def environment_state(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        """Tin pose (7), radius, half height."""
        o = self.objects["tin"]
        return np.concatenate([o.pos(data), o.quat(data), [self.radius, self.half_height]]).astype(np.float32)


# --- FlatBoard --------------------------------------------------------------------------------------
@register_task
class FlatBoard(FlatCase):
    """Lift a cutting board off a low stand.

    **Scene.** As :class:`~miga_envs.tasks.flat.FlatCase`: a static stand 15 cm high with a
    30 x 22 cm top at x = 0.46 m; the board lies flat on it, its long side roughly along x.

    **Randomization.** Board half sizes (11.5 +- 0.5, 8.2 +- 0.25, 1.1 +- 0.1) cm, mass
    0.25-0.40 kg, yaw +-10 deg; shifted toward one of the stand's long edges (side random), its
    near edge 1.5-4 cm inside that edge; x offset +-2 cm.

    **Success rule.** The board's centre rises ``success_height`` = 0.10 m above its rest
    height while a gripper geom touches it, for ``hold_steps`` = 10 consecutive control steps;
    constraint ``not_dropped``: the board never touches the table top or the floor. ``info``:
    ``is_success``, ``lift``, ``lifted``, ``held``, ``held_steps``, ``constraint_ok``,
    ``not_dropped``.

    **Gripper strategies.** suction: seal on the top face and lift (``suction_top``); parallel
    jaw, three finger, soft: at 16-17 cm across the board is wider than every aperture and at
    2.2 cm too thin to pinch from above, so push it over the stand's edge until it overhangs by
    4.5 cm and pinch the overhang from the side (``push_to_edge_side_grasp``, the recipe of
    :class:`~miga_envs.tasks.flat.FlatCase`); the soft fingers, which curl away from the case's
    1.5 cm edge, hold the 2.0-2.4 cm one. Not supported: dexterous: the Shadow hand's hook (its
    way with the case) does not carry the heavier, thicker board (0/5; the Inspire hand's side
    pinch: 5/5).
    """

    name = "FlatBoard"
    gripper_types = ("parallel_jaw", "three_finger", "soft", "suction")
    instruction_templates = (
        "pick up the cutting board lying on the stand",
        "lift the chopping board off the stand",
    )
    gripper_instructions = {
        "suction": "seal on the board's top face and lift it straight up off the stand",
        **dict.fromkeys(
            ("parallel_jaw", "three_finger", "soft"),
            "push the board over the stand's edge, then pinch the overhang from the side and lift it",
        ),
    }
    target = "case"
    CASE_HALF = (0.115, 0.082, 0.011)
    CASE_MASS = (0.25, 0.40)
    CASE_RGBA = (0.78, 0.6, 0.38, 1.0)
    CASE_FRICTION = (0.9, 0.005, 0.0001)
    variants = {
        "novel": {
            "CASE_HALF": (0.105, 0.080, 0.0125),
            "CASE_MASS": (0.30, 0.45),
            "CASE_RGBA": (0.92, 0.92, 0.9, 1.0),
            "CASE_FRICTION": (0.75, 0.005, 0.0001),
        }
    }
    variant_descriptions = {
        "train": "a bamboo cutting board: 22-24 x 15.9-16.9 x 2.0-2.4 cm, 0.25-0.40 kg, friction 0.9",
        "novel": "a white plastic chopping board: 20-22 x 15.5-16.5 x 2.3-2.7 cm, 0.30-0.45 kg, friction 0.75",
    }


# --- FlatBottle -------------------------------------------------------------------------------------
@register_task
class FlatBottle(LiftHoldTask):
    """Lift a tall bottle standing on the table and keep it upright.

    **Scene.** A bottle (a tall cylinder, cap up) stands on the table near the workspace
    centre.

    **Randomization.** Radius 3.1-3.4 cm, half height 9-10.5 cm (18-21 cm tall), mass
    0.25-0.45 kg, position +-4 cm (x, y) around (0.5, 0).

    **Success rule.** The bottle's centre rises ``success_height`` = 0.10 m above its rest
    height while a gripper geom touches it, for ``hold_steps`` = 10 consecutive control steps;
    constraint ``stays_upright``: its axis never tilts more than 20 deg (it would spill).
    ``info``: ``is_success``, ``lift``, ``lifted``, ``held``, ``held_steps``, ``constraint_ok``,
    ``stays_upright``.

    **Gripper strategies.** suction: seal on the flat cap (``suction_cap``): the cup holds it
    on its axis, so it hangs plumb; parallel jaw, three finger, soft: close across the body from
    above, as deep below the cap as the housing allows (``pinch_upper_body``, the gripper's
    ``body_gap``): a pinch at the cap's rim lets a 0.25-0.45 kg bottle pivot about the grip
    and tip past 20 deg. Not supported: dexterous: the Shadow hand lifts it but tips or drops it
    (at most 1/3 over 9 grasp offsets tried; the Inspire hand: 5/5).
    """

    name = "FlatBottle"
    category = "flat"
    gripper_types = ("parallel_jaw", "three_finger", "soft", "suction")
    instruction_templates = (
        "pick up the bottle and keep it upright",
        "lift the standing bottle without tipping it",
    )
    gripper_instructions = {
        **dict.fromkeys(
            ("parallel_jaw", "three_finger", "soft"),
            "close across the bottle's body from above, as far down as the fingers reach, and lift it upright",
        ),
        "suction": "seal on the bottle's cap and lift it upright",
    }
    success_height = 0.10
    hold_steps = 10
    max_episode_steps = 180
    target = "bottle"
    # bench_expert_success.py --tasks FlatBottle --episodes 20 (franka_panda) / 5 (the others)
    unsupported_cells = refuse_cells(
        ("so101_jaw", "koch_jaw"),
        FULL_SIZE_ARMS,
        "the bottle slips out of the one-fixed-jaw pinch in the lift (franka_panda 0/20, other arms 1-4/5)",
    )
    RADIUS = (0.031, 0.034)
    HALF_HEIGHT = (0.090, 0.105)
    MASS = (0.25, 0.45)
    RGBA = (0.2, 0.6, 0.35, 1.0)
    FRICTION = (1.0, 0.005, 0.0001)
    variants = {
        "novel": {
            "RADIUS": (0.029, 0.032),
            "HALF_HEIGHT": (0.100, 0.112),
            "MASS": (0.30, 0.50),
            "RGBA": (0.6, 0.8, 0.95, 1.0),
            "FRICTION": (0.8, 0.005, 0.0001),
        }
    }
    variant_descriptions = {
        "train": "a green bottle: 6.2-6.8 cm across, 18-21 cm tall, 0.25-0.45 kg, friction 1.0",
        "novel": "a light-blue water bottle: 5.8-6.4 cm across, 20-22.4 cm tall, 0.30-0.50 kg, friction 0.8",
    }

    def build(self, spec: mujoco.MjSpec, layout: SceneLayout) -> None:
        self.center = layout.workspace_center
        self.table_z = layout.table_top_z
        self.radius, self.half_height = self.RADIUS[1], self.HALF_HEIGHT[1]
        add_free_geom(
            self,
            spec,
            "bottle",
            mujoco.mjtGeom.mjGEOM_CYLINDER,
            (self.radius, self.half_height, 0),
            0.3,
            self.center + np.array([0, 0, self.half_height]),
            rgba=self.RGBA,
            friction=self.FRICTION,
            solref=SOFT_SOLREF,
        )

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        r = float(rng.uniform(*self.RADIUS))
        hh = float(rng.uniform(*self.HALF_HEIGHT))
        mass = float(rng.uniform(*self.MASS))
        xy = self.center[:2] + rng.uniform(-0.04, 0.04, 2)
        bottle = self.objects["bottle"]
        set_cylinder(model, bottle, r, hh, mass)
        self.commit_model_edits(model)
        self.radius, self.half_height = r, hh
        bottle.set_pose(data, (*xy, self.table_z + hh + 0.0005))

    def constraint_parts(self, model: mujoco.MjModel, data: mujoco.MjData) -> dict[str, bool]:
        return {"stays_upright": tilt_deg(self.objects["bottle"].quat(data)) <= 20.0}

    def environment_state(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        """Bottle pose (7), radius, half height."""
        o = self.objects["bottle"]
        return np.concatenate([o.pos(data), o.quat(data), [self.radius, self.half_height]]).astype(np.float32)


# --- FlatSoap ---------------------------------------------------------------------------------------
@register_task
class FlatSoap(_TableBoxTask):
    """Lift a wet bar of soap from the table.

    **Scene.** A bar of soap (a rounded box in the real world, a box here) lies flat on the table
    near the workspace centre; its wet surface is slippery (friction 0.3).

    **Randomization.** Half sizes (4.6 +- 0.3, 3.0 +- 0.2, 1.5 +- 0.15) cm, mass 0.09-0.15 kg,
    yaw +-90 deg, position +-4 cm (x, y) around (0.5, 0).

    **Success rule.** The soap's centre rises ``success_height`` = 0.12 m above its rest height
    while a gripper geom touches it, for ``hold_steps`` = 10 consecutive control steps;
    constraint ``stays_flat``: it never tilts more than 35 deg (squeezed off-centre, a slippery
    bar squirts out sideways). ``info``: ``is_success``, ``lift``, ``lifted``, ``held``,
    ``held_steps``, ``constraint_ok``, ``stays_flat``.

    **Gripper strategies.** suction: seal on the smooth top face (``suction_face``): friction
    does not matter to a vacuum; parallel jaw: a firm pinch across the bar's width at mid height
    (``pinch_width``): the stiff jaws squeeze hard enough that friction 0.3 carries the bar;
    three finger: close the three fingers around it from its top face (``envelop``): the
    curling fingertips reach under its edges and carry it even where it slides.
    """

    name = "FlatSoap"
    gripper_types = ("parallel_jaw", "three_finger", "suction")
    instruction_templates = (
        "pick up the bar of soap",
        "lift the soap off the table",
    )
    gripper_instructions = {
        "parallel_jaw": "pinch the soap firmly across its width at mid height and lift it",
        "three_finger": "close the fingers around the soap from its top face and lift it",
        "suction": "seal on the soap's smooth top face and lift it",
    }
    target = "soap"
    # bench_expert_success.py --tasks FlatSoap --episodes 20 (franka_panda) / 5 (the others)
    unsupported_cells = refuse_cells(
        ("so101_jaw", "koch_jaw"),
        FULL_SIZE_ARMS,
        "the wet soap slips out of the one-fixed-jaw pinch in the lift (franka_panda 11/20, other arms 1-4/5)",
    )
    HALF = (0.046, 0.030, 0.015)
    HALF_JITTER = (0.003, 0.002, 0.0015)
    MASS = (0.09, 0.15)
    RGBA = (0.92, 0.75, 0.8, 1.0)
    FRICTION = (0.3, 0.005, 0.0001)
    variants = {
        "novel": {
            "HALF": (0.042, 0.027, 0.017),
            "MASS": (0.10, 0.16),
            "RGBA": (0.55, 0.85, 0.6, 1.0),
            "FRICTION": (0.25, 0.005, 0.0001),
        }
    }
    variant_descriptions = {
        "train": "a pink bar of soap: 8.6-9.8 x 5.6-6.4 x 2.7-3.3 cm, 0.09-0.15 kg, friction 0.3",
        "novel": "a green glycerine soap: 7.8-9.0 x 5.0-5.8 x 3.1-3.7 cm, 0.10-0.16 kg, friction 0.25",
    }

    def constraint_parts(self, model: mujoco.MjModel, data: mujoco.MjData) -> dict[str, bool]:
        return {"stays_flat": tilt_deg(self.objects["soap"].quat(data)) <= 35.0}
