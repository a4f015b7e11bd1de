"""``miga/FlatBoard-v0``: lift a cutting board off a low stand: the task and its expert strategies."""

from __future__ import annotations

from miga_envs.experts.base import Expert, register_strategy
from miga_envs.experts.primitives import push_to_edge_side_grasp_phases, suction_plate_phases
from miga_envs.registration import register_task
from miga_envs.tasks.flat.flat_case import FlatCase


@register_task
class FlatBoard(FlatCase):
    """Lift a cutting board off a low stand.

    **Scene.** As :class:`~miga_envs.tasks.flat.flat_case.FlatCase`: a static stand 15 cm high with a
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
    :class:`~miga_envs.tasks.flat.flat_case.FlatCase`); the soft fingers, which curl away from the case's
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


@register_strategy(
    "FlatBoard", "suction_top", ("suction",), "seal the cup on the board's top face and lift it"
)
def flatboard_suction(ex: Expert):
    return suction_plate_phases(ex, "case", ex.task.stand_top_z)


@register_strategy(
    "FlatBoard",
    "push_to_edge_side_grasp",
    ("parallel_jaw", "three_finger", "soft"),
    "push the board over the stand's edge, then pinch the overhang from the side (closing axis vertical)",
)
def flatboard_push_side(ex: Expert):
    return push_to_edge_side_grasp_phases(ex, "case", ex.task.stand_top_z, noun="board")
