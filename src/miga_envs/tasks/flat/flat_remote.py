"""``miga/FlatRemote-v0``: lift a TV remote lying flat on the table: the task and its expert strategies."""

from __future__ import annotations

import math

import mujoco
import numpy as np

from miga_envs.experts.base import Expert, register_strategy
from miga_envs.experts.primitives import suction_plate_phases
from miga_envs.registration import register_task
from miga_envs.tasks.base import refuse_cells
from miga_envs.tasks.flat.shared import _box_pick, _TableBoxTask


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


@register_strategy(
    "FlatRemote",
    "pinch_width",
    ("parallel_jaw", "soft"),
    "close across the remote's width at its middle (it is longer than any aperture)",
)
def flatremote_pinch(ex: Expert):
    return _box_pick(ex, "remote")


@register_strategy(
    "FlatRemote",
    "envelop_width",
    ("three_finger",),
    "close the three fingers across the remote's width from its top face: their tips curl in under the edges",
)
def flatremote_envelop(ex: Expert):
    # the Robotiq 3F's fingertips swing inward and down as they close: from the remote's centre
    # height they pass under the 2.2 cm body, from its top face they close on its long edges
    return _box_pick(ex, "remote", above_center=float(ex.task.half_size[2]) + 0.004)


@register_strategy(
    "FlatRemote", "suction_face", ("suction",), "seal the cup on the middle of the remote's top face"
)
def flatremote_suction(ex: Expert):
    return suction_plate_phases(ex, "remote", ex.task.table_z, lift=0.16)
