"""Programmed demonstrations that only the DMP tests learn from: circles that end where they start (a wipe,
start == goal) and a tilt about an axis and back (a pour, as quaternions). Sampled like
:func:`skills.demos.transport_demo`, at rest at both ends (minimum-jerk timing)."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robosubtask_env.interpolation import minimum_jerk
from skills.demos import demo_times, finite_vector
from skills.dmp_orientation import quat_from_rotvec, quat_multiply


def wipe_demo(
    center: ArrayLike, radius: float = 0.05, loops: int = 2, duration: float = 4.0, dt: float = 1e-3
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``loops`` horizontal circles of ``radius`` (m) through ``center``, beginning and ending there."""
    c = finite_vector(center, "center")
    if not (radius > 0 and int(loops) == loops and loops >= 1):
        raise ValueError(f"radius must be > 0 and loops an integer >= 1, got {radius!r}, {loops!r}")
    t = demo_times(duration, dt)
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
    q0 = finite_vector(start, "start", 4)
    q0 = q0 / np.linalg.norm(q0)
    a = finite_vector(axis, "axis")
    if np.linalg.norm(a) < 1e-9:
        raise ValueError("axis must be non-zero")
    t = demo_times(duration, dt)
    theta = float(angle) * np.sin(np.pi * minimum_jerk(t / duration)) ** 2
    rot = quat_from_rotvec(np.outer(theta, a / np.linalg.norm(a)))
    return t, quat_multiply(rot, np.broadcast_to(q0, rot.shape))
