"""The contact sheet's and strategy strips' text: whole, not covered by the pictures."""

from __future__ import annotations

import numpy as np
from PIL import Image, ImageDraw

from miga_envs.gallery import GAP, _font, contact_sheet

SIZE = 32
NAME_FILL = (240, 240, 240)


def test_long_gripper_names_are_not_covered_by_the_first_picture():
    grippers = ["so101_soft_fingers", "so101_suction_cup", "franka_hand"]
    platforms = ["franka_panda", "so101"]
    # white pictures: a name drawn under one would vanish; None: a combination without a model
    white = np.full((SIZE, 2 * SIZE, 3), 255, dtype=np.uint8)
    cells = {(p, g): white for p in platforms for g in grippers}
    cells[("so101", "franka_hand")] = None
    sheet = np.asarray(contact_sheet(cells, platforms, grippers, SIZE))
    first_x = sheet.shape[1] - len(platforms) * (2 * SIZE + GAP)  # where the pictures start
    probe = ImageDraw.Draw(Image.new("RGB", (1, 1)))
    for name in grippers:
        width = probe.textlength(name, font=_font(14))
        assert width + 4 <= first_x, (name, width, first_x)  # the label column holds the whole name
    # the name pixels all lie left of the pictures, and the row's labels are all drawn
    names = np.all(sheet == NAME_FILL, axis=-1)
    assert names[:, :first_x].any() and not names[22:, first_x:].any()
    # the combination without a model says so, inside its cell
    assert np.any(np.all(sheet == (200, 120, 120), axis=-1)[:, first_x:])


def test_strip_labels_are_cut_to_the_tile_in_their_own_font():
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "bench"))
    from make_strategy_strips import TILE_W, _fit
    from make_strategy_strips import _font as strip_font

    d = ImageDraw.Draw(Image.new("RGB", (TILE_W, 20)))
    font = strip_font(11)
    label = "123: move_cover_aside_and_then_some_more"
    cut = _fit(d, label, TILE_W - 4, font)
    assert cut.endswith("..") and d.textlength(cut, font=font) <= TILE_W - 4
    assert _fit(d, "5: grasp", TILE_W - 4, font) == "5: grasp"
