"""The table in a demonstration's first frame, from pixels only: its region, its colour and the frame of
reference grounding reports positions in.

The table is the region flood-filled from the image's lower centre (the camera looks down at the table, which
fills the bottom of the view; the same fill as the segmenter's ``table_box``, which this layer may not import);
objects standing on it are holes in that region, so the region's convex hull is the table's outline. Positions are given in the outline's bounding box
(0-1 across and down): a frame the video itself defines, not the simulator's camera.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

__all__ = ["Table", "find_table"]

#: The table: the region flood-filled from the image's lower centre (SEED_ROW of the height) through small
#: colour steps (so the spotlight's gradual fall-off stays inside and the wall's edge stops it), after a light
#: blur; the tolerance shrinks until the fill stays within MAX_SHARE of the image (a dark table against a dark
#: wall leaks at the larger ones).
SEED_ROW = 0.8
BLUR = 1.5
TOLERANCES = (3, 2, 1)
#: A region outside this share of the image is not the table.
MIN_SHARE, MAX_SHARE = 0.1, 0.8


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
    blurred = cv2.GaussianBlur(frame, (0, 0), BLUR)
    seed = (w // 2, min(h - 1, int(SEED_ROW * h)))
    hsv = cv2.cvtColor(frame, cv2.COLOR_RGB2HSV)
    for tol in TOLERANCES:
        mask = np.zeros((h + 2, w + 2), np.uint8)
        flags = 4 | cv2.FLOODFILL_MASK_ONLY | (255 << 8)
        cv2.floodFill(blurred.copy(), mask, seed, (0, 0, 0), (tol,) * 3, (tol,) * 3, flags)
        surface = mask[1:-1, 1:-1] > 0
        if not MIN_SHARE * h * w <= surface.sum() <= MAX_SHARE * h * w:
            continue
        hull = cv2.convexHull(np.column_stack(np.nonzero(surface)[::-1]).astype(np.int32))
        outline = np.zeros((h, w), np.uint8)
        cv2.fillConvexPoly(outline, hull, 1)
        ys, xs = np.nonzero(outline)
        colour = np.median(hsv[surface].astype(np.float32), axis=0)
        box = (float(xs.min()), float(ys.min()), float(xs.max() + 1), float(ys.max() + 1))
        return Table(outline.astype(bool), surface, tuple(float(v) for v in colour), box, True)  # type: ignore[arg-type]
    colour = np.median(hsv.reshape(-1, 3).astype(np.float32), axis=0)
    whole = np.ones((h, w), bool)
    return Table(whole, whole, tuple(float(v) for v in colour), (0.0, 0.0, float(w), float(h)), False)  # type: ignore[arg-type]
