"""The instances seen in one frame: connected components of each colour class standing on the table, and the
dirt spots grouped into patches.

A component counts when its lowest point (where it stands, or the disc's front edge) lies on the table's
outline, so the demonstrator's arm resting above the table's far edge and anything on the walls do not. A class
with more components than the catalogue has instances of its colour is an ambiguity the grounding reports.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from skills.grounding.colours import ColourClasses
from skills.grounding.table import Table

__all__ = ["Candidate", "components", "dirt_patches", "scaled_pixels", "spot_mask", "whole"]

#: A component counts as a whole object (for the count of same-colour candidates) when it has at least this
#: part of its class's largest component's pixels (smaller ones are fragments: a highlight, a cut-off edge).
WHOLE_FRACTION = 0.5

#: Sizes are given for a 160 x 120 frame (the chain demonstrations' size) and scale with the image area.
REFERENCE_AREA = 160 * 120
#: The smallest component kept, and the closing (pixels, at the reference size) that joins parts of one object
#: cut by an edge of another colour (a bottle's wall by the liquid behind it).
MIN_PIXELS = 8
CLOSE_PIXELS = 2
#: A component is a disc's colour fringe, no object, when at least FRINGE_TOUCH of its pixels touch a disc
#: class's pixels and its convex hull holds disc pixels of at least FRINGE_ENCLOSED of its own count: the
#: blended rim of a pink or blue coaster takes the box's purple and rings the disc. (Only discs: a coaster
#: hidden behind a bottle but for a rim around the bottle's foot is a coaster.)
FRINGE_TOUCH = 0.5
FRINGE_ENCLOSED = 0.5
#: A disc is solid: beside a component of its class whose own pixels fill at least this part of its closed
#: area, a sparser one is no second disc (white pixels scattered along a mop's lit handle or a bottle's cap
#: close into an area half a coaster's, a third to a half of it their own). Alone it stays a disc: a coaster
#: with a bottle on it is seen as a ring around the bottle's foot, as sparse.
DISC_FILL = 0.7
#: A dirt spot lies on the table: at least this part of a ring around it, from SPOT_GAP to SPOT_RING pixels out
#: (the table's fill keeps the blur's width off any dark mark), is table surface (an object's or a hand's dark
#: edge is not).
SPOT_SURFACE = 0.5
SPOT_GAP, SPOT_RING = 1, 4
#: A dirt spot component bigger than this is no spot (a shaded strip, a dark object's edge).
MAX_SPOT_PIXELS = 30


def scaled_pixels(n: float, shape: tuple[int, ...]) -> int:
    """``n`` pixels at the reference size, for a frame of ``shape`` (at least 1)."""
    return max(1, int(round(n * shape[0] * shape[1] / REFERENCE_AREA)))


@dataclass(frozen=True)
class Candidate:
    """One component: its colour class ``cls`` (an index of :class:`ColourClasses`), mask, pixel count,
    centroid and the lowest point (image x, y)."""

    cls: int
    mask: NDArray[np.bool_]
    n_pixels: int
    centre: tuple[float, float]
    bottom: tuple[float, float]


def components(
    labels: NDArray[np.int8], cls: int, table: Table, discs: Sequence[int] = ()
) -> list[Candidate]:
    """The components of class ``cls`` in a label image (:meth:`ColourClasses.labels`) standing on the table,
    largest first; with ``discs`` (the flat classes), none that is a fringe of a disc (:data:`FRINGE_TOUCH`) and,
    of a disc class, no sparse component beside a solid one (:data:`DISC_FILL`)."""
    mask = (labels == cls).astype(np.uint8)
    k = 2 * scaled_pixels(CLOSE_PIXELS, labels.shape) + 1
    mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, np.ones((k, k), np.uint8))
    n, lab, stats, cents = cv2.connectedComponentsWithStats(mask, connectivity=8)
    least = scaled_pixels(MIN_PIXELS, labels.shape)
    h, w = labels.shape
    other = np.isin(labels, [d for d in discs if d != cls])
    touching = cv2.dilate(other.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0
    out = []
    for i in np.argsort(-stats[1:, cv2.CC_STAT_AREA]) + 1:
        area = int(stats[i, cv2.CC_STAT_AREA])
        if area < least:
            break
        comp = (lab == i) & (labels == cls)
        ys, xs = np.nonzero(comp)
        low = ys.max()
        bx = float(np.median(xs[ys == low]))
        if not table.outline[min(h - 1, low), min(w - 1, int(round(bx)))]:
            continue
        if discs and _fringe(comp, xs, ys, other, touching):
            continue
        out.append(Candidate(cls, comp, area, (float(cents[i][0]), float(cents[i][1])), (bx, float(low))))
    if cls in discs:
        solid = [c for c in out if np.count_nonzero(c.mask) >= DISC_FILL * c.n_pixels]
        out = solid or out
    return out


def _fringe(
    comp: NDArray[np.bool_],
    xs: NDArray[np.intp],
    ys: NDArray[np.intp],
    other: NDArray[np.bool_],
    touching: NDArray[np.bool_],
) -> bool:
    """Whether a component is a colour fringe around other classes' pixels (see :data:`FRINGE_TOUCH`)."""
    n = len(xs)
    if float(np.count_nonzero(touching[comp])) < FRINGE_TOUCH * n:
        return False
    hull = np.zeros(comp.shape, np.uint8)
    cv2.fillConvexPoly(hull, cv2.convexHull(np.column_stack([xs, ys]).astype(np.int32)), 1)
    return float(np.count_nonzero(other & (hull > 0))) >= FRINGE_ENCLOSED * n


def spot_mask(frame: NDArray[np.uint8], classes: ColourClasses, table: Table) -> NDArray[np.bool_]:
    """The frame's dirt spots: dirt-coloured components no bigger than a few spots, lying on the table's
    surface."""
    dirt = classes.dirt(frame, table).astype(np.uint8)
    n, lab, stats, _ = cv2.connectedComponentsWithStats(dirt, connectivity=8)
    big = scaled_pixels(MAX_SPOT_PIXELS, dirt.shape)
    ring_k = np.ones((2 * SPOT_RING + 1,) * 2, np.uint8)
    gap_k = np.ones((2 * SPOT_GAP + 1,) * 2, np.uint8)
    keep = np.zeros(n, bool)
    for i in range(1, n):
        if stats[i, cv2.CC_STAT_AREA] > big:
            continue
        x, y, w, h = (int(stats[i, j]) for j in range(4))
        x0, y0 = max(0, x - SPOT_RING), max(0, y - SPOT_RING)
        x1, y1 = min(dirt.shape[1], x + w + SPOT_RING), min(dirt.shape[0], y + h + SPOT_RING)
        comp = (lab[y0:y1, x0:x1] == i).astype(np.uint8)
        ring = (cv2.dilate(comp, ring_k) > 0) & (cv2.dilate(comp, gap_k) == 0)
        keep[i] = ring.any() and float(np.mean(table.surface[y0:y1, x0:x1][ring])) >= SPOT_SURFACE
    return keep[lab]


def dirt_patches(mask: NDArray[np.bool_], count: int) -> list[NDArray[np.float64]]:
    """The dirt pixels of ``mask`` split into ``count`` patches by their image x (k-means, seeded), ordered from
    the image's left: (N, 2) x, y points per patch (fewer patches if there are too few pixels)."""
    ys, xs = np.nonzero(mask)
    if len(xs) < count:
        return []
    pts = np.column_stack([xs, ys]).astype(np.float32)
    if count == 1:
        return [pts.astype(np.float64)]
    criteria = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 30, 0.1)
    cv2.setRNGSeed(0)
    _, lab, centres = cv2.kmeans(pts, count, None, criteria, 4, cv2.KMEANS_PP_CENTERS)
    order = np.argsort(centres[:, 0])
    return [pts[lab[:, 0] == k].astype(np.float64) for k in order]


def whole(cands: list[Candidate]) -> list[Candidate]:
    """The candidates (of one class) that are whole objects, not fragments (see :data:`WHOLE_FRACTION`)."""
    if not cands:
        return []
    largest = max(c.n_pixels for c in cands)
    return [c for c in cands if c.n_pixels >= WHOLE_FRACTION * largest]
