"""Interpolating between two states: the minimum-jerk time profile and quaternion slerp (mink's ``SO3``).

The demonstrator and the skill library time their motions with :func:`minimum_jerk`; the scripted motions
and the demonstrator turn the hand with :func:`slerp`. This module is their one copy. Quaternions are
``(w, x, y, z)``, as in MuJoCo and mink.
"""

from __future__ import annotations

import numpy as np
from mink.lie import SO3
from numpy.typing import ArrayLike, NDArray

__all__ = ["minimum_jerk", "slerp"]


def minimum_jerk(u: ArrayLike) -> NDArray[np.float64]:
    """Minimum-jerk progress ``10 u^3 - 15 u^4 + 6 u^5`` for normalised time ``u`` (clipped to [0, 1]).

    It starts and ends at rest with a bell-shaped speed, as human reaching movements do.
    """
    u = np.clip(np.asarray(u, dtype=float), 0.0, 1.0)
    return u**3 * (10.0 - 15.0 * u + 6.0 * u**2)


def slerp(q0: ArrayLike, q1: ArrayLike, u: float) -> NDArray[np.float64]:
    """Unit quaternion a fraction ``u`` in [0, 1] of the way from ``q0`` to ``q1`` along the shortest arc."""
    start = SO3(wxyz=np.asarray(q0, dtype=float))
    return start.interpolate(SO3(wxyz=np.asarray(q1, dtype=float)), float(u)).wxyz
