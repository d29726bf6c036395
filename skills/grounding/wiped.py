"""The patch wiped (``cleaning.patch``): of the first frame's dirt spots, grouped into the catalogue's patches
from the image's left, the group that lost its spots between the task's first and last frames (the hand at
rest in both).

Two looks, the second only where the first does not settle it:

- **spots counted**: the dirt spots (:func:`~skills.grounding.inventory.spot_mask`) inside each patch's region
  at the start and at the end; the wiped patch lost a large part, the other little;
- **spots gone**: dark dots seen at the start (small, compact, darker than the table around them) with no dark
  pixel left at or beside them at the end. Dark marks that stay (an object's or a hand's shaded edge, spots
  of the patch not wiped) cancel out, so this holds where the dirt colour test misses spots (a dim or dark
  heldout table) or takes in such edges (a table of the hand's colour). The wiped patch's region holds at least
  :data:`GONE_PIXELS` of them, the other at most :data:`SECOND_LOST` of its count.
"""

from __future__ import annotations

import cv2
import numpy as np
from numpy.typing import NDArray

from skills.grounding.inventory import dirt_patches, scaled_pixels
from skills.grounding.reader import FrameReader
from skills.grounding.relations import region_of, spots_in
from skills.grounding.result import TaskGrounding
from skills.grounding.table import Table

__all__ = ["dark_dots", "ground_patch", "gone_dots"]

#: A patch was wiped when it lost at least this part of its dirt pixels, and the other patches at most
#: SECOND_LOST of that part (a patch's region also holds dark marks no wipe removes: a hand's edge nearby).
WIPED = 0.25
SECOND_LOST = 0.5
#: A dark pixel has at most DOT_DARK of the median value around it (DOT_LOCAL pixels across, at the reference
#: size); a dot is a component of them of at most DOT_PIXELS pixels and DOT_SIDE across (sizes at the reference
#: size: a spot is 2-3 pixels across, a shaded edge longer).
DOT_DARK = 0.8
DOT_LOCAL = 9
DOT_PIXELS, DOT_SIDE = 12, 4
#: The wiped patch's region holds at least this many pixels of dots gone (at the reference size): more than one
#: spot's (a spot is 4-7 pixels). Over the 75 cleaning tasks of the 120 benchmark videos a wiped patch's region
#: had 8-64 where the wipe shows (5 on a dark brown table, the dots barely darker than it), a region not wiped 0-2
#: (more only where the first frame's groups split one patch in two, and then both lost dots).
GONE_PIXELS = 5


def _odd(n: float) -> int:
    k = max(3, int(round(n)))
    return k if k % 2 else k + 1


def dark_dots(frame: NDArray[np.uint8], table: Table) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
    """The frame's dark pixels on the table's outline (see :data:`DOT_DARK`) and, of them, the dots."""
    scale = float(np.sqrt(scaled_pixels(100, frame.shape) / 100))
    val = cv2.cvtColor(frame, cv2.COLOR_RGB2HSV)[..., 2]
    local = cv2.medianBlur(val, _odd(DOT_LOCAL * scale)).astype(np.float32)
    dark = table.outline & (val.astype(np.float32) <= DOT_DARK * local)
    n, lab, stats, _ = cv2.connectedComponentsWithStats(dark.astype(np.uint8), connectivity=8)
    area = stats[:, cv2.CC_STAT_AREA]
    side = np.maximum(stats[:, cv2.CC_STAT_WIDTH], stats[:, cv2.CC_STAT_HEIGHT])
    keep = (area <= scaled_pixels(DOT_PIXELS, frame.shape)) & (side <= max(1.0, DOT_SIDE * scale))
    keep[0] = False
    return dark, keep[lab]


def gone_dots(before: NDArray[np.uint8], after: NDArray[np.uint8], table: Table) -> NDArray[np.bool_]:
    """The dots of ``before`` with no dark pixel of ``after`` at or beside them."""
    _, dots = dark_dots(before, table)
    dark_after, _ = dark_dots(after, table)
    near = cv2.dilate(dark_after.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0
    return dots & ~near


def _one(lost: list[float], least: float) -> int | None:
    """The index of the one value of ``lost`` of at least ``least`` with every other at most SECOND_LOST of it."""
    order = np.argsort(lost)[::-1]
    top = int(order[0])
    if lost[top] < least or (len(order) > 1 and lost[int(order[1])] > SECOND_LOST * lost[top]):
        return None
    return top


def ground_patch(reader: FrameReader, start: int, end: int, out: TaskGrounding) -> None:
    """Ground ``cleaning.patch`` of the task spanning [start, end) (see the module docstring)."""
    arg = "patch"
    allowed = reader.catalogue.options("cleaning", arg)
    patches = sorted((reader.catalogue.of(n) for n in allowed), key=lambda a: a.side or 0)
    groups = dirt_patches(reader.spots(0), len(patches))
    if len(groups) != len(patches):
        out.unsettled[arg] = (
            f"{len(groups)} groups of dirt spots seen where the scene has {len(patches)} patches"
        )
        return
    regions = [region_of(g, reader.shape) for g in groups]
    before = [spots_in(r, reader.spots(start)) for r in regions]
    after = [spots_in(r, reader.spots(end - 1)) for r in regions]
    lost = [(b - a) / max(b, 1) for b, a in zip(before, after, strict=True)]
    k = _one(lost, WIPED)
    if k is None:
        gone = gone_dots(reader.frame(start), reader.frame(end - 1), reader.table)
        k = _one([float(spots_in(r, gone)) for r in regions], scaled_pixels(GONE_PIXELS, reader.shape))
    if k is None:
        top = max(lost)
        out.unsettled[arg] = (
            f"no patch lost its spots between frames {start} and {end - 1}"
            if top < WIPED
            else "several patches lost their spots"
        )
        return
    out.args[arg] = patches[k].name
    centre = groups[k].mean(axis=0)
    out.evidence[arg] = reader.evidence(end - 1, (float(centre[0]), float(centre[1])))
