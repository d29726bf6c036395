"""Does a feature sequence look like a demonstration at all? Two numbers against the checkpoint's statistics.

Grammar decoding always returns some task's plan, and the model is confidently wrong on inputs unlike its
training videos (with the grid checkpoint a noise video reads as pick & give with a margin of 6 log-likelihood
per frame), so neither the margin nor the grammar's agreement with the model flags such a video. Both numbers
here are in the z units of the checkpoint's per-channel training mean and std (not clipped, dead channels left
out):

* ``typicality``: the median over frames of a frame's RMS z-score, how far the frames are from the training
  frames;
* ``activity``: the RMS over channels of each channel's standard deviation over time, how much changes; exactly
  0 when no frame differs from the first (grey, black, a frozen frame), whatever its colours.

Training stores the largest of each over its training videos in the checkpoint (``input_bounds``); a video is
refused when nothing moves, or when it is more than :data:`TYPICALITY_FACTOR` / :data:`ACTIVITY_FACTOR` times
beyond them (the activity factor per extractor where :data:`ACTIVITY_FACTORS` names one). Measured for the grid and hand checkpoints in docs/benchmarks.md ("Is it a demonstration?").
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass

import numpy as np

from .batching import DEAD_STD

#: Below this activity nothing in the video moves: a tenth of the smallest seen on any real video (0.22, grid).
MIN_ACTIVITY = 0.05
#: Refused above this multiple of the training videos' largest typicality: warped copies (``shift-split``)
#: reach 3.0x with the grid checkpoint, noise 7.5x (white 7.8x).
TYPICALITY_FACTOR = 4.0
#: Refused above this multiple of the training videos' largest activity: warped and re-rendered copies reach
#: 1.45x (grid) and 0.96x (hand), noise 8.1x (grid) and 2.5x (hand).
ACTIVITY_FACTOR = 2.0
#: ... per extractor where that differs. Hand features: the shipped checkpoint (trained on sped-up chains too, so
#: its largest training activity is higher) sees its never-trained chain videos at up to 1.08x, single tasks at
#: up to 0.68x and a noise video at 1.70x (the single-task checkpoint before it: real single tasks 0.96x, noise
#: 2.45x); 1.4 lies between.
ACTIVITY_FACTORS = {"hand": 1.4}
#: Without stored bounds (checkpoints trained before them), a fixed typicality limit and no activity limit.
FALLBACK_MAX_TYPICALITY = 10.0


@dataclass(frozen=True)
class InputCheck:
    """How much a feature sequence looks like the training demonstrations (see the module docstring)."""

    typicality: float
    activity: float
    max_typicality: float = FALLBACK_MAX_TYPICALITY
    max_activity: float = float("inf")

    @property
    def problem(self) -> str | None:
        """Why the input is no demonstration, or ``None`` when both numbers are in range."""
        if self.activity < MIN_ACTIVITY:
            return f"nothing moves in it (activity {self.activity:.3f} < {MIN_ACTIVITY})"
        if self.typicality > self.max_typicality:
            return (
                f"its features are far outside the training videos' (typicality {self.typicality:.2f} > "
                f"{self.max_typicality:.2f})"
            )
        if self.activity > self.max_activity:
            return (
                f"its features change far more than in any training video (activity {self.activity:.2f} > "
                f"{self.max_activity:.2f})"
            )
        return None


def _measure(features: np.ndarray, mean: np.ndarray, std: np.ndarray) -> tuple[float, float]:
    if features.ndim != 2 or features.shape[1] == 0 or not features.shape[0] == mean.shape[0] == std.shape[0]:
        raise ValueError(
            f"features of shape {features.shape} do not fit statistics of {mean.shape[0]} channels"
        )
    live = std >= DEAD_STD
    z = (features[live] - mean[live, None]) / std[live, None]
    typicality = float(np.median(np.sqrt((z**2).mean(axis=0))))
    activity = float(np.sqrt((z.std(axis=1) ** 2).mean()))
    return round(typicality, 4), round(activity, 4)


def check_input(
    features: np.ndarray,
    mean: np.ndarray,
    std: np.ndarray,
    bounds: Mapping[str, float] | None = None,
    extractor: str = "grid",
) -> InputCheck:
    """The :class:`InputCheck` of (D, T) ``features`` against per-channel training ``mean`` and ``std`` (D,)
    and the training videos' ``bounds`` (:func:`input_bounds`; ``None``: the fallback limit), for features of
    ``extractor`` (its :data:`ACTIVITY_FACTORS` entry).

    Raises:
        ValueError: if the shapes do not fit or the video has no frame.
    """
    typicality, activity = _measure(features, mean, std)
    if bounds is None:
        return InputCheck(typicality, activity)
    return InputCheck(
        typicality,
        activity,
        round(TYPICALITY_FACTOR * float(bounds["typicality"]), 4),
        round(ACTIVITY_FACTORS.get(extractor, ACTIVITY_FACTOR) * float(bounds["activity"]), 4),
    )


def input_bounds(features: Iterable[np.ndarray], mean: np.ndarray, std: np.ndarray) -> dict[str, float]:
    """The largest typicality and activity over training videos' (D, T) ``features`` (for the checkpoint).

    Raises:
        ValueError: for no videos, or features that do not fit the statistics.
    """
    measured = [_measure(f, mean, std) for f in features]
    if not measured:
        raise ValueError("input bounds need at least one training video")
    return {"typicality": max(t for t, _ in measured), "activity": max(a for _, a in measured)}
