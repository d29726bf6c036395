"""How the pixel detector tells instances apart in a scene that names them (the chain scene): colour variants of
one family, overlapping candidates of different kinds, parts of one object.

:class:`~skills.pixel_detector.ColourDepthDetector` calls these in its ``instances`` mode only; the single-task
scenes keep the per-pixel nearest-hue split and the largest components of each class.
"""

from __future__ import annotations

import cv2
import numpy as np
from numpy.typing import NDArray

from robosubtask_env.catalog import get_kind
from robosubtask_env.human import SKIN_RGBA
from skills.detector_classes import (
    HUE_TOL,
    MIN_PIXELS,
    TOP_PERCENTILE,
    TOP_TOL,
    Blob,
    KindAppearance,
    hsv_of,
    hue_distance,
)

__all__ = [
    "by_hue",
    "fringes_dropped",
    "hand_skin_dropped",
    "liquid_sized",
    "merge_parts",
    "one_per_family",
    "top_matches",
    "variant_candidates",
]

#: A scene naming instances: components of one class whose median points lie closer than this many footprint
#: radii (world x-y) are parts of one object (a mop head cut in two by its handle, a bottle by a finger);
#: distinct objects stand at least two radii plus the layout clearance apart.
SAME_OBJECT_RADII = 1.0
#: A component touching the hand's blob whose median hue and saturation lie this near the blob's own (OpenCV
#: hue, 0-180; saturation, 0-255) is the hand's skin: its lower edge, below the hand threshold.
SKIN_HUE_TOL = 4.0
SKIN_SAT_TOL = 25.0
#: The liquid particles' colour (RGB; :func:`robosubtask_env.parts.add_particles`): seen through a bottle's
#: wall it shifts the bottle's hue towards its own (the green bottle holding liquid reads teal).
LIQUID_RGB = (0.2, 0.5, 0.95)
#: The part of a component's pixels, farthest in hue from the liquid's, whose median hue is the bottle's own.
OWN_HUE_FRACTION = 0.25
LIQUID_HUE, _ = hsv_of(LIQUID_RGB)


def liquid_sized(blob: Blob, frame, kind: KindAppearance, liquid_area: float) -> bool:
    """A component of a kind as blue as the liquid (the chain scene's mop head: hue 107 against the particles'
    108) that covers no more than one bottle's liquid can (``liquid_area``, m^2, at the component's depth): it
    may be liquid poured into a container or spilled on the table, not the object."""
    if liquid_area <= 0.0 or float(hue_distance(np.array([kind.hue]), LIQUID_HUE)[0]) > HUE_TOL:
        return False
    depth = frame.depth[blob.mask]
    depth = depth[depth > 0]
    if depth.size == 0:
        return False
    d, intr = float(np.median(depth)), frame.intrinsics
    return blob.n_pixels * (d / intr.fx) * (d / intr.fy) <= liquid_area


def variant_candidates(
    detector, group: list[KindAppearance], allowed, hue, sat, elev, wx, wy, frame
) -> list[tuple[Blob, KindAppearance]]:
    """Candidates of colour variants of one family (the green and the teal bottle): components of pixels near
    any variant's hue, each given the variant nearest its own hue, the median hue of its pixels farthest in
    hue from the liquid's (the wall above the liquid, or the whole bottle once poured), then checked against
    that variant's height and size."""
    mask = allowed & np.any(
        [(hue_distance(hue, k.hue) <= HUE_TOL) & (sat >= k.min_sat) for k in group], axis=0
    )
    out = []
    for blob in merge_parts(detector.components(mask, group[0].kind, MIN_PIXELS), wx, wy, group[0].radius):
        hues = hue[blob.mask]
        away = hue_distance(hues, LIQUID_HUE)
        own = hues[away >= np.quantile(away, 1.0 - OWN_HUE_FRACTION)]
        own_hue = float(np.median(own))
        kind = min(group, key=lambda k: float(hue_distance(np.array([own_hue]), k.hue)[0]))
        blob = Blob(kind.kind, blob.mask, blob.bbox, blob.n_pixels)
        if detector.fits_height(blob, elev, kind, frame.intrinsics) and detector.big_enough(
            blob, frame, kind.radius
        ):
            out.append((blob, kind))
    return out


def fringes_dropped(
    found: list[tuple[Blob, KindAppearance]], small: list[tuple[Blob, KindAppearance]], elev: NDArray
) -> list[tuple[Blob, KindAppearance]]:
    """``found`` without the components that fit their kind's height only as a cut-off view may (top below
    the nominal one, at the image border or in the finger rows) and touch or share pixels with a component of
    another kind whose top matches its own nominal height (one of ``found``, or of ``small``: those dropped as
    too small to be their object, :func:`liquid_sized`). Such a component is the fringe of that object, not an
    object of its own: chain layouts 474811825 and 2436793100 (and rollout seed 1023) read the bluest pixels of
    the mop head in the bottom rows (hue 99, top 25 mm: the head's 24 mm) as a cut-off teal bottle (hue 88,
    156 mm); layout 1338218241 read the pixels at the edge of a teal bottle standing on the pink coaster,
    blended in colour (hue 122-130) and depth (flying pixels 1-8 cm high beyond the wall), as a cut-off box.
    The servo drove towards each until its whole view was in sight and the ghost vanished ("lost sight of X
    while servoing")."""
    whole = [
        (cv2.dilate(b.mask.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0, b.cls)
        for b, k in [*found, *small]
        if k.top is not None and top_matches(b, elev, k)
    ]
    return [
        (b, k)
        for b, k in found
        if top_matches(b, elev, k) or not any(cls != b.cls and np.any(near & b.mask) for near, cls in whole)
    ]


def hand_skin_dropped(
    found: list[tuple[Blob, KindAppearance]], hand: Blob | None, hue: NDArray, sat: NDArray
) -> list[tuple[Blob, KindAppearance]]:
    """``found`` (of a scene with a hand) without the components of the hand's skin colour: median hue within
    SKIN_HUE_TOL and median saturation within SKIN_SAT_TOL of the hand's blob's (its pixels above the hand
    threshold, when in view) where they touch it, or of the skin's known colour (``SKIN_RGBA``) anywhere, unless
    their kind's own colour is as unsaturated as skin. Chain layout 3254438724 read the hand's lower edge, whose
    depth the sensor smears between hand and table (hue 12, saturation 100, 9-12 cm high), as a second syrup bottle
    (hue 14, saturation 175-230 where a real one stands) and refused to guess; the length-1 benchmark's layout
    of seed 20 did so with the hand held low beside the syrup, no part of it above the threshold. A syrup bottle
    beside the hand keeps its own, far more saturated colour and stays."""
    near = None if hand is None else cv2.dilate(hand.mask.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0
    skins = [hsv_of(SKIN_RGBA)]
    if hand is not None:
        skins.append((float(np.median(hue[hand.mask])), float(np.median(sat[hand.mask]))))

    def is_skin(blob: Blob, kind: KindAppearance) -> bool:
        h, s = float(np.median(hue[blob.mask])), float(np.median(sat[blob.mask]))
        if abs(hsv_of(get_kind(kind.kind).rgba)[1] - skins[0][1]) <= 2 * SKIN_SAT_TOL:
            return False
        return any(
            float(hue_distance(np.array([h]), sh)[0]) <= SKIN_HUE_TOL
            and abs(s - ss) <= SKIN_SAT_TOL
            and (i == 0 or np.any(near & blob.mask))
            for i, (sh, ss) in enumerate(skins)
        )

    return [(b, k) for b, k in found if not is_skin(b, k)]


def by_hue(
    found: list[tuple[Blob, KindAppearance]], hue: NDArray, elev: NDArray
) -> list[tuple[Blob, KindAppearance]]:
    """Of components of different kinds that share pixels, the one whose top matches its kind's height (not
    only as a cut-off view may), then whose kind's hue is nearest the median hue of its pixels, stays."""
    score = [
        (not top_matches(b, elev, k), float(np.median(hue_distance(hue[b.mask], k.hue)))) for b, k in found
    ]
    return [
        (b, k)
        for i, (b, k) in enumerate(found)
        if not any(
            j != i and o.cls != b.cls and (score[j], j) < (score[i], i) and np.any(o.mask & b.mask)
            for j, (o, _) in enumerate(found)
        )
    ]


def one_per_family(found: list[tuple[Blob, KindAppearance]], wx: NDArray, wy: NDArray) -> list[Blob]:
    """Candidates of two colour variants of one family (green and teal bottle) within SAME_OBJECT_RADII
    footprint radii of each other are one object (a green bottle's shaded inside, blue particles behind its
    wall, looks teal): the larger component keeps it."""
    family = {k.kind: get_kind(k.kind).base_kind for _, k in found}
    centres = []
    for blob, _ in found:
        xs, ys = wx[blob.mask], wy[blob.mask]
        ok = np.isfinite(xs)
        centres.append(np.array([np.median(xs[ok]), np.median(ys[ok])]) if ok.any() else None)
    out = []
    for i, (blob, kind) in enumerate(found):
        beaten = any(
            j != i
            and other.cls != blob.cls
            and family[okind.kind] == family[kind.kind]
            and centres[i] is not None
            and centres[j] is not None
            and np.linalg.norm(centres[i] - centres[j]) <= SAME_OBJECT_RADII * kind.radius
            and (other.n_pixels, j) > (blob.n_pixels, i)
            for j, (other, okind) in enumerate(found)
        )
        if not beaten:
            out.append(blob)
    return out


def merge_parts(blobs: list[Blob], wx: NDArray, wy: NDArray, radius: float) -> list[Blob]:
    """Join components whose median world points (x, y) lie within SAME_OBJECT_RADII footprint radii: parts
    of one object (largest first; a part joins the first kept blob near it)."""
    kept: list[tuple[Blob, NDArray]] = []
    for blob in blobs:
        xs, ys = wx[blob.mask], wy[blob.mask]
        ok = np.isfinite(xs)
        if not ok.any():
            kept.append((blob, np.array([np.nan, np.nan])))
            continue
        centre = np.array([np.median(xs[ok]), np.median(ys[ok])])
        for j, (other, where) in enumerate(kept):
            if np.linalg.norm(where - centre) <= SAME_OBJECT_RADII * radius:
                mask = other.mask | blob.mask
                b0, b1 = other.bbox, blob.bbox
                box = (min(b0[0], b1[0]), min(b0[1], b1[1]), max(b0[2], b1[2]), max(b0[3], b1[3]))
                kept[j] = (Blob(other.cls, mask, box, other.n_pixels + blob.n_pixels), where)
                break
        else:
            kept.append((blob, centre))
    return [b for b, _ in kept]


def top_matches(blob: Blob, elev: NDArray, kind: KindAppearance) -> bool:
    """The component's top lies within TOP_TOL of its kind's nominal seen top (always, for a kind with none)."""
    if kind.top is None:
        return True
    tops = elev[blob.mask]
    tops = tops[np.isfinite(tops)]
    return tops.size > 0 and abs(float(np.percentile(tops, TOP_PERCENTILE)) - kind.top) <= TOP_TOL
