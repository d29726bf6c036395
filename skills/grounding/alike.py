"""What looks like the carried object but is not it: the demonstrator's sleeve of the bottle's colour.

A sleeve (the arm reaching from beyond the table's far edge) can be of a bottle's class. At the task's start it is
another component of the class, as large as the bottle; while the hand pours it lies beside the bottle, away
from where the bottle stood, and may be the larger of the two (B default ``chain3_0001``: 64 sleeve pixels, 54
bottle ones), so the bottle's mouth was sought at the sleeve's end. The two differ in colour: cloth and glass,
each seen at the saturation it had at the start (the sleeve 183 / 241, the bottle 207 / 205 in the two videos
it misled). A part of the class in a later frame is the look-alike's when its colour is nearer that of a large
other component at the start than the carried object's own. At the task's end (the hand back at rest) the
sleeve rests where it rested, and is the largest part of the bottle's colour away from where the bottle stood:
the coaster nearest it was taken for the one the bottle was put on (B heldout ``chain4_0001_heldout``). There a
part is the look-alike's only where a look-alike lay at the start, since an object put down on a coaster may be
seen at a colour nearer the look-alike's (the syrup on the blue coaster).
"""

from __future__ import annotations

import cv2
import numpy as np
from numpy.typing import NDArray

from skills.grounding.colours import hue_distance
from skills.grounding.inventory import Candidate, scaled_pixels
from skills.grounding.relations import grow

__all__ = ["look_alike"]

#: Another component of the carried object's class at the start is a look-alike when it has at least this part
#: of the object's pixels (smaller ones are fragments: a highlight, the object's own cut-off edge).
ALIKE_FRACTION = 0.5
#: Colours are compared with hue and saturation (OpenCV units) weighed by these spreads.
HUE_SPREAD, SAT_SPREAD = 6.0, 30.0
#: In a frame with the hand back at rest, a look-alike's part lies for at least REST_SHARE of its pixels within
#: REST_PIXELS (at the reference size) of where a look-alike lay at the start: the sleeve rests where it rested.
#: (An object put down is not there; its colour may have moved nearer the look-alike's on a coaster's light.)
REST_SHARE, REST_PIXELS = 0.5, 3
#: Parts smaller than this (pixels at the reference size) have no colour of their own worth comparing.
MIN_PART = 4


def _colour(hsv: NDArray[np.uint8], mask: NDArray[np.bool_]) -> tuple[float, float]:
    px = hsv[mask].astype(np.float32)
    return float(np.median(px[:, 0])), float(np.median(px[:, 1]))


def _apart(a: tuple[float, float], b: tuple[float, float]) -> float:
    return float(np.hypot(hue_distance(np.array(a[0]), b[0]) / HUE_SPREAD, (a[1] - b[1]) / SAT_SPREAD))


def look_alike(
    cand: Candidate,
    start_labels: NDArray[np.int8],
    start_rgb: NDArray[np.uint8],
    labels: NDArray[np.int8],
    rgb: NDArray[np.uint8],
    resting: bool = False,
) -> NDArray[np.bool_]:
    """The pixels of ``cand``'s class in a later frame (``labels``, ``rgb``) that are a look-alike's, not the
    carried object's (see the module docstring); none where the start shows no large other component. With
    ``resting`` (a frame with the hand back at rest) only parts lying mostly where a look-alike lay at the start
    (:data:`REST_SHARE` of their pixels)."""
    out = np.zeros(labels.shape, bool)
    start_hsv = cv2.cvtColor(start_rgb, cv2.COLOR_RGB2HSV)
    others = (start_labels == cand.cls) & ~cand.mask
    n, lab, stats, _ = cv2.connectedComponentsWithStats(others.astype(np.uint8), connectivity=8)
    big = [i for i in range(1, n) if stats[i, cv2.CC_STAT_AREA] >= ALIKE_FRACTION * cand.n_pixels]
    if not big:
        return out
    own = _colour(start_hsv, cand.mask)
    alike = [_colour(start_hsv, lab == i) for i in big]
    rest = grow(np.isin(lab, big), scaled_pixels(REST_PIXELS, labels.shape))
    hsv = cv2.cvtColor(rgb, cv2.COLOR_RGB2HSV)
    n, lab, stats, _ = cv2.connectedComponentsWithStats((labels == cand.cls).astype(np.uint8), connectivity=8)
    least = scaled_pixels(MIN_PART, labels.shape)
    for i in range(1, n):
        if stats[i, cv2.CC_STAT_AREA] < least:
            continue
        part = lab == i
        c = _colour(hsv, part)
        if resting and float(np.mean(rest[part])) < REST_SHARE:
            continue
        if min(_apart(c, a) for a in alike) < _apart(c, own):
            out |= part
    return out
