"""Grounding a demonstrated chain in its video's pixels (issue 21): which instance each task's arguments name,
with the frame and image position each was read from, and what the video does not settle (NumPy and OpenCV
only: no simulator, so it runs on a user's video). See :mod:`skills.grounding.ground`."""

from skills.grounding.catalogue import Appearance, Catalogue, default_catalogue
from skills.grounding.frames import FrameSource, VideoFrames
from skills.grounding.ground import ground_chain
from skills.grounding.result import NOTHING_SEEN, ChainGrounding, Evidence, TaskGrounding
from skills.grounding.seen import instance_colours_seen

__all__ = [
    "NOTHING_SEEN",
    "Appearance",
    "Catalogue",
    "ChainGrounding",
    "Evidence",
    "FrameSource",
    "TaskGrounding",
    "VideoFrames",
    "default_catalogue",
    "ground_chain",
    "instance_colours_seen",
]
