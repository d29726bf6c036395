"""The wiped patch's last look: where the mop wiped, beside where the other patch's dirt lies.

On a dim, dark or lamp-lit heldout table the wiped patch's spots can be all but invisible (a dark brown table:
the dots barely darker than it, four pixels of them gone; a lamp-lit beige table: orange spots of its own
value), so no look at the spots (:mod:`skills.grounding.wiped`) settles the patch. The mop is seen though: its
pad, of the mop's colour, lies on the wiped patch through the task's ``wipe`` run. The wipe point is the median
of the centres of the pad (the largest component of the mop's class not where the mop stood at the task's
start) over :data:`WIPE_SHARES` of that run. The patch is then named by the side of the image it lies on
against the other patch (the catalogue names patches from the image's left, :mod:`skills.grounding.catalogue`):

- another cleaning task of the chain wiped the other patch (a chain cleans a patch once): its wipe point, at
  least :data:`SIDE` pixels across from this one, tells the side;
- else the first frame's dirt (its compact dirt-coloured spots and its spot-like dots) farther than
  :data:`NEAR` pixels from the wipe point is the other patch's: at least :data:`SIDE_SHARE` of it on one side,
  :data:`SIDE` pixels or more across from the wipe point.

Only for a patch no look before settles; what neither settles stays unsettled.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from skills.grounding.inventory import scaled_pixels
from skills.grounding.reader import FrameReader
from skills.grounding.relations import grow
from skills.grounding.result import TaskGrounding
from skills.grounding.wiped import compact, spot_like

__all__ = ["ground_by_wipe", "wipe_frames", "wipe_point"]

#: The wipe run's frames looked at (shares of its length); the pad must be seen in most of them.
WIPE_LABEL = "wipe"
WIPE_SHARES = (0.1, 0.3, 0.5, 0.7, 0.9)
#: Pixels at the reference size (160 x 120; scaled by the frame's side). A patch is about 0.18 m across, 15-25
#: pixels in the demonstration camera's frame: dirt within NEAR of the wipe point is the wiped patch's.
NEAR = 15.0
#: The other patch's dirt lies on one side: at least SIDE_SHARE of its pixels SIDE or more pixels across from the
#: wipe point, and at least OTHER_PIXELS of them.
SIDE = 8.0
SIDE_SHARE = 0.75
OTHER_PIXELS = 4
#: Where the mop stood at the task's start, grown by this many pixels, is no pad.
STOOD_GROW = 2


def wipe_frames(labels: Sequence[str], start: int, end: int) -> list[int]:
    """The frames of the task's first wipe run looked at (none without one)."""
    idx = [k for k in range(start, end) if labels[k] == WIPE_LABEL]
    if not idx:
        return []
    a = idx[0]
    b = a
    while b + 1 < end and labels[b + 1] == WIPE_LABEL:
        b += 1
    return sorted({a + int(round(q * (b - a))) for q in WIPE_SHARES})


def wipe_point(
    reader: FrameReader, start: int, end: int, labels: Sequence[str]
) -> tuple[float, float] | None:
    """The median centre of the mop's pad over the task's wipe run, or ``None`` where it is seen in fewer than
    half the frames looked at (or the catalogue has no mop)."""
    mops = [n for n in reader.catalogue.names if reader.catalogue.of(n).kind == "mop"]
    frames = wipe_frames(labels, start, end)
    if not mops or not frames:
        return None
    stood = np.zeros(reader.shape, bool)
    for c in reader.candidates(start, mops):
        stood |= c.mask
    stood = grow(stood, scaled_pixels(STOOD_GROW, reader.shape)) if stood.any() else stood
    pts = []
    for k in frames:
        pads = [c for c in reader.candidates(k, mops) if not np.any(c.mask & stood)]
        if pads:
            pts.append(max(pads, key=lambda c: c.n_pixels).centre)
    if 2 * len(pts) <= len(frames):
        return None
    x, y = np.median(np.asarray(pts, np.float64), axis=0)
    return float(x), float(y)


def _scale(shape: tuple[int, int]) -> float:
    return float(np.sqrt(scaled_pixels(10000, shape) / 10000))


def _side_from_dirt(reader: FrameReader, point: tuple[float, float]) -> int | None:
    """0 (the wipe point lies left of the other patch's dirt) or 1 (right), from the first frame's dirt."""
    scale = _scale(reader.shape)
    dirt: NDArray[np.bool_] = compact(reader.spots(0)) | spot_like(reader.frame(0), reader.table)
    ys, xs = np.nonzero(dirt)
    far = np.hypot(xs - point[0], ys - point[1]) > NEAR * scale
    xs = xs[far]
    if len(xs) < scaled_pixels(OTHER_PIXELS, reader.shape):
        return None
    right = float(np.mean(xs >= point[0] + SIDE * scale))
    left = float(np.mean(xs <= point[0] - SIDE * scale))
    if right >= SIDE_SHARE:
        return 0
    if left >= SIDE_SHARE:
        return 1
    return None


def ground_by_wipe(
    reader: FrameReader,
    spans: Sequence[tuple[int, int]],
    labels: Sequence[str],
    out: Sequence[TaskGrounding],
) -> None:
    """Settle, where it can (see the module docstring), the patch of each cleaning task of ``out`` (one per
    span) that the looks at the spots left unsettled."""
    open_ = [i for i, g in enumerate(out) if g.task == "cleaning" and "patch" in g.unsettled]
    if not open_:
        return
    allowed = reader.catalogue.options("cleaning", "patch")
    patches = sorted((reader.catalogue.of(n) for n in allowed), key=lambda a: a.side or 0)
    if len(patches) != 2:
        return
    scale = _scale(reader.shape)
    points = {
        i: wipe_point(reader, s, e, labels)
        for i, ((s, e), g) in enumerate(zip(spans, out, strict=True))
        if g.task == "cleaning"
    }
    for i in open_:
        here = points[i]
        if here is None:
            continue
        others = [p for j, p in points.items() if j != i and p is not None]
        side = None
        if others and all(abs(p[0] - here[0]) >= SIDE * scale for p in others):
            sides = {int(here[0] > p[0]) for p in others}
            side = sides.pop() if len(sides) == 1 else None
        if side is None:
            side = _side_from_dirt(reader, here)
        if side is None:
            continue
        g = out[i]
        g.args["patch"] = patches[side].name
        del g.unsettled["patch"]
        frames = wipe_frames(labels, *spans[i])
        g.evidence["patch"] = reader.evidence(frames[len(frames) // 2], here)
