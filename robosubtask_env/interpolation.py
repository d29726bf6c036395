"""Interpolating between two states: the minimum-jerk time profile and quaternion slerp (MuJoCo's ``mju_*``).

The demonstrator and the skill library time their motions with :func:`minimum_jerk`; the scripted motions
and the demonstrator turn the hand with :func:`slerp`. This module is their one copy. Quaternions are
``(w, x, y, z)``, as in MuJoCo and mink. :func:`slerp` is mink's ``SO3.interpolate`` step for step (the same
``mju_*`` calls, the same results to the last bit) without building ``SO3`` objects: the demonstrator calls it
at every physics step and the transport at every path point, where the objects cost three quarters of its time.
:class:`Turn` is a slerp whose two ends are fixed: the rotation between them is computed once (the
demonstrator's hand segments), the same numbers as :func:`slerp` at every fraction.
"""

from __future__ import annotations

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["Turn", "minimum_jerk", "slerp"]

#: How far past [0, 1] a slerp fraction may stray by floating-point rounding (it is then clipped).
U_ROUNDING = 1e-9
#: Rotations smaller than this (rad / 2, float64) count as none (mink's ``get_epsilon``).
SMALL_ANGLE = 1e-10


def minimum_jerk(u: ArrayLike) -> NDArray[np.float64]:
    """Minimum-jerk progress ``10 u^3 - 15 u^4 + 6 u^5`` for normalised time ``u`` (clipped to [0, 1]).

    It starts and ends at rest with a bell-shaped speed, as human reaching movements do.
    """
    # One number (the demonstrator, at every physics step): no array round trip, numpy's scalar arithmetic's bits.
    if isinstance(u, float):
        u = min(max(u, 0.0), 1.0)
        return np.float64(u**3 * (10.0 - 15.0 * u + 6.0 * u**2))
    u = np.clip(np.asarray(u, dtype=float), 0.0, 1.0)
    return u**3 * (10.0 - 15.0 * u + 6.0 * u**2)


class Turn:
    """The shortest-arc rotation from ``q0`` to ``q1``, prepared once; ``turn(u)`` is ``slerp(q0, q1, u)``."""

    def __init__(self, q0: ArrayLike, q1: ArrayLike) -> None:
        self.start = np.array(q0, dtype=float)
        relative = np.empty(4)
        inverse = np.empty(4)
        mujoco.mju_negQuat(inverse, self.start)
        mujoco.mju_mulQuat(relative, inverse, np.asarray(q1, dtype=float))
        relative *= np.sign(relative[0])  # the shortest arc
        axis = relative[1:]
        half_sin = mujoco.mju_normalize3(axis)
        self.rotvec = np.zeros(3) if half_sin < SMALL_ANGLE else 2 * np.arctan2(half_sin, relative[0]) * axis

    def __call__(self, u: float) -> NDArray[np.float64]:
        """Unit quaternion a fraction ``u`` in [0, 1] of the way (ValueError outside it beyond rounding)."""
        u = float(u)
        if not -U_ROUNDING <= u <= 1.0 + U_ROUNDING:
            raise ValueError(f"slerp fraction must lie in [0, 1], got {u!r}")
        u = min(max(u, 0.0), 1.0)  # progress from minimum_jerk can land 2e-16 past 1
        step_axis = u * self.rotvec
        angle = mujoco.mju_normalize3(step_axis)
        step = np.empty(4)
        mujoco.mju_axisAngle2Quat(step, step_axis, angle)
        out = np.empty(4)
        mujoco.mju_mulQuat(out, self.start, step)
        return out


def slerp(q0: ArrayLike, q1: ArrayLike, u: float) -> NDArray[np.float64]:
    """Unit quaternion a fraction ``u`` in [0, 1] of the way from ``q0`` to ``q1`` along the shortest arc.

    Raises:
        ValueError: for ``u`` outside [0, 1] by more than a rounding error.
    """
    return Turn(q0, q1)(u)
