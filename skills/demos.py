"""Programmed demonstration trajectories to learn DMPs from (deterministic, no data files needed).

Each generator returns ``(t, values)`` sampled every ``dt`` from 0 to ``duration`` inclusive, starting and
ending at rest (minimum-jerk timing), so a DMP fitted on it starts and stops smoothly:

- :func:`transport_demo`: start to goal along a straight line raised by a vertical arc (reach, move, give).
- :func:`wipe_demo`: circles in the table plane that end where they start (start == goal).
- :func:`tilt_demo`: an orientation that tilts about an axis and comes back (a pour), as quaternions.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from skills.dmp_orientation import quat_from_rotvec, quat_multiply

__all__ = ["minimum_jerk", "tilt_demo", "transport_demo", "wipe_demo"]


def _times(duration: float, dt: float) -> NDArray[np.float64]:
    if not (math.isfinite(duration) and duration > 0):
        raise ValueError(f"duration must be a positive finite number, got {duration!r}")
    if not (math.isfinite(dt) and 0 < dt <= duration / 2):
        raise ValueError(f"dt must be positive and at most duration / 2, got {dt!r}")
    return dt * np.arange(int(round(duration / dt)) + 1)


def _vector(value: ArrayLike, name: str, size: int = 3) -> NDArray[np.float64]:
    arr = np.asarray(value, dtype=float)
    if arr.shape != (size,) or not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be a finite vector of shape ({size},), got {arr.shape}")
    return arr


def minimum_jerk(u: ArrayLike) -> NDArray[np.float64]:
    """Minimum-jerk profile ``10 u^3 - 15 u^4 + 6 u^5`` on ``u`` in ``[0, 1]`` (clipped outside)."""
    u = np.clip(np.asarray(u, dtype=float), 0.0, 1.0)
    return u**3 * (10.0 - 15.0 * u + 6.0 * u**2)


def transport_demo(
    start: ArrayLike, goal: ArrayLike, lift: float = 0.1, duration: float = 2.0, dt: float = 1e-3
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Straight start-to-goal motion with a vertical arc of height ``lift`` (m) at mid-way."""
    x0, g = _vector(start, "start"), _vector(goal, "goal")
    t = _times(duration, dt)
    p = minimum_jerk(t / duration)
    x = x0 + np.outer(p, g - x0)
    x[:, 2] += float(lift) * np.sin(np.pi * p) ** 2
    return t, x


def wipe_demo(
    center: ArrayLike, radius: float = 0.05, loops: int = 2, duration: float = 4.0, dt: float = 1e-3
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``loops`` horizontal circles of ``radius`` (m) through ``center``, beginning and ending there."""
    c = _vector(center, "center")
    if not (radius > 0 and int(loops) == loops and loops >= 1):
        raise ValueError(f"radius must be > 0 and loops an integer >= 1, got {radius!r}, {loops!r}")
    t = _times(duration, dt)
    phi = 2.0 * np.pi * loops * minimum_jerk(t / duration)
    x = np.tile(c, (t.shape[0], 1))
    x[:, 0] += radius * np.sin(phi)
    x[:, 1] += radius * (1.0 - np.cos(phi))
    return t, x


def tilt_demo(
    start: ArrayLike,
    axis: ArrayLike = (1.0, 0.0, 0.0),
    angle: float = 1.6,
    duration: float = 4.0,
    dt: float = 1e-3,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Quaternions ``(w, x, y, z)`` tilting ``start`` by ``angle`` (rad) about world ``axis`` and back."""
    q0 = _vector(start, "start", 4)
    q0 = q0 / np.linalg.norm(q0)
    a = _vector(axis, "axis")
    if np.linalg.norm(a) < 1e-9:
        raise ValueError("axis must be non-zero")
    t = _times(duration, dt)
    theta = float(angle) * np.sin(np.pi * minimum_jerk(t / duration)) ** 2
    rot = quat_from_rotvec(np.outer(theta, a / np.linalg.norm(a)))
    return t, quat_multiply(rot, np.broadcast_to(q0, rot.shape))
