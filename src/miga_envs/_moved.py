"""The import paths of the simulator's old layout (one file per category, strategies apart from
their tasks), kept for one release.

``from miga_envs.tasks.flat import FlatCase``, ``import miga_envs.experts.flat_household`` and the
like still work and give the very objects of the one-module-per-task layout (classes compare
equal across the paths), with a :class:`DeprecationWarning` naming the new module.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.util
import sys
import types
import warnings

from miga_taxonomy import TASK_CATEGORIES

#: old module -> {new module: the names (space-separated) that the old module defined}
MOVED: dict[str, dict[str, str]] = {
    "miga_envs.experts.constrained": {
        "miga_envs.tasks.constrained.low_shelf": "SHELF_EXTRACTION _shelf_side_plan lowshelf_fingers lowshelf_naive lowshelf_suction",
        "miga_envs.tasks.constrained.narrow_bin": "BIN_LIFT_SPEED narrowbin_fingers narrowbin_naive narrowbin_suction",
        "miga_envs.tasks.constrained.shared": "FINGERS_2 SIDE_SUCTION_PRESS SOFT_TIP_PRESS _box_half _pick_box_in_open _z",
        "miga_envs.tasks.constrained.wall_slot": "SAFE_HEIGHT wallslot_naive wallslot_slide wallslot_suction",
    },
    "miga_envs.experts.constrained_holders": {
        "miga_envs.tasks.constrained.ball_channel": "ROLLING_BALL_SHIFT _channel_ball_grasp channel_envelop channel_hand channel_naive channel_pinch",
        "miga_envs.tasks.constrained.board_stand": "EDGE_PINCH_DEPTH board_naive_pinch board_naive_suction board_pinch board_suction",
        "miga_envs.tasks.constrained.bottle_rack": "BOTTLE_LIFT_SPEED UNDERCURL_SHIFT _bottle_grasp rack_hand rack_naive rack_pinch rack_suction",
        "miga_envs.tasks.constrained.cup_holder": "_above_rim_z _reachable_down cupholder_naive cupholder_pinch cupholder_suction",
        "miga_envs.tasks.constrained.egg_cup": "_ball_grasp eggcup_envelop eggcup_hand eggcup_naive eggcup_pinch",
        "miga_envs.tasks.constrained.foam_insert": "_foam_box_pick foam_naive foam_pinch foam_suction",
        "miga_envs.tasks.constrained.shared": "FINGERS MIN_PAD_DEPTH RIM_CLEARANCE SIDE_SUCTION_PRESS UP",
    },
    "miga_envs.experts.flat": {
        "miga_envs.tasks.flat.flat_ball": "_ball_pick flatball_envelop flatball_pinch flatball_power",
        "miga_envs.tasks.flat.flat_can": "_can_axis_yaw _can_pick flatcan_pinch flatcan_power flatcan_suction",
        "miga_envs.tasks.flat.flat_case": "HOOK_INSET HOOK_LIFT HOOK_OVERHANG HOOK_RISE flatcase_pinch_top flatcase_push_hand flatcase_push_hook flatcase_push_side flatcase_suction push_to_edge_hook_phases",
        "miga_envs.tasks.minimal": "_minimal_half minimal_pinch minimal_suction",
    },
    "miga_envs.experts.flat_household": {
        "miga_envs.tasks.flat.flat_board": "flatboard_push_side flatboard_suction",
        "miga_envs.tasks.flat.flat_bottle": "_bottle_pick flatbottle_pinch flatbottle_suction",
        "miga_envs.tasks.flat.flat_remote": "flatremote_envelop flatremote_pinch flatremote_suction",
        "miga_envs.tasks.flat.flat_soap": "flatsoap_envelop flatsoap_pinch flatsoap_suction",
        "miga_envs.tasks.flat.flat_sponge": "flatsponge_envelop flatsponge_pinch flatsponge_power",
        "miga_envs.tasks.flat.flat_tin": "_tin_pick flattin_envelop flattin_suction",
        "miga_envs.tasks.flat.shared": "_box_pick",
    },
    "miga_envs.experts.semantic": {
        "miga_envs.tasks.semantic.fragile_box": "_fragile_plan fragile_gentle fragile_hand fragile_naive fragile_soft",
        "miga_envs.tasks.semantic.shared": "CONTACT_FORCE ForceLimitedClose GENTLE_LIFT_SPEED HAND_GENTLE_FORCE HandGentleClose RampGrip _naive_top _z gentle_lift_phases",
        "miga_envs.tasks.semantic.tool_handle": "_handle_frame tool_naive tool_pinch tool_suction",
        "miga_envs.tasks.semantic.upright_cup": "_cup_phases _cup_plan cup_naive cup_pinch cup_side_pinch cup_wrap",
    },
    "miga_envs.experts.semantic_household": {
        "miga_envs.tasks.semantic.hot_pan": "HOOK_HALF_SPAN _pan_frame pan_naive pan_pinch pan_suction pan_wrap",
        "miga_envs.tasks.semantic.kitchen_knife": "KNIFE_BLADE_MARGIN KNIFE_LIFT_SPEED _knife_frame knife_naive knife_pinch knife_suction",
        "miga_envs.tasks.semantic.loose_lid_jar": "jar_naive jar_side_pinch jar_side_seal jar_straddle",
        "miga_envs.tasks.semantic.paint_bucket": "_bar_plan bucket_hook bucket_naive bucket_pinch",
        "miga_envs.tasks.semantic.ripe_fruit": "_fruit_plan fruit_gentle fruit_hand fruit_naive fruit_soft",
        "miga_envs.tasks.semantic.shared": "SIDE_SEAL_PRESS SIDE_SEAL_STANDOFF _approach_descend _lift_hold _toward_centre_line side_seal_phases",
        "miga_envs.tasks.semantic.wet_paint_box": "_paint_box_axes _paint_face_towards paint_naive paint_pinch paint_side_pinch paint_side_seal",
    },
    "miga_envs.experts.stacked": {
        "miga_envs.tasks.stacked.covered_box": "_box_pick_later covered_side_pinch covered_suction",
        "miga_envs.tasks.stacked.shared": "_box_top_pick",
        "miga_envs.tasks.stacked.stack_top": "stacktop_pinch stacktop_suction",
        "miga_envs.tasks.stacked.stacked_books": "books_slide_side books_suction",
    },
    "miga_envs.experts.stacked_household": {
        "miga_envs.tasks.stacked.ball_on_glass": "_ball_pick ball_cup_envelop ball_cup_hand ball_cup_pinch ball_cup_suction crown_press",
        "miga_envs.tasks.stacked.pizza_box_on_box": "pizza_side_pinch pizza_suction",
        "miga_envs.tasks.stacked.pot_lid": "_knob_center _lid_top_z lid_hand_knob lid_pinch_knob lid_seal_beside",
        "miga_envs.tasks.stacked.rod_across_blocks": "_rod_pick rod_pinch rod_power rod_wrap",
        "miga_envs.tasks.stacked.stacked_cans": "_can_half cans_pinch cans_suction cans_wrap",
        "miga_envs.tasks.stacked.stacked_plates": "plates_slide_side plates_suction",
    },
    "miga_envs.tasks.constrained": {
        "miga_envs.tasks.constrained.low_shelf": "LowShelf",
        "miga_envs.tasks.constrained.narrow_bin": "NarrowBin",
        "miga_envs.tasks.constrained.wall_slot": "WallSlot",
    },
    "miga_envs.tasks.constrained_holders": {
        "miga_envs.tasks.constrained.ball_channel": "BallChannel",
        "miga_envs.tasks.constrained.board_stand": "BoardStand",
        "miga_envs.tasks.constrained.bottle_rack": "BottleRack",
        "miga_envs.tasks.constrained.cup_holder": "CupHolder",
        "miga_envs.tasks.constrained.egg_cup": "EggCup",
        "miga_envs.tasks.constrained.foam_insert": "FoamInsert",
        "miga_envs.tasks.constrained.shared": "HOLDER_RGBA",
    },
    "miga_envs.tasks.flat": {
        "miga_envs.collision": "POROUS_CONAFFINITY POROUS_CONTYPE",
        "miga_envs.tasks.flat.flat_ball": "FlatBall",
        "miga_envs.tasks.flat.flat_can": "FlatCan",
        "miga_envs.tasks.flat.flat_case": "FlatCase",
        "miga_envs.tasks.helpers": "SOFT_SOLREF",
    },
    "miga_envs.tasks.flat_household": {
        "miga_envs.tasks.flat.flat_board": "FlatBoard",
        "miga_envs.tasks.flat.flat_bottle": "FlatBottle",
        "miga_envs.tasks.flat.flat_remote": "FlatRemote",
        "miga_envs.tasks.flat.flat_soap": "FlatSoap",
        "miga_envs.tasks.flat.flat_sponge": "FlatSponge",
        "miga_envs.tasks.flat.flat_tin": "FlatTin",
        "miga_envs.tasks.flat.shared": "_TableBoxTask",
    },
    "miga_envs.tasks.semantic": {
        "miga_envs.tasks.semantic.fragile_box": "FragileBox",
        "miga_envs.tasks.semantic.shared": "BOX CYLINDER",
        "miga_envs.tasks.semantic.tool_handle": "ToolHandle",
        "miga_envs.tasks.semantic.upright_cup": "UprightCup",
    },
    "miga_envs.tasks.semantic_household": {
        "miga_envs.tasks.semantic.hot_pan": "HotPan",
        "miga_envs.tasks.semantic.kitchen_knife": "KitchenKnife",
        "miga_envs.tasks.semantic.loose_lid_jar": "LooseLidJar",
        "miga_envs.tasks.semantic.paint_bucket": "PaintBucket",
        "miga_envs.tasks.semantic.ripe_fruit": "RipeFruit",
        "miga_envs.tasks.semantic.shared": "BOX CYLINDER PINCHED_SOLREF SPHERE",
        "miga_envs.tasks.semantic.wet_paint_box": "WetPaintBox",
    },
    "miga_envs.tasks.stacked": {
        "miga_envs.tasks.stacked.covered_box": "CoveredBox",
        "miga_envs.tasks.stacked.shared": "STAY_DIST STAY_TILT _StaysPut",
        "miga_envs.tasks.stacked.stack_top": "StackTop",
        "miga_envs.tasks.stacked.stacked_books": "StackedBooks",
    },
    "miga_envs.tasks.stacked_household": {
        "miga_envs.tasks.stacked.ball_on_glass": "BallOnGlass GLASS_SEGMENTS",
        "miga_envs.tasks.stacked.pizza_box_on_box": "PizzaBoxOnBox",
        "miga_envs.tasks.stacked.pot_lid": "PotLid",
        "miga_envs.tasks.stacked.rod_across_blocks": "RodAcrossBlocks",
        "miga_envs.tasks.stacked.stacked_cans": "StackedCans",
        "miga_envs.tasks.stacked.stacked_plates": "StackedPlates",
    },
}


def _new_home(old_module: str, name: str) -> str | None:
    for new_module, names in MOVED.get(old_module, {}).items():
        if name in names.split():
            return new_module
    return None


def moved_attribute(old_module: str, name: str):
    """``getattr(old_module, name)`` of the old layout: the object from its new module, with a
    :class:`DeprecationWarning`; an :class:`AttributeError` for a name the old module never had."""
    new_module = _new_home(old_module, name)
    if new_module is None:
        raise AttributeError(f"module {old_module!r} has no attribute {name!r}")
    warnings.warn(
        f"{old_module}.{name} has moved to {new_module}.{name} (the old path goes in the next release)",
        DeprecationWarning,
        stacklevel=3,
    )
    return getattr(importlib.import_module(new_module), name)


class _OldModules(importlib.abc.MetaPathFinder, importlib.abc.Loader):
    """Makes the removed modules (``miga_envs.tasks.flat_household``, ``miga_envs.experts.flat``,
    ...) importable as thin modules whose attributes resolve through :func:`moved_attribute`."""

    def find_spec(self, fullname, path=None, target=None):
        if fullname not in MOVED or fullname.count(".") != 2:
            return None
        if fullname.startswith("miga_envs.tasks.") and fullname.rsplit(".", 1)[1] in TASK_CATEGORIES:
            return None  # the category packages exist: their own __getattr__ forwards
        return importlib.util.spec_from_loader(fullname, self, is_package=False)

    def create_module(self, spec):
        module = types.ModuleType(
            spec.name, f"Deprecated: moved to the one-module-per-task layout ({__name__})."
        )
        module.__getattr__ = lambda name: moved_attribute(spec.name, name)
        return module

    def exec_module(self, module) -> None:
        # the tasks register on import of miga_envs.tasks, as the old modules did on theirs
        importlib.import_module("miga_envs.tasks")


def install() -> None:
    """Put the finder of the old modules on ``sys.meta_path`` (once)."""
    if not any(isinstance(finder, _OldModules) for finder in sys.meta_path):
        sys.meta_path.append(_OldModules())
