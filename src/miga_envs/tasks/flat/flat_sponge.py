"""``miga/FlatSponge-v0``: lift a kitchen sponge (a porous foam block) from the table: the task and its
expert strategies.
"""

from __future__ import annotations

import mujoco

from miga_envs.collision import POROUS_CONAFFINITY, POROUS_CONTYPE
from miga_envs.experts.base import Expert, register_strategy
from miga_envs.gripper_types import FINGERED_TYPES
from miga_envs.registration import register_task
from miga_envs.tasks.base import refuse_cells
from miga_envs.tasks.flat.shared import _box_pick, _TableBoxTask
from miga_envs.tasks.helpers import tilt_deg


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
    the porous collision bits (:data:`~miga_envs.collision.POROUS_CONTYPE`) that never meet a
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


@register_strategy(
    "FlatSponge",
    "pinch_width",
    ("parallel_jaw",),
    "close the jaws across the sponge's narrow side at mid height",
)
def flatsponge_pinch(ex: Expert):
    return _box_pick(ex, "sponge")


@register_strategy(
    "FlatSponge",
    "envelop",
    ("three_finger", "soft"),
    "close the fingers around the sponge from just above its middle",
)
def flatsponge_envelop(ex: Expert):
    return _box_pick(ex, "sponge", above_center=0.004)


@register_strategy(
    "FlatSponge", "power_grasp", ("dexterous",), "cup the sponge in the hand: palm on top, fingers around"
)
def flatsponge_power(ex: Expert):
    return _box_pick(ex, "sponge", power=True)
