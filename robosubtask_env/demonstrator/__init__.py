"""Simulated human demonstrations: a hand and forearm performing each task's sub-tasks, rendered and labelled.

The robot stays out of the scene (``compose_scene(spec, with_robot=False)``); the hand is kinematic (mocap) and
carries objects by welds switched on once its fingers have closed. Labels come from the demonstrator's own
phase. :func:`record_demonstration` makes one video; :func:`record_chain_demonstration` one of a chain of tasks
in the chain scene (with its chain file, :func:`read_chain_file`); :func:`generate_dataset` a whole MS-TCN-style
dataset.
"""

from robosubtask_env.demonstrator.chain_demo import ChainDemonstration, record_chain_demonstration
from robosubtask_env.demonstrator.chain_file import ChainFile, read_chain_file, task_spans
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
    "ChainDemonstration",
    "ChainFile",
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
    "read_chain_file",
    "record_chain_demonstration",
    "record_demonstration",
    "sample_variation",
    "task_spans",
    "video_id",
    "write_video",
]
