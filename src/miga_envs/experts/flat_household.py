"""Experts of the household ``flat`` tasks (:mod:`miga_envs.tasks.flat_household`)."""

from __future__ import annotations

import numpy as np

from miga_envs.experts.base import Expert, register_strategy
from miga_envs.experts.primitives import (
    closing_yaw_for_box,
    down_mat,
    fixed_jaw_shift,
    nearest_equivalent_yaw,
    push_to_edge_side_grasp_phases,
    suction_plate_phases,
    top_pick_phases,
    yaw_near,
    yaw_of_mat,
    yaw_of_quat,
)


def _box_pick(
    ex: Expert, obj: str, above_center: float = 0.0, lift: float = 0.16, power: bool = False
) -> list:
    """Top-down grasp of a box lying on the table, the closing axis across its narrower side.

    Fingers (``power=False``): the tcp ``above_center`` over the centre, never so low that the
    fingertips reach the table. A hand's power grasp (``power=True``): the fingers (tcp x) curl
    over the far long edge, across the narrow side, whichever axis the thumb opposes along (the
    thumb closes under the palm, the object is caged between fingers, thumb and palm), at the
    gripper's power-grasp offset (:attr:`GripperProfile.power_offset`)."""
    t = ex.task
    p = ex.obj_pos(obj)
    pr = ex.profile
    half = np.asarray(t.half_size, dtype=float)
    yaw, width = closing_yaw_for_box(yaw_of_quat(ex.obj_quat(obj)), half, yaw_of_mat(ex.tcp_mat))
    yaw = yaw_near(ex, yaw, np.pi)
    R = down_mat(yaw)
    if power:
        dx, dz = pr.power_offset
        z = max(p[2] + dz, t.table_z + pr.tip_depth - 0.01)
        g = np.array([p[0], p[1], z]) + dx * R[:, 0]
    else:
        z = max(p[2] + above_center, t.table_z + pr.reach_depth + 0.004)
        # a gripper with one fixed jaw (the SO-101's) lands that jaw's pad beside the object
        g = np.array([p[0], p[1], z]) + fixed_jaw_shift(pr, width / 2) * R[:, 0]
    return top_pick_phases(ex, g, R, lift=lift, approach_height=0.08)


# --- FlatSponge -------------------------------------------------------------------------------------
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


# --- FlatRemote -------------------------------------------------------------------------------------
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


# --- FlatTin ----------------------------------------------------------------------------------------
def _tin_pick(ex: Expert, lid: bool) -> list:
    """Top-down grasp of the tin: a cup on the middle of the lid (``lid``), or fingers spread
    round the rim closing from just above the tin's middle."""
    t = ex.task
    p = ex.obj_pos("tin")
    pr = ex.profile
    R = down_mat(nearest_equivalent_yaw(0.0, yaw_of_mat(ex.tcp_mat), pr.yaw_period))
    if lid:
        z = p[2] + t.half_height + pr.grasp_z_offset
    else:
        z = max(p[2] + 0.004, t.table_z + pr.reach_depth + 0.004)
    return top_pick_phases(ex, np.array([p[0], p[1], z]), R, lift=0.16, approach_height=0.08)


@register_strategy("FlatTin", "suction_lid", ("suction",), "seal the cup on the middle of the tin's lid")
def flattin_suction(ex: Expert):
    return _tin_pick(ex, lid=True)


@register_strategy(
    "FlatTin",
    "envelop_rim",
    ("three_finger", "soft"),
    "spread the fingers around the tin's rim and close from above its middle",
)
def flattin_envelop(ex: Expert):
    return _tin_pick(ex, lid=False)


# --- FlatBoard --------------------------------------------------------------------------------------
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


# --- FlatBottle -------------------------------------------------------------------------------------
def _bottle_pick(ex: Expert, cap: bool) -> list:
    """Top-down grasp of the standing bottle: a cup on the cap (``cap``), or fingers closing
    across the body as deep below the cap as the gripper's housing allows (it stops 1 cm above
    the cap: :attr:`~miga_envs.grippers.base.GraspParams.body_gap`)."""
    t = ex.task
    p = ex.obj_pos("bottle")
    pr = ex.profile
    top = p[2] + t.half_height
    R = down_mat(nearest_equivalent_yaw(0.0, yaw_of_mat(ex.tcp_mat), pr.yaw_period))
    if cap:
        g = np.array([p[0], p[1], top + pr.grasp_z_offset])
    else:
        g = np.array([p[0], p[1], max(top - pr.need("body_gap") + 0.01, p[2])])
        g = g + fixed_jaw_shift(pr, t.radius) * R[:, 0]
    return top_pick_phases(ex, g, R, lift=0.14, approach_height=0.08)


@register_strategy("FlatBottle", "suction_cap", ("suction",), "seal the cup on the bottle's cap")
def flatbottle_suction(ex: Expert):
    return _bottle_pick(ex, cap=True)


@register_strategy(
    "FlatBottle",
    "pinch_upper_body",
    ("parallel_jaw", "three_finger", "soft"),
    "close across the bottle's body from above, as far below the cap as the fingers reach",
)
def flatbottle_pinch(ex: Expert):
    return _bottle_pick(ex, cap=False)


# --- FlatSoap ---------------------------------------------------------------------------------------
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
