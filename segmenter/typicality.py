"""Does a feature sequence look like a demonstration at all? Two numbers against the checkpoint's statistics.

Grammar decoding always returns some task's plan, and the model is confidently wrong on inputs unlike its
training videos (a noise video reads as pick & give with a margin of 6 log-likelihood per frame), so neither
the margin nor the grammar's agreement with the model flags such a video. Both numbers here are in the z units
of the checkpoint's per-channel training mean and std (not clipped, dead channels left out):

* ``typicality``: the median over frames of a frame's RMS z-score. Fresh demonstrations 0.4-0.7, re-rendered
  held-out ones up to 2.4, warped copies (``shift-split``) up to 6.3; noise 16, a white screen 16, grey 8.
* ``activity``: the RMS over channels of each channel's standard deviation over time. Every training,
  validation, test and held-out demonstration >= 0.22; exactly 0 when no frame differs from the first (grey,
  black, a frozen frame), whatever its colours.

Measured with the shipped grid checkpoint (docs/benchmarks.md, "Is it a demonstration?").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .batching import DEAD_STD

#: Above this typicality the video is unlike the training data: 1.6x the largest seen on any real split
#: (6.3, the warped test copies) and 2.6x the validation splits' largest (3.9); noise and white screens 16.
MAX_TYPICALITY = 10.0
#: Below this activity nothing in the video moves: a quarter of the smallest seen on any real video (0.22).
MIN_ACTIVITY = 0.05


@dataclass(frozen=True)
class InputCheck:
    """How much a feature sequence looks like the training demonstrations (see the module docstring)."""

    typicality: float
    activity: float

    @property
    def problem(self) -> str | None:
        """Why the input is no demonstration, or ``None`` when both numbers are in range."""
        if self.activity < MIN_ACTIVITY:
            return f"nothing moves in it (activity {self.activity:.3f} < {MIN_ACTIVITY})"
        if self.typicality > MAX_TYPICALITY:
            return (
                f"its features are far outside the training videos' (typicality {self.typicality:.1f} > "
                f"{MAX_TYPICALITY:g})"
            )
        return None


def check_input(features: np.ndarray, mean: np.ndarray, std: np.ndarray) -> InputCheck:
    """The :class:`InputCheck` of (D, T) ``features`` against per-channel training ``mean`` and ``std`` (D,).

    Raises:
        ValueError: if the shapes do not fit or the video has no frame.
    """
    if features.ndim != 2 or features.shape[1] == 0 or not features.shape[0] == mean.shape[0] == std.shape[0]:
        raise ValueError(
            f"features of shape {features.shape} do not fit statistics of {mean.shape[0]} channels"
        )
    live = std >= DEAD_STD
    z = (features[live] - mean[live, None]) / std[live, None]
    typicality = float(np.median(np.sqrt((z**2).mean(axis=0))))
    activity = float(np.sqrt((z.std(axis=1) ** 2).mean()))
    return InputCheck(round(typicality, 4), round(activity, 4))
