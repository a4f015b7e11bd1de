"""``miga/StackedPlates-v0``: take the top plate off a stack of plates without dragging the plates
below: the task and its expert strategies.
"""

from __future__ import annotations

import mujoco
import numpy as np

from miga_envs.experts.base import Expert, register_strategy
from miga_envs.experts.primitives import push_to_edge_side_grasp_phases, suction_plate_phases
from miga_envs.gripper_types import ALL_TYPES, FINGERED_TYPES
from miga_envs.registration import register_task
from miga_envs.tasks.base import SceneLayout, refuse_cells
from miga_envs.tasks.helpers import SOFT_SOLREF, add_free_geom, set_cylinder
from miga_envs.tasks.stacked.shared import StackOnStand


@register_task
class StackedPlates(StackOnStand):
    """Take the top plate off a stack of plates without dragging the plates below.

    **Scene.** A stand (a static block, 10 cm high, 24 x 12 cm top) at (0.46, 0); on it two
    plates (radius 11 cm, 1.6 cm thick, 0.45 kg) and the target, a thick melamine plate, flush
    on top: no edge of it sticks out to take hold of, and it is far wider than any opening.

    **Randomization.** Lower plates' offsets +-4 mm; target radius 10.2-10.8 cm, thickness
    2.0-2.4 cm, mass 0.15-0.3 kg, offset +-1 cm (x) and 0-1.5 cm (y) towards a random side.

    **Success rule.** The top plate rises ``success_height`` = 0.10 m above its rest height while
    a gripper geom touches it, for ``hold_steps`` = 10 consecutive steps; constraint
    ``rest_stays_put``: the two lower plates never move more than 1.5 cm nor tilt more than
    10 deg (a push that drags the stack fails). ``info``: ``is_success``, ``lift``, ``lifted``,
    ``held``, ``held_steps``, ``constraint_ok``, ``rest_stays_put``.

    **Gripper strategies.** suction: seal at the plate's centre and lift slowly
    (``suction_top``); parallel jaw, three finger, soft, dexterous: slide the plate along the
    stack until it overhangs the plates below by 4.5 cm, then pinch the overhang from the side,
    closing axis vertical (``slide_to_edge_side_grasp``).
    """

    name = "StackedPlates"
    category = "stacked"
    gripper_types = ALL_TYPES
    instruction_templates = (
        "take the top plate off the stack",
        "lift the uppermost plate from the pile, leaving the others",
    )
    gripper_instructions = {
        "suction": "seal on the top plate's centre and lift it",
        **dict.fromkeys(
            FINGERED_TYPES,
            "slide the top plate over the stack's edge, then pinch the overhang from the side and lift it",
        ),
    }
    target = "plate"
    # measured with bench/bench_expert_success.py (20 episodes on franka_panda, 5 on the others);
    # the Inspire hand keeps the dexterous type here
    unsupported_cells = refuse_cells(
        ("shadow_hand",),
        ("*",),
        "its curling fingers push the plate back onto the stack; the hook's fingertips hit the plates below (0/20 on every arm, hook 0/10)",
    )
    LOWER_RADIUS = 0.11
    LOWER_HALF_THICK = 0.008
    #: object parameters (the ``novel`` variant overrides them): the top plate's radius, half
    #: thickness and mass ranges, colour, friction
    PLATE_RADIUS = (0.102, 0.108)
    PLATE_HALF_THICK = (0.010, 0.012)
    PLATE_MASS = (0.15, 0.3)
    PLATE_RGBA = (0.9, 0.85, 0.7, 1.0)
    PLATE_FRICTION = (0.5, 0.005, 0.0001)
    variants = {
        "novel": {
            "PLATE_RADIUS": (0.096, 0.100),
            "PLATE_HALF_THICK": (0.0115, 0.0135),
            "PLATE_MASS": (0.22, 0.32),
            "PLATE_RGBA": (0.3, 0.5, 0.75, 1.0),
            "PLATE_FRICTION": (0.45, 0.005, 0.0001),
        }
    }
    variant_descriptions = {
        "train": "a cream melamine plate: diameter 20.4-21.6 cm, 2.0-2.4 cm thick, 0.15-0.3 kg, friction 0.5",
        "novel": "a smaller, thicker, heavier blue bowl-plate: diameter 19.2-20 cm, 2.3-2.7 cm thick, "
        "0.22-0.32 kg, friction 0.45",
    }

    def build(self, spec: mujoco.MjSpec, layout: SceneLayout) -> None:
        z = self.add_stand_and_lower(
            spec,
            layout,
            mujoco.mjtGeom.mjGEOM_CYLINDER,
            (self.LOWER_RADIUS, self.LOWER_HALF_THICK, 0.0),
            self.LOWER_HALF_THICK,
            0.45,
            lambda i: (0.92, 0.92, 0.9, 1.0),
        )
        r, h = float(np.mean(self.PLATE_RADIUS)), float(np.mean(self.PLATE_HALF_THICK))
        add_free_geom(
            self,
            spec,
            "plate",
            mujoco.mjtGeom.mjGEOM_CYLINDER,
            (r, h, 0.0),
            0.2,
            (*self.STAND_CENTER, z + h),
            rgba=self.PLATE_RGBA,
            friction=self.PLATE_FRICTION,
            solref=SOFT_SOLREF,
        )
        self.half_size = np.array([r, r, h])
        self.edge_side = 1.0
        self.support_edge = (
            self.STAND_CENTER[1] - self.LOWER_RADIUS,
            self.STAND_CENTER[1] + self.LOWER_RADIUS,
        )

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData, rng: np.random.Generator) -> None:
        z = self.stand_top_z
        edges = []
        for i in range(2):
            off = rng.uniform(-0.004, 0.004, 2)
            c = np.array(self.STAND_CENTER) + off
            self.objects[f"lower{i}"].set_pose(data, (*c, z + self.LOWER_HALF_THICK + 0.0005))
            edges.append((c[1] - self.LOWER_RADIUS, c[1] + self.LOWER_RADIUS))
            z += 2 * self.LOWER_HALF_THICK + 0.0005
        self.support_edge = (min(e[0] for e in edges), max(e[1] for e in edges))
        self.support_top_z = z
        r = float(rng.uniform(*self.PLATE_RADIUS))
        h = float(rng.uniform(*self.PLATE_HALF_THICK))
        plate = self.objects["plate"]
        set_cylinder(model, plate, r, h, float(rng.uniform(*self.PLATE_MASS)))
        self.half_size = np.array([r, r, h])
        self.edge_side = side = 1.0 if rng.uniform() < 0.5 else -1.0
        p = (
            self.STAND_CENTER[0] + float(rng.uniform(-0.01, 0.01)),
            self.STAND_CENTER[1] + side * float(rng.uniform(0.0, 0.015)),
            z + h + 0.0005,
        )
        plate.set_pose(data, p)
        self.commit_model_edits(model)

    def environment_state(self, model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
        """Pose (7) of the two lower plates and of the top plate, then its radius and half thickness."""
        return np.concatenate([super().environment_state(model, data), self.half_size[1:]]).astype(np.float32)


@register_strategy("StackedPlates", "suction_top", ("suction",), "seal on the top plate's centre and lift it")
def plates_suction(ex: Expert):
    return suction_plate_phases(ex, "plate", ex.task.support_top_z)


@register_strategy(
    "StackedPlates",
    "slide_to_edge_side_grasp",
    FINGERED_TYPES,
    "slide the top plate over the stack's edge, then pinch the overhang from the side",
)
def plates_slide_side(ex: Expert):
    return push_to_edge_side_grasp_phases(
        ex, "plate", ex.task.support_top_z, lift=0.18, push_label="slide_to_edge", noun="plate"
    )
