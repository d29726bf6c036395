"""Does a video show the chain scene? The test behind ``run --video``'s decision between a chain and one task.

The chain scene holds every task's objects at once (two bottles, a cup and a bowl, the syrup, the box, the mop,
three coasters); a single-task scene two or three of them. Counted on the video's first frame with the
grounding's own colour classes and table outline (:func:`skills.grounding.instance_colours_seen`): how many of
the catalogue's instance colours stand on the table. Pixels only, so it works on a user's video.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from skills.grounding import instance_colours_seen

__all__ = ["MIN_CHAIN_SCENE_COLOURS", "instance_colours_seen", "shows_chain_scene"]

#: A first frame showing at least this many of the chain catalogue's 10 instance colours is the chain scene.
#: Measured on the simulated demonstrations (default profile): single-task first frames show 1-5 (4 seeds per
#: task: their distractors take catalogue colours too), chain ones 9-10 (4 seeds per length 1-3); 7 is midway.
MIN_CHAIN_SCENE_COLOURS = 7


def shows_chain_scene(frame: NDArray[np.uint8]) -> bool:
    """Whether ``frame`` (a video's first) shows the chain scene (:data:`MIN_CHAIN_SCENE_COLOURS`)."""
    return len(instance_colours_seen(np.asarray(frame))) >= MIN_CHAIN_SCENE_COLOURS
