"""The relations grounding reads between two frames of one task: which candidate left its place, which disc was
covered, which container the carried object was held over or received liquid, which patch lost its spots.

Each returns per candidate a score the task's grounding (:mod:`skills.grounding.ground`) ranks; everything is
in image pixels of the frames given.
"""

from __future__ import annotations

import cv2
import numpy as np
from numpy.typing import NDArray

from skills.grounding.inventory import Candidate, scaled_pixels

__all__ = ["carried_blob", "grow", "kept_fraction", "region_of", "spots_in"]

#: A carried object's new pixels lie this far (pixels at the reference size) outside where it stood.
AWAY_PIXELS = 2
#: A patch's region: its spots' convex hull grown by this many pixels (at the reference size).
PATCH_GROW = 3


def kept_fraction(cand: Candidate, labels: NDArray[np.int8]) -> float:
    """The part of the candidate's pixels still of its colour in another frame's label image."""
    return float(np.mean(labels[cand.mask] == cand.cls))


def grow(mask: NDArray[np.bool_], pixels: int) -> NDArray[np.bool_]:
    """``mask`` dilated by ``pixels`` (a square)."""
    k = 2 * pixels + 1
    return cv2.dilate(mask.astype(np.uint8), np.ones((k, k), np.uint8)) > 0


def carried_blob(cand: Candidate, labels: NDArray[np.int8]) -> Candidate | None:
    """The candidate's colour in another frame away from where it stood (the largest such component): the
    object carried, poured or put down elsewhere; ``None`` if none is seen."""
    away = (labels == cand.cls) & ~grow(cand.mask, scaled_pixels(AWAY_PIXELS, labels.shape))
    n, lab, stats, cents = cv2.connectedComponentsWithStats(away.astype(np.uint8), connectivity=8)
    if n <= 1:
        return None
    i = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    if stats[i, cv2.CC_STAT_AREA] < scaled_pixels(4, labels.shape):
        return None
    comp = lab == i
    ys, xs = np.nonzero(comp)
    low = ys.max()
    bottom = (float(np.median(xs[ys == low])), float(low))
    return Candidate(
        cand.cls, comp, int(stats[i, cv2.CC_STAT_AREA]), (float(cents[i][0]), float(cents[i][1])), bottom
    )


def region_of(points: NDArray[np.float64], shape: tuple[int, int]) -> NDArray[np.bool_]:
    """The patch region of dirt points (N, 2 x, y): their convex hull, grown."""
    mask = np.zeros(shape, np.uint8)
    hull = cv2.convexHull(np.round(points).astype(np.int32))
    cv2.fillConvexPoly(mask, hull, 1)
    return grow(mask > 0, scaled_pixels(PATCH_GROW, shape))


def spots_in(region: NDArray[np.bool_], spots: NDArray[np.bool_]) -> int:
    """Dirt pixels inside a patch's region."""
    return int(np.count_nonzero(spots & region))
