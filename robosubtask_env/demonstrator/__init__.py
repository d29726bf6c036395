"""Simulated human demonstrations: a hand and forearm performing each task's sub-tasks, rendered and labelled.

The robot stays out of the scene (``compose_scene(spec, with_robot=False)``); the hand is kinematic (mocap) and
carries objects by welds switched on once its fingers have closed. Labels come from the demonstrator's own
phase. :func:`record_demonstration` makes one video; :func:`generate_dataset` a whole MS-TCN-style dataset.
"""

from robosubtask_env.demonstrator.dataset import (
    DatasetConfig,
    GenerationReport,
    assign_splits,
    generate_dataset,
    video_id,
)
from robosubtask_env.demonstrator.demonstrate import FPS, Demonstration, record_demonstration
from robosubtask_env.demonstrator.hand import HandStyle
from robosubtask_env.demonstrator.profiles import HELDOUT_PROFILE, PROFILES, load_variation_profile
from robosubtask_env.demonstrator.trajectory import HandPose, Segment, Trajectory
from robosubtask_env.demonstrator.variation import (
    DEFAULT_PROFILE,
    Variation,
    VariationProfile,
    sample_variation,
)
from robosubtask_env.demonstrator.video_writer import write_video

__all__ = [
    "DEFAULT_PROFILE",
    "FPS",
    "DatasetConfig",
    "Demonstration",
    "GenerationReport",
    "HandPose",
    "HELDOUT_PROFILE",
    "HandStyle",
    "PROFILES",
    "Segment",
    "Trajectory",
    "Variation",
    "VariationProfile",
    "assign_splits",
    "generate_dataset",
    "load_variation_profile",
    "record_demonstration",
    "sample_variation",
    "video_id",
    "write_video",
]
