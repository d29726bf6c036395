"""What grounding reads a demonstration video through: its frames (checked, one size), their colour-label
images and dirt-spot masks (each computed once), the table found in the first frame, and the first frame's
components per class."""

from __future__ import annotations

from collections.abc import Sequence

import cv2
import numpy as np
from numpy.typing import NDArray

from skills.grounding.catalogue import Catalogue
from skills.grounding.colours import ColourClasses
from skills.grounding.frames import FrameSource, check_frame
from skills.grounding.inventory import Candidate, components, scaled_pixels, spot_mask
from skills.grounding.relations import grow
from skills.grounding.result import Evidence
from skills.grounding.table import Table, find_table

__all__ = ["FrameReader"]

#: Components of two colour variants of one family this close (pixels at the reference size) are one object.
TOUCH_PIXELS = 2


class FrameReader:
    """The frames looked at, their label images and the table (from the first frame)."""

    def __init__(self, frames: FrameSource, catalogue: Catalogue) -> None:
        self.frames = frames
        self.classes = ColourClasses(catalogue)
        self.catalogue = catalogue
        first = check_frame(frames[0], 0)
        self.shape = first.shape[:2]
        self.table: Table = find_table(first)
        self._labels: dict[int, NDArray[np.int8]] = {}
        self._spots: dict[int, NDArray[np.bool_]] = {}
        self._first: dict[int, list[Candidate]] = {}
        self._hsv: dict[int, NDArray[np.uint8]] = {}

    def frame(self, k: int) -> NDArray[np.uint8]:
        f = check_frame(self.frames[k], k)
        if f.shape[:2] != self.shape:
            raise ValueError(
                f"frame {k} is {f.shape[1]} x {f.shape[0]}, frame 0 {self.shape[1]} x {self.shape[0]}"
            )
        return f

    def labels(self, k: int) -> NDArray[np.int8]:
        if k not in self._labels:
            self._labels[k] = self.classes.labels(self.frame(k), self.table, self.spots(k))
        return self._labels[k]

    def spots(self, k: int) -> NDArray[np.bool_]:
        if k not in self._spots:
            self._spots[k] = spot_mask(self.frame(k), self.classes, self.table)
        return self._spots[k]

    def candidates(self, k: int, names: Sequence[str]) -> list[Candidate]:
        """Components of the classes of ``names`` in frame ``k``."""
        classes = sorted({self.classes.class_of[n] for n in names if n in self.classes.class_of})
        return [c for cls in classes for c in components(self.labels(k), cls, self.table, self.classes.discs)]

    def one_object(self, cands: list[Candidate]) -> list[Candidate]:
        """Of touching candidates of colour variants of one family (a green bottle whose liquid tints its lower
        part teal), the larger one."""
        grown = [grow(c.mask, scaled_pixels(TOUCH_PIXELS, self.shape)) for c in cands]
        family = [self.catalogue.of(self.classes.classes[c.cls].instances[0]).family for c in cands]
        return [
            c
            for i, c in enumerate(cands)
            if not any(
                j != i
                and family[j] == family[i]
                and o.cls != c.cls
                and (o.n_pixels, -j) > (c.n_pixels, -i)
                and np.any(grown[j] & c.mask)
                for j, o in enumerate(cands)
            )
        ]

    def first_of(self, cls: int) -> list[Candidate]:
        """The class's components in the first frame."""
        if cls not in self._first:
            self._first[cls] = components(self.labels(0), cls, self.table, self.classes.discs)
        return self._first[cls]

    def colour(self, k: int, mask: NDArray[np.bool_]) -> tuple[float, float]:
        """Median hue and saturation of a mask's pixels in frame ``k``."""
        if k not in self._hsv:
            self._hsv[k] = cv2.cvtColor(self.frame(k), cv2.COLOR_RGB2HSV)
        hsv = self._hsv[k][mask].astype(np.float32)
        return float(np.median(hsv[:, 0])), float(np.median(hsv[:, 1]))

    def evidence(self, k: int, xy: tuple[float, float]) -> Evidence:
        return Evidence(int(k), (float(xy[0]), float(xy[1])), self.table.table_xy(xy))
