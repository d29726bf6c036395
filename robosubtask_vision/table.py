"""The table's region in one RGB frame, from pixels only (no camera model).

The camera looks down at the table, which fills the bottom of the view: the region flood-filled from the
image's lower centre through small colour steps is the table (the spotlight's gradual fall-off stays inside,
the wall's edge stops the fill). The tolerance shrinks until the fill is table-sized: a dark table against a
dark wall leaks into the walls at the larger ones.
"""

from __future__ import annotations

import cv2
import numpy as np
from numpy.typing import NDArray

__all__ = ["BLUR", "MAX_SHARE", "MIN_SHARE", "SEED_ROW", "TOLERANCES", "table_surface"]

#: Gaussian blur (pixels) before the fill: pixel noise must not stop it.
BLUR = 1.5
#: The fill's seed: the image's horizontal centre, this fraction of its height down.
SEED_ROW = 0.8
#: Colour tolerances of the fill (per channel, both directions), tried in this order.
TOLERANCES = (3, 2, 1)
#: A fill outside this share of the image is not the table (a stray patch, or a leak into the walls).
MIN_SHARE, MAX_SHARE = 0.1, 0.8


def table_surface(frame: NDArray[np.uint8]) -> NDArray[np.bool_] | None:
    """(H, W) mask of the table's visible surface in an (H, W, 3) uint8 RGB frame (objects on it are holes),
    ``None`` when no tolerance gives a table-sized region."""
    h, w = frame.shape[:2]
    blurred = cv2.GaussianBlur(frame, (0, 0), BLUR)
    seed = (w // 2, min(h - 1, int(SEED_ROW * h)))
    for tol in TOLERANCES:
        mask = np.zeros((h + 2, w + 2), np.uint8)
        flags = 4 | cv2.FLOODFILL_MASK_ONLY | (255 << 8)
        cv2.floodFill(blurred.copy(), mask, seed, (0, 0, 0), (tol,) * 3, (tol,) * 3, flags)
        surface = mask[1:-1, 1:-1] > 0
        if MIN_SHARE * h * w <= surface.sum() <= MAX_SHARE * h * w:
            return surface
    return None
