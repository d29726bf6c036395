"""Discrete DMP for orientations, in unit-quaternion form (needed by sub-tasks that turn the tool, e.g. pour).

Formulation: Ude et al. (2014)'s quaternion DMP with the Pastor/Hoffmann goal-shift term of
:mod:`skills.dmp`, so that a goal orientation equal to the start still performs the demonstrated rotation
(a pour that tilts and comes back) and a goal on the other side of the start does not mirror it. With the
angular velocity ``omega`` (world frame), ``eta = tau * omega`` and the rotation-vector error
``e(g, q) = 2 log(g * conj(q))``::

    tau * s'   = -alpha_s * s
    tau * eta' = K e(g, q) - D eta - K e(g, q0) s + K f(s)
    tau * q'   = 1/2 eta * q                 (integrated exactly over a step: q <- exp(h omega / 2) * q)

Quaternions are ``(w, x, y, z)``, MuJoCo's order. The demonstration's angular velocities, when not given,
come from the relative rotations of consecutive samples; accelerations by finite differences.
Errors are taken on the shortest arc (rotation angle <= pi).
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from skills.dmp_core import DMPBase, as_trajectory

__all__ = ["OrientationDMP", "quat_conjugate", "quat_from_rotvec", "quat_multiply", "quat_to_rotvec"]


def quat_multiply(a: ArrayLike, b: ArrayLike) -> NDArray[np.float64]:
    """Hamilton product ``a * b`` of ``(w, x, y, z)`` quaternions (broadcasts over leading axes)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.shape == b.shape == (4,):  # fast path for the integrator's single quaternions
        w1, x1, y1, z1 = a.tolist()
        w2, x2, y2, z2 = b.tolist()
        return np.array(
            [
                w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
                w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
                w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
            ]
        )
    aw, av = a[..., :1], a[..., 1:]
    bw, bv = b[..., :1], b[..., 1:]
    w = aw * bw - np.sum(av * bv, axis=-1, keepdims=True)
    v = aw * bv + bw * av + np.cross(av, bv)
    return np.concatenate([w, v], axis=-1)


def quat_conjugate(q: ArrayLike) -> NDArray[np.float64]:
    """Conjugate (the inverse of a unit quaternion)."""
    q = np.asarray(q, dtype=float)
    return np.concatenate([q[..., :1], -q[..., 1:]], axis=-1)


def quat_to_rotvec(q: ArrayLike) -> NDArray[np.float64]:
    """Rotation vector (axis times angle, angle in ``[0, pi]``) of a unit quaternion, ``2 log(q)``."""
    q = np.asarray(q, dtype=float)
    if q.shape == (4,):
        w, x, y, z = q.tolist() if q[0] >= 0 else (-q).tolist()
        n = math.sqrt(x * x + y * y + z * z)
        k = 2.0 / max(w, 1e-300) if n < 1e-8 else 2.0 * math.atan2(n, w) / n
        return np.array([k * x, k * y, k * z])
    q = np.where(q[..., :1] < 0, -q, q)
    w, v = q[..., :1], q[..., 1:]
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    small = n < 1e-8
    factor = np.where(small, 2.0 / np.maximum(w, 1e-300), 2.0 * np.arctan2(n, w) / np.where(small, 1.0, n))
    return factor * v


def quat_from_rotvec(r: ArrayLike) -> NDArray[np.float64]:
    """Unit quaternion of a rotation vector, ``exp(r / 2)``."""
    r = np.asarray(r, dtype=float)
    if r.shape == (3,):
        x, y, z = r.tolist()
        th = math.sqrt(x * x + y * y + z * z)
        k = 0.5 - th * th / 48.0 if th < 1e-8 else math.sin(th / 2.0) / th
        return np.array([math.cos(th / 2.0), k * x, k * y, k * z])
    theta = np.linalg.norm(r, axis=-1, keepdims=True)
    small = theta < 1e-8
    half_sinc = np.where(small, 0.5 - theta**2 / 48.0, np.sin(theta / 2.0) / np.where(small, 1.0, theta))
    return np.concatenate([np.cos(theta / 2.0), half_sinc * r], axis=-1)


def _unit_quaternions(values: ArrayLike, name: str) -> NDArray[np.float64]:
    q = np.asarray(values, dtype=float)
    norms = np.linalg.norm(q, axis=-1, keepdims=True)
    if np.any(norms < 1e-9):
        raise ValueError(f"{name} contains a zero quaternion")
    return q / norms


class OrientationDMP(DMPBase):
    """Quaternion DMP; same constructor arguments and API as :class:`skills.dmp.CartesianDMP`.

    :meth:`fit` takes quaternions of shape ``(n, 4)`` (and optionally angular velocities and accelerations
    of shape ``(n, 3)``); :meth:`rollout` returns ``(t, q, omega, omega_dot)``.
    """

    kind: ClassVar[str] = "OrientationDMP"

    def _check_demo(self, values: ArrayLike) -> NDArray[np.float64]:
        q = _unit_quaternions(as_trajectory(values, "quaternions", 4), "quaternions")
        signs = np.sign(np.sum(q[1:] * q[:-1], axis=1))
        signs[signs == 0] = 1.0
        q[1:] *= np.cumprod(signs)[:, None]
        return q

    def _check_point(self, value: ArrayLike, name: str) -> NDArray[np.float64]:
        q = np.asarray(value, dtype=float)
        if q.shape != (4,):
            raise ValueError(f"{name} must be a (w, x, y, z) quaternion of shape (4,), got {q.shape}")
        if not np.all(np.isfinite(q)):
            raise ValueError(f"{name} contains NaN or infinite values")
        return _unit_quaternions(q, name)

    def _error(self, goal: NDArray[np.float64], x: NDArray[np.float64]) -> NDArray[np.float64]:
        return quat_to_rotvec(quat_multiply(goal, quat_conjugate(x)))

    def _advance(self, x: NDArray[np.float64], xd: NDArray[np.float64], h: float) -> NDArray[np.float64]:
        q = quat_multiply(quat_from_rotvec(h * xd), x)
        return q / np.linalg.norm(q)

    def _velocities(self, times: NDArray[np.float64], x: NDArray[np.float64]) -> NDArray[np.float64]:
        steps = np.diff(times)
        mid_omega = quat_to_rotvec(quat_multiply(x[1:], quat_conjugate(x[:-1]))) / steps[:, None]
        mid_t = times[:-1] + steps / 2.0
        omega = np.empty((times.shape[0], 3))
        for axis in range(3):
            omega[:, axis] = np.interp(times, mid_t, mid_omega[:, axis])
        for end, (i, j) in ((0, (0, 1)), (-1, (-1, -2))):  # linear extrapolation to the end samples
            slope = (mid_omega[j] - mid_omega[i]) / (mid_t[j] - mid_t[i])
            omega[end] = mid_omega[i] + slope * (times[end] - mid_t[i])
        return omega
