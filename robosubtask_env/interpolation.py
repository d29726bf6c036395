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

#: How far past [0, 1] a slerp fraction may stray by floating-point rounding (it is then clipped).
U_ROUNDING = 1e-9


def minimum_jerk(u: ArrayLike) -> NDArray[np.float64]:
    """Minimum-jerk progress ``10 u^3 - 15 u^4 + 6 u^5`` for normalised time ``u`` (clipped to [0, 1]).

    It starts and ends at rest with a bell-shaped speed, as human reaching movements do.
    """
    u = np.clip(np.asarray(u, dtype=float), 0.0, 1.0)
    return u**3 * (10.0 - 15.0 * u + 6.0 * u**2)


def slerp(q0: ArrayLike, q1: ArrayLike, u: float) -> NDArray[np.float64]:
    """Unit quaternion a fraction ``u`` in [0, 1] of the way from ``q0`` to ``q1`` along the shortest arc.

    Raises:
        ValueError: for ``u`` outside [0, 1] by more than a rounding error.
    """
    u = float(u)
    if not -U_ROUNDING <= u <= 1.0 + U_ROUNDING:
        raise ValueError(f"slerp fraction must lie in [0, 1], got {u!r}")
    u = min(max(u, 0.0), 1.0)  # progress from minimum_jerk can land 2e-16 past 1, which mink refuses
    start = SO3(wxyz=np.asarray(q0, dtype=float))
    return start.interpolate(SO3(wxyz=np.asarray(q1, dtype=float)), u).wxyz
