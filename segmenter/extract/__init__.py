"""Video features for the segmenter: optical flow, the offline grid extractor, I3D, dataset extraction.

This subpackage reads videos from disk and never imports MuJoCo or the simulated world. Torch is imported
only by the cnn and I3D extractors (when built).
"""

from segmenter.extract.default import GridExtractor
from segmenter.extract.flow import FlowEstimator, available_methods
from segmenter.extract.pipeline import (
    EXTRACTORS,
    FeatureReport,
    extract_dataset,
    extract_video,
    get_extractor,
    pool_windows,
    window_labels,
)
from segmenter.extract.video import read_video

__all__ = [
    "EXTRACTORS",
    "FeatureReport",
    "FlowEstimator",
    "GridExtractor",
    "available_methods",
    "extract_dataset",
    "extract_video",
    "get_extractor",
    "pool_windows",
    "read_video",
    "window_labels",
]
