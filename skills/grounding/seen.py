"""Which of the catalogue's instance colours a frame shows standing on the table (the inventory of a first
frame, with the grounding's own colour classes and table outline): what tells the chain scene from another."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from skills.grounding.catalogue import Catalogue, default_catalogue
from skills.grounding.colours import ColourClasses
from skills.grounding.frames import check_frame
from skills.grounding.inventory import components, spot_mask
from skills.grounding.table import find_table

__all__ = ["instance_colours_seen"]


def instance_colours_seen(frame: NDArray[np.uint8], catalogue: Catalogue | None = None) -> dict[str, int]:
    """Per catalogue colour seen standing on the table (its instances' names joined by ``/``), the number of
    its components in ``frame`` (an (H, W, 3) uint8 RGB image).

    Raises:
        ValueError: ``frame`` is not an (H, W, 3) uint8 image.
    """
    frame = check_frame(frame, 0)
    classes = ColourClasses(catalogue or default_catalogue())
    table = find_table(frame)
    labels = classes.labels(frame, table, spot_mask(frame, classes, table))
    seen: dict[str, int] = {}
    for index, colour in enumerate(classes.classes):
        found = len(components(labels, index, table))
        if found:
            seen["/".join(colour.instances)] = found
    return seen
