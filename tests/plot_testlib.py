"""Checks of matplotlib figures a reader would trip over: overlapping or clipped text."""

from __future__ import annotations

import math
from itertools import combinations

import numpy as np


def _drawn(fig) -> list[tuple[object, object]]:
    """``(text artist, renderer)`` of every non-empty text ``fig`` draws.

    The figure is drawn as savefig would (constrained layout included), noting each text as it
    is drawn: an axis keeps tick labels outside its view, which are never drawn, so the figure's
    artists alone would report texts no reader sees.
    """
    from matplotlib.text import Text

    drawn = []
    original = Text.draw

    def draw(self, renderer):
        original(self, renderer)
        if self.get_visible() and self.get_text().strip():
            drawn.append((self, renderer))

    Text.draw = draw
    try:
        fig.canvas.draw()
    finally:
        Text.draw = original
    return drawn


def _texts(fig) -> list[tuple[str, object]]:
    """``(text, axis-aligned window extent)`` of every text ``fig`` draws."""
    out = []
    for t, renderer in _drawn(fig):
        box = t.get_window_extent(renderer)
        if box.width > 0 and box.height > 0:
            out.append((t.get_text(), box))
    return out


def _corners(t, renderer) -> np.ndarray:
    """The four corners (display pixels) of text ``t``'s box, rotated as the text is.

    A rotated rectangle touches every side of its axis-aligned extent, so it shares that
    extent's centre; its own size is the extent of the same text unrotated.
    """
    box = t.get_window_extent(renderer)
    angle = t.get_rotation()
    t.set_rotation(0)
    try:
        flat = t.get_window_extent(renderer)
    finally:
        t.set_rotation(angle)
    w, h = flat.width / 2, flat.height / 2
    c, s = math.cos(math.radians(angle)), math.sin(math.radians(angle))
    local = np.array([[-w, -h], [w, -h], [w, h], [-w, h]])
    return local @ np.array([[c, s], [-s, c]]) + [(box.x0 + box.x1) / 2, (box.y0 + box.y1) / 2]


def _overlap(a: np.ndarray, b: np.ndarray, tolerance: float) -> bool:
    """Whether convex quadrilaterals ``a`` and ``b`` overlap by more than ``tolerance`` pixels
    (separating-axis test over both shapes' edge normals)."""
    for poly in (a, b):
        for k in range(4):
            edge = poly[(k + 1) % 4] - poly[k]
            norm = np.hypot(*edge)
            if norm == 0:
                continue
            axis = np.array([-edge[1], edge[0]]) / norm
            pa, pb = a @ axis, b @ axis
            if min(pa.max(), pb.max()) - max(pa.min(), pb.min()) <= tolerance:
                return False
    return True


def overlapping_texts(fig, tolerance: float = 1.0) -> list[tuple[str, str]]:
    """Pairs of texts of ``fig`` whose (rotated) boxes overlap by more than ``tolerance`` pixels."""
    boxes = []
    for t, renderer in _drawn(fig):
        box = t.get_window_extent(renderer)
        if box.width > 0 and box.height > 0:
            boxes.append((t.get_text(), _corners(t, renderer)))
    return [(a, b) for (a, pa), (b, pb) in combinations(boxes, 2) if _overlap(pa, pb, tolerance)]


def clipped_texts(fig, tolerance: float = 1.0) -> list[str]:
    """Texts of ``fig`` that run out of the figure (cut off in the saved image)."""
    w, h = fig.canvas.get_width_height()
    return [
        t
        for t, b in _texts(fig)
        if b.x0 < -tolerance or b.y0 < -tolerance or b.x1 > w + tolerance or b.y1 > h + tolerance
    ]


def texts(fig) -> list[str]:
    """Every visible text of ``fig``."""
    return [t for t, _ in _texts(fig)]
