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

__all__ = ["bottle_mouth", "carried_blob", "grow", "kept_fraction", "region_of", "rim", "spots_in"]

#: A carried object's new pixels lie this far (pixels at the reference size) outside where it stood.
AWAY_PIXELS = 2
#: The arm: pixels whose colour changed by more than this (0-255, any channel) since the task's start.
ARM_CHANGE = 40
#: A bottle's end: the mean of this share of its pixels farthest along its main axis.
END_SHARE = 0.15
#: Parts of a carried object within this many pixels (at the reference size) of its largest part are its own.
JOIN_PIXELS = 3
#: A container's rim as seen: the upper part of its mask.
RIM_SHARE = 0.3
#: A pour's mouth is held above the rim: about this part of the container's own image height above it.
ABOVE_RIM = 0.7
#: A patch's region: its spots' convex hull grown by this many pixels (at the reference size).
PATCH_GROW = 3


def kept_fraction(cand: Candidate, labels: NDArray[np.int8]) -> float:
    """The part of the candidate's pixels still of its colour in another frame's label image."""
    return float(np.mean(labels[cand.mask] == cand.cls))


def grow(mask: NDArray[np.bool_], pixels: int) -> NDArray[np.bool_]:
    """``mask`` dilated by ``pixels`` (a square)."""
    k = 2 * pixels + 1
    return cv2.dilate(mask.astype(np.uint8), np.ones((k, k), np.uint8)) > 0


def carried_blob(
    cand: Candidate, labels: NDArray[np.int8], not_it: NDArray[np.bool_] | None = None
) -> Candidate | None:
    """The candidate's colour in another frame away from where it stood (the largest such component), leaving
    out the pixels ``not_it`` (a look-alike's, :func:`skills.grounding.alike.look_alike`): the object carried,
    poured or put down elsewhere; ``None`` if none is seen."""
    away = (labels == cand.cls) & ~grow(cand.mask, scaled_pixels(AWAY_PIXELS, labels.shape))
    if not_it is not None:
        away &= ~not_it
    n, lab, stats, cents = cv2.connectedComponentsWithStats(away.astype(np.uint8), connectivity=8)
    if n <= 1:
        return None
    i = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    if stats[i, cv2.CC_STAT_AREA] < scaled_pixels(4, labels.shape):
        return None
    # Parts of the object cut apart by the hand holding it (or its liquid's tint) join the largest part.
    comp = away & grow(lab == i, scaled_pixels(JOIN_PIXELS, labels.shape))
    ys, xs = np.nonzero(comp)
    low = ys.max()
    bottom = (float(np.median(xs[ys == low])), float(low))
    return Candidate(cand.cls, comp, int(comp.sum()), (float(xs.mean()), float(ys.mean())), bottom)


def rim(cand: Candidate) -> tuple[float, float]:
    """Where a pouring bottle's mouth is seen over a container: the middle of its top as seen (its mask's upper
    RIM_SHARE of rows), raised by ABOVE_RIM of its image height (the mouth is held above the rim, and the
    camera looks down at an angle, so a point above a near cup is seen over the one behind it)."""
    ys, xs = np.nonzero(cand.mask)
    top = ys <= ys.min() + RIM_SHARE * (ys.max() - ys.min())
    return float(xs[top].mean()), float(ys[top].mean()) - ABOVE_RIM * float(ys.max() - ys.min())


def region_of(points: NDArray[np.float64], shape: tuple[int, int]) -> NDArray[np.bool_]:
    """The patch region of dirt points (N, 2 x, y): their convex hull, grown."""
    mask = np.zeros(shape, np.uint8)
    hull = cv2.convexHull(np.round(points).astype(np.int32))
    cv2.fillConvexPoly(mask, hull, 1)
    return grow(mask > 0, scaled_pixels(PATCH_GROW, shape))


def spots_in(region: NDArray[np.bool_], spots: NDArray[np.bool_]) -> int:
    """Dirt pixels inside a patch's region."""
    return int(np.count_nonzero(spots & region))


def bottle_mouth(
    bottle: Candidate, start: NDArray[np.uint8], now: NDArray[np.uint8], stood: Candidate
) -> tuple[float, float] | None:
    """The mouth of a bottle held tilted (its blob ``bottle`` in frame ``now``): of the two ends of its main axis,
    the one farther from the arm (what changed since ``start`` besides the bottle and where it stood)."""
    diff = np.max(cv2.absdiff(now, start), axis=2) > ARM_CHANGE
    arm = diff & ~bottle.mask & ~grow(stood.mask, scaled_pixels(AWAY_PIXELS, diff.shape))
    if not arm.any():
        return None
    ay, ax = np.nonzero(arm)
    ys, xs = np.nonzero(bottle.mask)
    pts = np.column_stack([xs, ys]).astype(np.float64)
    centre = pts.mean(axis=0)
    _, _, vt = np.linalg.svd(pts - centre, full_matrices=False)
    along = (pts - centre) @ vt[0]
    n = max(1, int(END_SHARE * len(pts)))
    order = np.argsort(along)
    ends = [pts[order[:n]].mean(axis=0), pts[order[-n:]].mean(axis=0)]
    hand = np.array([ax.mean(), ay.mean()])
    far = max(ends, key=lambda e: float(np.linalg.norm(e - hand)))
    return float(far[0]), float(far[1])
