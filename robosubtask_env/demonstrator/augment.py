"""Augmentation of demonstration videos: a changed camera view, a changed speed, an occluder.

:func:`view_change` moves the whole clip through one random similarity transform of the image plane (zoom
about the centre, a small roll, a shift; the border reflected) and adds Gaussian pixel noise, as if the same
demonstration had been filmed by a camera placed a little differently. The segmenter's default grid features
tie every channel to an image cell, so without such copies a model trained on one camera pose fails on
another (docs/benchmarks.md: a 15 % zoom and a few pixels of shift halve the test accuracy; with these copies
in training it is back to 96 %). :func:`time_warp` and :func:`occlude` make held-out clips harder than any
training copy (``robosubtask shift-split``).
"""

from __future__ import annotations

import cv2
import numpy as np


def view_change(
    frames: np.ndarray,
    rng: np.random.Generator,
    zoom: tuple[float, float] = (1.1, 1.2),
    roll_deg: float = 4.0,
    shift_px: float = 8.0,
    noise: float = 5.0,
) -> np.ndarray:
    """(T, H, W, 3) uint8 frames seen through one random view change drawn from ``rng``.

    Args:
        zoom: range of the zoom factor about the image centre.
        roll_deg: the roll is drawn from +-roll_deg degrees.
        shift_px: the shift along each image axis is drawn from +-shift_px pixels (at any resolution).
        noise: standard deviation of the Gaussian pixel noise (of 255).

    Raises:
        ValueError: for a malformed frame array or a bad zoom range.
    """
    frames = np.asarray(frames)
    if frames.ndim != 4 or frames.shape[-1] != 3 or frames.dtype != np.uint8 or len(frames) == 0:
        raise ValueError(
            f"frames must be a non-empty (T, H, W, 3) uint8 array, got {frames.shape} {frames.dtype}"
        )
    if not 0 < zoom[0] <= zoom[1]:
        raise ValueError(f"zoom range must be positive and ordered, got {zoom}")
    h, w = frames.shape[1:3]
    scale = float(rng.uniform(*zoom))
    roll = float(rng.uniform(-roll_deg, roll_deg))
    shift = rng.uniform(-shift_px, shift_px, size=2)
    matrix = cv2.getRotationMatrix2D((w / 2, h / 2), roll, scale)
    matrix[:, 2] += shift
    out = np.empty_like(frames)
    for k, frame in enumerate(frames):
        warped = cv2.warpAffine(frame, matrix, (w, h), flags=cv2.INTER_LINEAR, borderMode=cv2.BORDER_REFLECT)
        noisy = warped.astype(np.float32) + noise * rng.standard_normal(warped.shape, dtype=np.float32)
        out[k] = np.clip(noisy, 0, 255).astype(np.uint8)
    return out


def time_warp(frames: np.ndarray, labels: list[str], factor: float) -> tuple[np.ndarray, list[str]]:
    """The clip played ``factor`` times faster (< 1: slower), frames and per-frame labels resampled together.

    Output frame ``i`` shows source frame ``floor(i * factor)``, so a faster clip drops frames and a slower one
    repeats them, as a camera filming a quicker or slower demonstrator at the same frame rate would.

    Raises:
        ValueError: for a non-positive factor or labels that do not match the frames.
    """
    if factor <= 0:
        raise ValueError(f"speed factor must be positive, got {factor}")
    if len(labels) != len(frames):
        raise ValueError(f"{len(labels)} labels for {len(frames)} frames")
    n = max(1, round(len(frames) / factor))
    src = np.minimum((np.arange(n) * factor).astype(int), len(frames) - 1)
    return np.ascontiguousarray(frames[src]), [labels[i] for i in src]


def occlude(frames: np.ndarray, rng: np.random.Generator, area: float) -> np.ndarray:
    """``frames`` with one static grey box of ``area`` (fraction of the image) at a random place, as if
    something stood between the camera and part of the table for the whole clip.

    Raises:
        ValueError: for an area outside [0, 0.5].
    """
    if not 0.0 <= area <= 0.5:
        raise ValueError(f"occluder area must be within [0, 0.5], got {area}")
    out = np.array(frames, copy=True)
    if area == 0.0:
        return out
    h, w = out.shape[1:3]
    aspect = float(rng.uniform(0.5, 2.0))
    bh = min(h, max(1, round(np.sqrt(area * h * w / aspect))))
    bw = min(w, max(1, round(area * h * w / bh)))
    y, x = int(rng.integers(0, h - bh + 1)), int(rng.integers(0, w - bw + 1))
    out[:, y : y + bh, x : x + bw] = np.uint8(rng.integers(60, 200))
    return out
