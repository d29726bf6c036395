"""Per-pixel colour classes of a frame: one class per distinct catalogue colour (instances of one colour share
it), white for unsaturated instances (the white coaster), and the dirt spots.

A saturated pixel takes the class whose hue is nearest its own, within :data:`HUE_TOL`, if its saturation is
a fair part of that colour's (washed-out clutter and the grey distractors take none). White is far less
saturated and brighter than the table; dirt is of the dirt's hue, darker and more saturated than the table.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from numpy.typing import NDArray

from skills.grounding.catalogue import Catalogue, hsv_of
from skills.grounding.table import Table

__all__ = ["NONE", "ColourClasses", "hue_distance"]

#: The label of a pixel of no class.
NONE = -1
#: Hue tolerance (OpenCV hue units, 0-180) and the part of a colour's saturation a pixel needs.
HUE_TOL = 16.0
SAT_FRACTION = 0.6
#: ... and at least this much more saturation than the table (a table near an instance's hue is no instance).
ABOVE_TABLE_SAT = 25.0
#: Darker pixels (value, 0-255) have no reliable hue.
MIN_VALUE = 45
#: White: saturation below this part of the table's and below WHITE_SAT, value at least the table's minus
#: WHITE_BELOW_TABLE.
WHITE_SAT_RATIO = 0.5
WHITE_SAT = 40
WHITE_BELOW_TABLE = 10
#: ... and at least this bright (0-255): a dark table's grey walls are less saturated and brighter than it;
#: under a dim light (a dark table) at least WHITE_OVER_TABLE times the table's value instead, if that is less
#: (a white coaster on a table of value 40 is seen at 140, the walls and floor around it at 30-60).
WHITE_MIN_VALUE = 170
WHITE_OVER_TABLE = 2.5
#: A catalogue colour this unsaturated (0-255) is white.
WHITE_MAX_SAT = 40.0
#: Dirt: within DIRT_HUE_TOL of the dirt's hue, saturation DIRT_SAT_ABOVE over the table's, value at most
#: DIRT_VALUE_RATIO of the table's (its median, or its local value where a lamp lights it: DIRT_LIT).
DIRT_HUE_TOL = 14.0
DIRT_SAT_ABOVE = 20.0
DIRT_VALUE_RATIO = 0.75
#: ... and at least this part of the dirt colour's saturation (a dark skin's shaded edge is less saturated).
DIRT_SAT_FRACTION = 0.6
#: Where a lamp lights a dark table's middle (to three times its median value) a spot is compared with the local
#: table, the median over DIRT_LOCAL pixels square (a spot is a few), wherever that is at least DIRT_LIT times the
#: median (elsewhere the median: an object's dark edge beside a bright stretch is no spot).
DIRT_LOCAL = 11
DIRT_LIT = 1.5
#: A one-pixel spot's hue is blended with the table's (the video's colour is subsampled 2 x 2): a pixel whose hue
#: lies at least DIRT_HUE_SHIFT nearer the dirt's than the table's own is of the dirt's hue too (a spot on a
#: green table is seen at hue 33-45, the dirt's 14, the table's 56).
DIRT_HUE_SHIFT = 8.0
#: On a table of the dirt's own hue (within DIRT_HUE_TOL) too dark for the dirt's colour to be DIRT_VALUE_RATIO
#: of it, the spots are not darker but more saturated: at least DIRT_SAT_SAME_HUE over the table's, and at most
#: DIRT_BRIGHT_RATIO of its value (a syrup bottle is brighter).
DIRT_SAT_SAME_HUE = 35.0
DIRT_BRIGHT_RATIO = 1.3


def hue_distance(h: NDArray, centre: float) -> NDArray:
    """Circular distance of OpenCV hues (0-180)."""
    d = np.abs(h - centre)
    return np.minimum(d, 180.0 - d)


@dataclass(frozen=True)
class ColourClass:
    """One colour: its ``instances`` (standing or flat), hue and saturation, whether it is ``white`` and
    whether all its instances are ``flat`` (coasters)."""

    instances: tuple[str, ...]
    hue: float
    sat: float
    white: bool
    flat: bool = False


class ColourClasses:
    """The colour classes of a catalogue (see the module docstring); :meth:`labels` classifies a frame."""

    def __init__(self, catalogue: Catalogue) -> None:
        groups: dict[tuple[float, float], list[str]] = {}
        for a in catalogue.instances:
            if a.form == "patch":
                continue
            h, s, _ = a.hsv
            key = (0.0, 0.0) if s <= WHITE_MAX_SAT else (round(h, 3), round(s, 3))
            groups.setdefault(key, []).append(a.name)
        flat = {a.name for a in catalogue.instances if a.form == "flat"}
        self.classes = [
            ColourClass(tuple(n), k[0], k[1], k == (0.0, 0.0), all(m in flat for m in n))
            for k, n in groups.items()
        ]
        #: The flat (disc) classes, whose rims' fringes are no objects (:func:`~skills.grounding.inventory.components`).
        self.discs = tuple(i for i, c in enumerate(self.classes) if c.flat)
        self.class_of = {n: i for i, c in enumerate(self.classes) for n in c.instances}
        self.dirt_hue, self.dirt_sat, self.dirt_value = hsv_of(catalogue.dirt_rgb)
        liquid = hsv_of(catalogue.liquid_rgb)
        self.liquid = self._nearest_coloured(liquid[0])

    def _nearest_coloured(self, hue: float) -> int | None:
        coloured = [
            (float(hue_distance(np.array(c.hue), hue)), i) for i, c in enumerate(self.classes) if not c.white
        ]
        best = min(coloured, default=None)
        return None if best is None or best[0] > HUE_TOL else best[1]

    def labels(
        self, frame: NDArray[np.uint8], table: Table, spots: NDArray[np.bool_] | None = None
    ) -> NDArray[np.int8]:
        """(H, W) class index of every pixel (:data:`NONE` for none, and for the dirt ``spots`` if given: the
        dirt's hue is the syrup's)."""
        hsv = cv2.cvtColor(frame, cv2.COLOR_RGB2HSV)
        hue, sat, val = (hsv[..., i].astype(np.float32) for i in range(3))
        out = np.full(hue.shape, NONE, np.int8)
        lit = val >= MIN_VALUE
        table_s, table_v = table.hsv[1], table.hsv[2]
        coloured = [i for i, c in enumerate(self.classes) if not c.white]
        if coloured:
            # The nearest hue decides the class; the pixel must then be saturated enough for it (a skin near the
            # syrup's hue is not the bowl's, however saturated).
            dist = np.stack([hue_distance(hue, self.classes[i].hue) for i in coloured])
            nearest = np.argmin(dist, axis=0)
            for j, i in enumerate(coloured):
                c = self.classes[i]
                need = max(SAT_FRACTION * c.sat, table_s + ABOVE_TABLE_SAT)
                out[lit & (nearest == j) & (dist[j] <= HUE_TOL) & (sat >= need)] = i
        for i, c in enumerate(self.classes):
            if c.white:
                least = min(WHITE_MIN_VALUE, WHITE_OVER_TABLE * table_v)
                bright = val >= max(table_v - WHITE_BELOW_TABLE, least)
                mask = (sat < min(WHITE_SAT, WHITE_SAT_RATIO * table_s)) & bright
                out[mask & (out == NONE)] = i
        if spots is not None:
            out[spots] = NONE
        return out

    def dirt(self, frame: NDArray[np.uint8], table: Table) -> NDArray[np.bool_]:
        """(H, W) dirt pixels on the table's outline."""
        hsv = cv2.cvtColor(frame, cv2.COLOR_RGB2HSV)
        hue, sat, val = (hsv[..., i].astype(np.float32) for i in range(3))
        table_h, table_s, table_v = table.hsv
        off = hue_distance(hue, self.dirt_hue)
        table_off = float(hue_distance(np.array(table_h), self.dirt_hue))
        local_v = cv2.medianBlur(hsv[..., 2], DIRT_LOCAL).astype(np.float32)
        dark = val <= DIRT_VALUE_RATIO * np.where(local_v >= DIRT_LIT * table_v, local_v, table_v)
        if table_off <= DIRT_HUE_TOL and self.dirt_value > DIRT_VALUE_RATIO * table_v:
            dark |= (sat >= table_s + DIRT_SAT_SAME_HUE) & (val <= DIRT_BRIGHT_RATIO * table_v)
        return (
            table.outline
            & ((off <= DIRT_HUE_TOL) | (off <= table_off - DIRT_HUE_SHIFT))
            & (sat >= max(table_s + DIRT_SAT_ABOVE, DIRT_SAT_FRACTION * self.dirt_sat))
            & dark
            & (val >= MIN_VALUE / 2)
        )
