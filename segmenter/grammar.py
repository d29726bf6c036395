"""Transition masks from a task grammar, given as data (the segmenter never imports the simulator).

``M[i, j] = 1`` marks a forbidden transition from label ``i`` at frame ``t - 1`` to label ``j`` at frame
``t``; self-transitions are always allowed. The transition loss term weighs each frame by ``P_(t-1)^T M P_t``.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np


def allowed_pairs_from_sequences(sequences: Iterable[Sequence[str]]) -> set[tuple[str, str]]:
    """All consecutive (previous, next) pairs of the given label sequences."""
    pairs: set[tuple[str, str]] = set()
    for seq in sequences:
        pairs.update(zip(seq[:-1], seq[1:], strict=False))
    return pairs


def transition_mask(labels: Sequence[str], allowed: Iterable[tuple[str, str]]) -> np.ndarray:
    """Build the (C, C) float32 mask of forbidden transitions over ``labels``.

    Args:
        labels: class names in index order.
        allowed: permitted (previous, next) pairs; pairs naming labels outside ``labels`` are ignored.

    Raises:
        ValueError: if ``labels`` is empty or has duplicates.
    """
    if not labels:
        raise ValueError("transition_mask needs at least one label")
    if len(set(labels)) != len(labels):
        raise ValueError(f"duplicate labels in {list(labels)}")
    index = {name: i for i, name in enumerate(labels)}
    mask = np.ones((len(labels), len(labels)), dtype=np.float32)
    np.fill_diagonal(mask, 0.0)
    for prev, nxt in allowed:
        if prev in index and nxt in index:
            mask[index[prev], index[nxt]] = 0.0
    return mask


def transition_mask_from_sequences(labels: Sequence[str], sequences: Iterable[Sequence[str]]) -> np.ndarray:
    """Forbidden-transition mask allowing exactly the transitions that occur in ``sequences``."""
    return transition_mask(labels, allowed_pairs_from_sequences(sequences))


def violations(frame_labels: Sequence[str], mask: np.ndarray, labels: Sequence[str]) -> int:
    """Number of label changes in ``frame_labels`` that ``mask`` forbids."""
    index = {name: i for i, name in enumerate(labels)}
    idx = [index[x] for x in frame_labels]
    return int(sum(mask[a, b] > 0 for a, b in zip(idx[:-1], idx[1:], strict=False)))
