"""``miga/FlatSoap-v0``: lift a wet bar of soap from the table: the task and its expert strategies."""

from __future__ import annotations

import mujoco

from miga_envs.experts.base import Expert, register_strategy
from miga_envs.experts.primitives import suction_plate_phases
from miga_envs.registration import register_task
from miga_envs.tasks.base import FULL_SIZE_ARMS, refuse_cells
from miga_envs.tasks.flat.shared import _box_pick, _TableBoxTask
from miga_envs.tasks.helpers import tilt_deg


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


@register_strategy("FlatSoap", "suction_face", ("suction",), "seal the cup on the soap's smooth top face")
def flatsoap_suction(ex: Expert):
    return suction_plate_phases(ex, "soap", ex.task.table_z, lift=0.16)


@register_strategy(
    "FlatSoap", "pinch_width", ("parallel_jaw",), "pinch the soap firmly across its width at mid height"
)
def flatsoap_pinch(ex: Expert):
    return _box_pick(ex, "soap")


@register_strategy(
    "FlatSoap", "envelop", ("three_finger",), "close the three fingers around the soap from its top face"
)
def flatsoap_envelop(ex: Expert):
    return _box_pick(ex, "soap", above_center=float(ex.task.half_size[2]) + 0.004)
