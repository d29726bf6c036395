"""The programmed demonstration the transport skills learn their DMP from (deterministic, no data files).

:func:`transport_demo` returns ``(t, values)`` sampled every ``dt`` from 0 to ``duration`` inclusive: start to
goal along a straight line raised by a vertical arc (reach, move, give), starting and ending at rest
(:func:`~robosubtask_env.interpolation.minimum_jerk` timing), so a DMP fitted on it starts and stops smoothly.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robosubtask_env.interpolation import minimum_jerk

__all__ = ["demo_times", "finite_vector", "minimum_jerk", "transport_demo"]


def demo_times(duration: float, dt: float) -> NDArray[np.float64]:
    """Sample times ``0, dt, ..., duration`` of a programmed demonstration.

    Raises:
        ValueError: for a duration that is not positive and finite, or a ``dt`` outside (0, duration / 2].
    """
    if not (math.isfinite(duration) and duration > 0):
        raise ValueError(f"duration must be a positive finite number, got {duration!r}")
    if not (math.isfinite(dt) and 0 < dt <= duration / 2):
        raise ValueError(f"dt must be positive and at most duration / 2, got {dt!r}")
    return dt * np.arange(int(round(duration / dt)) + 1)


def finite_vector(value: ArrayLike, name: str, size: int = 3) -> NDArray[np.float64]:
    """``value`` as a float vector of shape ``(size,)``.

    Raises:
        ValueError: naming ``name``, for another shape or a value that is not finite.
    """
    arr = np.asarray(value, dtype=float)
    if arr.shape != (size,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be a finite vector of shape ({size},), got {arr.shape}")
    return arr


def transport_demo(
    start: ArrayLike, goal: ArrayLike, lift: float = 0.1, duration: float = 2.0, dt: float = 1e-3
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Straight start-to-goal motion with a vertical arc of height ``lift`` (m) at mid-way."""
    x0, g = finite_vector(start, "start"), finite_vector(goal, "goal")
    t = demo_times(duration, dt)
    p = minimum_jerk(t / duration)
    x = x0 + np.outer(p, g - x0)
    x[:, 2] += float(lift) * np.sin(np.pi * p) ** 2
    return t, x
