"""Synthetic frame log-probabilities of a known chain of tasks, to test and benchmark grammar decoding.

The true class of every frame is favoured by :data:`SIGNAL` logits over Gaussian logit noise of a chosen
standard deviation, and wrong-label bursts (a run of frames where one wrong class is strongly favoured) stand
for the confident mistakes a segmenter makes around boundaries and on unfamiliar motion. Development data
only: it says how a decoder behaves, not how a checkpoint reads rendered videos.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

#: Logit bonus of the true class (with unit noise the frame-wise argmax is right ~90 % of the time, 8 classes).
SIGNAL = 3.0
#: Logit bonus of the wrong class inside a burst (beats the true class's bonus).
BURST_SIGNAL = 6.0


def chain_truth(
    tasks: Mapping[str, Sequence[int]],
    chain: Sequence[str],
    rng: np.random.Generator,
    step_frames: tuple[int | np.ndarray, int | np.ndarray],
) -> tuple[np.ndarray, list[tuple[int, int]]]:
    """Frame labels of ``chain`` with each step's length drawn uniformly in ``step_frames = (lo, hi)``
    (inclusive; numbers, or one per class).

    Returns the (T,) labels and each task's ``[start, end)`` span.
    """
    parts, spans, start = [], [], 0
    lo, hi = (np.asarray(x, dtype=np.int64) for x in step_frames)
    for task in chain:
        seq = np.asarray(tasks[task], dtype=np.int64)
        low, high = (x[seq] if x.ndim else np.full(seq.size, x) for x in (lo, hi))
        part = np.repeat(seq, rng.integers(low, high + 1))
        parts.append(part)
        spans.append((start, start + part.size))
        start += part.size
    return np.concatenate(parts), spans


def noisy_log_probs(
    truth: np.ndarray,
    n_classes: int,
    noise: float,
    rng: np.random.Generator,
    bursts: int = 0,
    burst_frames: int = 4,
) -> np.ndarray:
    """(T, C) log-softmax of logits favouring ``truth`` by :data:`SIGNAL` under Gaussian noise of ``noise``,
    with ``bursts`` runs of ``burst_frames`` frames (at random places) where a random wrong class wins."""
    truth = np.asarray(truth, dtype=np.int64)
    n_frames = truth.size
    logits = rng.normal(0.0, noise, size=(n_frames, n_classes))
    logits[np.arange(n_frames), truth] += SIGNAL
    for _ in range(bursts):
        start = int(rng.integers(0, max(1, n_frames - burst_frames)))
        wrong = (truth[start] + int(rng.integers(1, n_classes))) % n_classes
        logits[start : start + burst_frames, wrong] += BURST_SIGNAL
    logits -= logits.max(axis=1, keepdims=True)
    return logits - np.log(np.exp(logits).sum(axis=1, keepdims=True))
