"""Sub-task segmentation of demonstration feature sequences: MS-TCN, MS-TCN++ and RoboSubtaskNet.

Pure PyTorch + NumPy; the task grammar comes in as data (label sequences or allowed transition pairs).
Importing this package does not import torch; the torch-based names load on first use.
"""

from __future__ import annotations

import importlib
from typing import Any

from .chain_decode import ChainDecoding, decode_chain
from .data import Video, feature_layout, load_split, read_bundle, read_ground_truth, read_mapping
from .grammar import transition_mask, transition_mask_from_sequences
from .metrics import SegmentationScores, edit_score, evaluate, f_score, get_segments
from .postprocess import collapse_repetitions, median_filter_labels

_LAZY = {
    "AttentionFusion": "fusion",
    "LossConfig": "losses",
    "LOSS_PRESETS": "losses",
    "segmentation_loss": "losses",
    "ModelConfig": "models",
    "MultiStageModel": "models",
    "build_model": "models",
    "count_parameters": "models",
    "dilation_schedule": "layers",
    "TrainConfig": "train",
    "train_segmenter": "train",
    "Segmenter": "inference",
    "ChainSegmentation": "chain_segmentation",
    "save_checkpoint": "checkpoint",
    "load_checkpoint": "checkpoint",
    "write_synthetic_dataset": "synthetic",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "ChainDecoding",
    "decode_chain",
    "Video",
    "feature_layout",
    "load_split",
    "read_bundle",
    "read_ground_truth",
    "read_mapping",
    "transition_mask",
    "transition_mask_from_sequences",
    "SegmentationScores",
    "edit_score",
    "evaluate",
    "f_score",
    "get_segments",
    "collapse_repetitions",
    "median_filter_labels",
    *_LAZY,
]
