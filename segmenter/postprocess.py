"""Inference post-processing of the paper: a median filter over frame labels, then repetition collapse."""

from __future__ import annotations

from collections.abc import Hashable, Sequence

import numpy as np


def median_filter_labels(labels: np.ndarray, window: int = 3) -> np.ndarray:
    """Median-filter an integer label sequence with an odd ``window`` (edges replicate the end frames).

    Raises:
        ValueError: if ``window`` is not a positive odd integer.
    """
    if window < 1 or window % 2 == 0:
        raise ValueError(f"median window must be a positive odd integer, got {window}")
    labels = np.asarray(labels)
    if window == 1 or labels.size == 0:
        return labels.copy()
    half = window // 2
    padded = np.concatenate([np.repeat(labels[:1], half), labels, np.repeat(labels[-1:], half)])
    stacked = np.lib.stride_tricks.sliding_window_view(padded, window)
    return np.median(stacked, axis=1).astype(labels.dtype)


def collapse_repetitions(labels: Sequence[Hashable]) -> list[Hashable]:
    """The sequence of distinct consecutive labels, e.g. ``a a b b a -> a b a``."""
    out: list[Hashable] = []
    for x in labels:
        if not out or out[-1] != x:
            out.append(x)
    return out
