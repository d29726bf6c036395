"""The patch wiped (``cleaning.patch``): of the first frame's dirt spots, grouped into the catalogue's patches
from the image's left, the group that lost its spots between the task's first and last frames (the hand at
rest in both).

Three looks, each only where the ones before do not settle it:

- **spots counted**: the dirt spots (:func:`~skills.grounding.inventory.spot_mask`) inside each patch's region
  at the start and at the end; the wiped patch lost a large part, the other little (groups of a spot or two,
  :data:`GROUP_PIXELS`, are no patches: this look and the next then do not name one);
- **spots gone**: dark dots seen at the start (small, compact, darker than the table around them) with no dark
  pixel left at or beside them at the end. Dark marks that stay (an object's or a hand's shaded edge, spots
  of the patch not wiped) cancel out, so this holds where the dirt colour test misses spots (a dim or dark
  heldout table) or takes in such edges (a table of the hand's colour). The wiped patch's region holds at least
  :data:`GONE_PIXELS` of them, the other at most :data:`SECOND_LOST` of its count;
- **spots gone, patches regrouped**: the same count of dots gone, in the regions of the first frame's dots that
  look like spots (:func:`spot_like`) instead of its dirt-coloured spots. On a dim or lamp-lit heldout table the
  dirt colour test finds few of a patch's spots, or none (the table's fill keeps a wide margin off spots close
  together, so their ring test fails), and the groups are then one patch split in two, or a few spots of one
  patch; the dark dots find both patches. Computed for each of the 75 cleaning tasks of the 120 benchmark
  videos as if it were the only look (``/work/data/ground4/ringprobe.py``, ``MOD=1``): 68 right, none wrong, 7
  unsettled; with any one constant moved by a quarter either way, 67-68 right and at most one wrong.
"""

from __future__ import annotations

import cv2
import numpy as np
from numpy.typing import NDArray

from skills.grounding.colours import hue_distance
from skills.grounding.inventory import dirt_patches, scaled_pixels
from skills.grounding.reader import FrameReader
from skills.grounding.relations import region_of, spots_in
from skills.grounding.result import TaskGrounding
from skills.grounding.table import Table

__all__ = ["compact", "dark_dots", "ground_patch", "gone_dots", "spot_like"]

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
#: A dot looks like a spot when a ring around it (RING_GAP to RING_OUT pixels out), inside the frame and the
#: table's outline, is of one colour, the table's: at least SPOT_LIKE of its pixels of the ring's median colour
#: (value within LIKE_VALUE of it, saturation within LIKE_SAT, hue within LIKE_HUE unless it is grey, below
#: GREY_SAT), and that median of the table's hue and saturation (any value: a lamp lights part of the table). A spot
#: lies on bare table; an object's or a hand's shaded edge lies beside the object's colour.
SPOT_LIKE = 0.7
RING_GAP, RING_OUT = 2, 4
LIKE_VALUE, LIKE_SAT, LIKE_HUE, GREY_SAT = 0.2, 35.0, 12.0, 30.0

#: The first frame's dirt spots are grouped into patches of only its compact components, at most SPOT_SIDE pixels
#: across (at the reference size; a spot is 2-4): a cup's shaded foot on a lamp-lit table passes the dirt colour
#: as a thin arc (10 x 5 pixels, 14 of them), and counted as a patch it names the patches from the left wrongly.
SPOT_SIDE = 6
#: A group of the first frame's dirt spots is a patch only with at least this many pixels (at the reference size):
#: more than one spot's (4-7). On a lamp-lit heldout table the dirt colour can find a spot or two of one patch
#: and none of the other; two groups of 5 and 2 pixels, both in the right patch, named it dirt_left.
GROUP_PIXELS = 8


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


def compact(spots: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """The components of a spot mask at most :data:`SPOT_SIDE` across."""
    scale = float(np.sqrt(scaled_pixels(100, spots.shape) / 100))
    n, lab, stats, _ = cv2.connectedComponentsWithStats(spots.astype(np.uint8), connectivity=8)
    side = np.maximum(stats[:, cv2.CC_STAT_WIDTH], stats[:, cv2.CC_STAT_HEIGHT])
    keep = side <= max(1.0, SPOT_SIDE * scale)
    keep[0] = False
    return keep[lab]


def spot_like(frame: NDArray[np.uint8], table: Table) -> NDArray[np.bool_]:
    """The frame's dots (:func:`dark_dots`) that look like dirt spots (see :data:`SPOT_LIKE`)."""
    _, dots = dark_dots(frame, table)
    hsv = cv2.cvtColor(frame, cv2.COLOR_RGB2HSV).astype(np.float32)
    n, lab, stats, _ = cv2.connectedComponentsWithStats(dots.astype(np.uint8), connectivity=8)
    out = np.zeros(dots.shape, bool)
    h, w = dots.shape
    outer = np.ones((2 * RING_OUT + 1,) * 2, np.uint8)
    inner = np.ones((2 * RING_GAP - 1,) * 2, np.uint8)
    for i in range(1, n):
        x, y, dx, dy = (int(v) for v in stats[i, :4])
        if x < RING_OUT or y < RING_OUT or x + dx + RING_OUT > w or y + dy + RING_OUT > h:
            continue
        box = np.s_[y - RING_OUT : y + dy + RING_OUT, x - RING_OUT : x + dx + RING_OUT]
        comp = (lab[box] == i).astype(np.uint8)
        ring = (cv2.dilate(comp, outer) > 0) & ~(cv2.dilate(comp, inner) > 0)
        if not table.outline[box][ring].all():
            continue
        px = hsv[box][ring]
        med = np.median(px, axis=0)
        if _near(med, np.asarray(table.hsv, np.float32)) and float(np.mean(_like(px, med))) >= SPOT_LIKE:
            out[box] |= comp > 0
    return out


def _like(px: NDArray[np.float32], ref: NDArray[np.float32]) -> NDArray[np.bool_]:
    """Which HSV pixels (N, 3) are of the colour ``ref`` (see :data:`SPOT_LIKE`)."""
    hue = hue_distance(px[:, 0], float(ref[0])) <= LIKE_HUE
    return (
        (np.abs(px[:, 2] - ref[2]) <= LIKE_VALUE * ref[2])
        & (np.abs(px[:, 1] - ref[1]) <= LIKE_SAT)
        & (hue | (ref[1] < GREY_SAT))
    )


def _near(colour: NDArray[np.float32], table: NDArray[np.float32]) -> bool:
    """Whether a ring's colour is the table's under any light: its hue and saturation, any value."""
    if abs(float(colour[1] - table[1])) > LIKE_SAT:
        return False
    return (
        max(colour[1], table[1]) < GREY_SAT
        or float(hue_distance(np.array(colour[0]), float(table[0]))) <= LIKE_HUE
    )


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
    least = scaled_pixels(GONE_PIXELS, reader.shape)
    groups = dirt_patches(compact(reader.spots(0)), len(patches))
    k, why, gone = None, "", None
    if len(groups) != len(patches):
        why = f"{len(groups)} groups of dirt spots seen where the scene has {len(patches)} patches"
    else:
        regions = [region_of(g, reader.shape) for g in groups]
        before = [spots_in(r, reader.spots(start)) for r in regions]
        after = [spots_in(r, reader.spots(end - 1)) for r in regions]
        lost = [(b - a) / max(b, 1) for b, a in zip(before, after, strict=True)]
        k = _one(lost, WIPED)
        if k is None:
            gone = gone_dots(reader.frame(start), reader.frame(end - 1), reader.table)
            k = _one([float(spots_in(r, gone)) for r in regions], least)
        if k is None:
            why = (
                f"no patch lost its spots between frames {start} and {end - 1}"
                if max(lost) < WIPED
                else "several patches lost their spots"
            )
        elif min(len(g) for g in groups) < scaled_pixels(GROUP_PIXELS, reader.shape):
            k, why = (
                None,
                f"a group of the first frame's dirt spots has {min(len(g) for g in groups)} pixels: no patch",
            )
    if k is None:
        if gone is None:
            gone = gone_dots(reader.frame(start), reader.frame(end - 1), reader.table)
        groups = dirt_patches(spot_like(reader.frame(0), reader.table), len(patches))
        if len(groups) == len(patches):
            k = _one([float(spots_in(region_of(g, reader.shape), gone)) for g in groups], least)
    if k is None:
        out.unsettled[arg] = why
        return
    out.args[arg] = patches[k].name
    centre = groups[k].mean(axis=0)
    out.evidence[arg] = reader.evidence(end - 1, (float(centre[0]), float(centre[1])))
