"""The table in a demonstration's first frame, from pixels only: its region, its colour and the frame of
reference grounding reports positions in.

The table's surface is :func:`robosubtask_vision.table_surface` (the same fill the segmenter's hand features
use); objects standing on it are holes in that region, so the region's convex hull is the table's outline.
Under a spotlight on a bright table the fill can stop where the light falls off steeply (the colour steps
there exceed its tolerance); the outline then also takes the pixels of the table's own hue and saturation
joined to the fill (:data:`REACH_HUE`), a grounding-only widening: the segmenter's features keep the fill.
It is taken only where the fill stopped short of much of the table (:data:`REACH_GAIN`): an ordinary fill ends
a few rows short of the far edge, and widening it there would make a hand at that edge a thing on the table.
Positions are given in the outline's bounding box (0-1 across and down): a frame the video itself defines, not
the simulator's camera.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from robosubtask_vision import table_surface

__all__ = ["Table", "find_table"]

#: The outline's widening: pixels within REACH_HUE (OpenCV hue units) of the table's hue, with at least
#: REACH_SAT of its saturation and at least REACH_VALUE of its value, joined to the fill. Only for a
#: table this saturated (REACH_MIN_SAT, 0-255): a grey table's hue says nothing, and its walls are grey too.
REACH_HUE = 6.0
REACH_SAT = 0.7
REACH_VALUE = 0.5
REACH_MIN_SAT = 40.0
#: The widening is taken only when its hull is at least this many times the fill's (a fill stopped by a light's
#: falloff: 2.0 on a bright green heldout table, 1.44 on a lamp-lit beige one whose dim left third holds a bottle;
#: an ordinary fill's widening stops at the far edge: at most 1.17 over the 144 videos of ``bench-grounding``'s
#: sets and 10 benchmark demonstrations, ``/work/data/ground5/gain.txt``).
REACH_GAIN = 1.3


@dataclass(frozen=True)
class Table:
    """The table's ``outline`` mask (its region's convex hull, objects included), its median colour in HSV
    (``hsv``: OpenCV ranges) and the outline's bounding box ``box`` (x0, y0, x1, y1) in pixels."""

    outline: NDArray[np.bool_]
    surface: NDArray[np.bool_]
    hsv: tuple[float, float, float]
    box: tuple[float, float, float, float]
    found: bool

    def table_xy(self, xy: tuple[float, float]) -> tuple[float, float] | None:
        """A pixel position in the table's box (0-1 across and down), ``None`` if no table was found."""
        if not self.found:
            return None
        x0, y0, x1, y1 = self.box
        return (float((xy[0] - x0) / max(x1 - x0, 1.0)), float((xy[1] - y0) / max(y1 - y0, 1.0)))


def find_table(frame: NDArray[np.uint8]) -> Table:
    """The table of one (H, W, 3) uint8 RGB frame (the whole image, ``found`` False, if none is seen)."""
    h, w = frame.shape[:2]
    hsv = cv2.cvtColor(frame, cv2.COLOR_RGB2HSV)
    surface = table_surface(frame)
    if surface is not None:
        colour = np.median(hsv[surface].astype(np.float32), axis=0)
        hull = _hull(surface)
        wide = _hull(_reach(hsv, surface, colour))
        if cv2.contourArea(wide) >= REACH_GAIN * cv2.contourArea(hull):
            hull = wide
        outline = np.zeros((h, w), np.uint8)
        cv2.fillConvexPoly(outline, hull, 1)
        ys, xs = np.nonzero(outline)
        box = (float(xs.min()), float(ys.min()), float(xs.max() + 1), float(ys.max() + 1))
        return Table(outline.astype(bool), surface, tuple(float(v) for v in colour), box, True)  # type: ignore[arg-type]
    colour = np.median(hsv.reshape(-1, 3).astype(np.float32), axis=0)
    whole = np.ones((h, w), bool)
    return Table(whole, whole, tuple(float(v) for v in colour), (0.0, 0.0, float(w), float(h)), False)  # type: ignore[arg-type]


def _hull(region: NDArray[np.bool_]) -> NDArray[np.int32]:
    return cv2.convexHull(np.column_stack(np.nonzero(region)[::-1]).astype(np.int32))


def _reach(
    hsv: NDArray[np.uint8], surface: NDArray[np.bool_], colour: NDArray[np.float32]
) -> NDArray[np.bool_]:
    """The fill and the pixels of the table's colour joined to it (see :data:`REACH_HUE`)."""
    hue, sat, val = (hsv[..., i].astype(np.float32) for i in range(3))
    if colour[1] < REACH_MIN_SAT:
        return surface
    off = np.abs(hue - colour[0])
    same = (
        (np.minimum(off, 180.0 - off) <= REACH_HUE)
        & (sat >= REACH_SAT * colour[1])
        & (val >= REACH_VALUE * colour[2])
    )
    n, lab = cv2.connectedComponents((same | surface).astype(np.uint8), connectivity=4)
    joined = np.unique(lab[surface])
    return np.isin(lab, joined[joined > 0])
