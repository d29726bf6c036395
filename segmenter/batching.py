"""Normalisation, sub-sampling and padding of videos into masked batches."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch

from .data import Video

#: Z-scores are clipped to +-Z_CLIP, and channels whose training standard deviation is below DEAD_STD (they
#: never vary on the training split, e.g. flow in a corner where nothing moved) are set to 0. Without this one
#: unseen value in such a channel becomes a z-score in the tens of thousands and wrecks the whole video (a
#: held-out demonstration whose sleeve crossed a never-visited corner of the frame: Acc 42 % -> see
#: docs/segmenter.md).
Z_CLIP = 10.0
DEAD_STD = 1e-4
#: Batches per pool of videos sorted by length (:func:`batches` with ``by_length``): large enough that a pool
#: holds several videos of each length, small enough that the order stays random across the epoch.
LENGTH_POOL = 8


def standardise(features: np.ndarray, mean: np.ndarray, std: np.ndarray) -> np.ndarray:
    """(D, T) features z-scored per channel with the training ``mean``/``std``, clipped, dead channels 0."""
    z = (features - mean[:, None]) / std[:, None]
    np.clip(z, -Z_CLIP, Z_CLIP, out=z)
    z[std < DEAD_STD] = 0.0
    return z.astype(np.float32, copy=False)


def normalise(video: Video, mean: np.ndarray, std: np.ndarray, sample_rate: int = 1) -> Video:
    """Z-score the features of ``video`` (:func:`standardise`) and keep every ``sample_rate``-th frame.

    Raises:
        ValueError: if the feature size differs from the statistics' or ``sample_rate`` < 1.
    """
    if sample_rate < 1:
        raise ValueError(f"sample_rate must be >= 1, got {sample_rate}")
    if video.features.shape[0] != mean.shape[0]:
        raise ValueError(
            f"video {video.name}: {video.features.shape[0]} feature channels, model expects {mean.shape[0]}"
        )
    feats = standardise(video.features[:, ::sample_rate], mean, std)
    return Video(video.name, feats, video.labels[::sample_rate])


def collate(videos: Sequence[Video], device: torch.device | str = "cpu"):
    """Pad to the longest video: features (B, D, T), targets (B, T) (-100 on padding), mask (B, 1, T)."""
    if not videos:
        raise ValueError("cannot collate an empty batch")
    length = max(v.features.shape[1] for v in videos)
    dim = videos[0].features.shape[0]
    x = np.zeros((len(videos), dim, length), dtype=np.float32)
    y = np.full((len(videos), length), -100, dtype=np.int64)
    m = np.zeros((len(videos), 1, length), dtype=np.float32)
    for i, v in enumerate(videos):
        t = v.features.shape[1]
        x[i, :, :t] = v.features
        y[i, :t] = v.labels
        m[i, :, :t] = 1.0
    return torch.from_numpy(x).to(device), torch.from_numpy(y).to(device), torch.from_numpy(m).to(device)


def batches(
    videos: Sequence[Video],
    batch_size: int,
    rng: np.random.Generator | None = None,
    by_length: bool = False,
):
    """Yield lists of videos; shuffled with ``rng`` when given, else in order.

    ``by_length`` (with ``rng``): each pool of :data:`LENGTH_POOL` shuffled batches' worth of videos is sorted by
    length before it is cut into batches, and the batches are shuffled, so a batch pads to a length near its
    videos' own. A batch pads to its longest video: mixing 4-task chain videos (~4x a single task) into random
    batches would make most batches chain-long.
    """
    order = np.arange(len(videos)) if rng is None else rng.permutation(len(videos))
    if not (by_length and rng is not None):
        for start in range(0, len(order), batch_size):
            yield [videos[i] for i in order[start : start + batch_size]]
        return
    pool = batch_size * LENGTH_POOL
    groups = []
    for start in range(0, len(order), pool):
        chunk = sorted(order[start : start + pool].tolist(), key=lambda i: videos[i].features.shape[1])
        groups += [chunk[k : k + batch_size] for k in range(0, len(chunk), batch_size)]
    for g in rng.permutation(len(groups)):
        yield [videos[i] for i in groups[g]]


def hold_out(videos: Sequence[Video], fraction: float, seed: int) -> tuple[list[Video], list[Video]]:
    """Split ``videos`` into (kept, held out) with a seeded shuffle; at least one video is held out.

    Raises:
        ValueError: if fewer than two videos are given or ``fraction`` is not in (0, 1).
    """
    if not 0.0 < fraction < 1.0:
        raise ValueError(f"hold-out fraction must be in (0, 1), got {fraction}")
    if len(videos) < 2:
        raise ValueError(f"need at least two videos to hold some out, got {len(videos)}")
    order = np.random.default_rng(seed).permutation(len(videos))
    n = min(len(videos) - 1, max(1, round(fraction * len(videos))))
    held = sorted(order[:n].tolist())
    kept = sorted(order[n:].tolist())
    return [videos[i] for i in kept], [videos[i] for i in held]
