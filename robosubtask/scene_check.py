"""Does a video show the chain scene? The test behind ``run --video``'s decision between a chain and one task.

The chain scene holds every task's objects at once (two bottles, a cup and a bowl, the syrup, the box, the mop,
three coasters); a single-task scene two or three of them. Counted on the video's first frame with the
grounding's own colour classes and table outline (:mod:`skills.grounding`): how many of the catalogue's
instance colours stand on the table. Pixels only, so it works on a user's video.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["MIN_CHAIN_SCENE_COLOURS", "instance_colours_seen", "shows_chain_scene"]

#: A first frame showing at least this many of the chain catalogue's 10 instance colours is the chain scene.
#: Measured on the simulated demonstrations (default profile): single-task first frames show 1-5 (4 seeds per
#: task: their distractors take catalogue colours too), chain ones 9-10 (4 seeds per length 1-3); 7 is midway.
MIN_CHAIN_SCENE_COLOURS = 7


def instance_colours_seen(frame: NDArray[np.uint8]) -> dict[str, int]:
    """Per catalogue colour seen standing on the table (its instances' names joined by ``/``), the number of
    its components in ``frame`` (an (H, W, 3) uint8 RGB image)."""
    from skills.grounding import default_catalogue
    from skills.grounding.colours import ColourClasses
    from skills.grounding.frames import check_frame
    from skills.grounding.inventory import components, spot_mask
    from skills.grounding.table import find_table

    frame = check_frame(frame, 0)
    classes = ColourClasses(default_catalogue())
    table = find_table(frame)
    labels = classes.labels(frame, table, spot_mask(frame, classes, table))
    seen: dict[str, int] = {}
    for index, colour in enumerate(classes.classes):
        found = len(components(labels, index, table))
        if found:
            seen["/".join(colour.instances)] = found
    return seen


def shows_chain_scene(frame: NDArray[np.uint8]) -> bool:
    """Whether ``frame`` (a video's first) shows the chain scene (:data:`MIN_CHAIN_SCENE_COLOURS`)."""
    return len(instance_colours_seen(np.asarray(frame))) >= MIN_CHAIN_SCENE_COLOURS
