"""Discrete DMP for orientations, in unit-quaternion form (needed by sub-tasks that turn the tool, e.g. pour).

Formulation: Ude et al. (2014)'s quaternion DMP with the Pastor/Hoffmann goal-shift term of
:mod:`skills.dmp`, so that a goal orientation equal to the start still performs the demonstrated rotation
(a pour that tilts and comes back) and a goal on the other side of the start does not mirror it. With the
angular velocity ``omega`` (world frame), ``eta = tau * omega`` and the rotation-vector error
``e(g, q) = 2 log(g * conj(q))``::

    tau * s'   = -alpha_s * s
    tau * eta' = K e(g, q) - D eta - K e(g, q0) s + K f(s)
    tau * q'   = 1/2 eta * q                 (integrated exactly over a step: q <- exp(h omega / 2) * q)

Quaternions are ``(w, x, y, z)``, MuJoCo's order; their products, conjugates, logarithms and exponentials are
MuJoCo's ``mju_*`` functions. The demonstration's angular velocities, when not given,
come from the relative rotations of consecutive samples; accelerations by finite differences.
Errors are taken on the shortest arc (rotation angle <= pi).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import ClassVar

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from skills.dmp_core import DMPBase, DMPState, SubSteps, as_trajectory

__all__ = ["OrientationDMP", "quat_conjugate", "quat_from_rotvec", "quat_multiply", "quat_to_rotvec"]


def _floats(values: ArrayLike) -> NDArray[np.float64]:
    return np.ascontiguousarray(values, dtype=float)  # MuJoCo's functions take contiguous float64 arrays


def _rowwise(function: Callable[..., None], size: int, *arrays: NDArray[np.float64]) -> NDArray[np.float64]:
    """Apply a MuJoCo ``mju_*(out, *rows)`` function to every row of the broadcast ``arrays``; ``size`` is
    the length of one result (4 for a quaternion, 3 for a rotation vector)."""
    if all(a.ndim == 1 for a in arrays):  # the integrator's single quaternions: no broadcasting
        out = np.empty(size)
        function(out, *arrays)
        return out
    lead = np.broadcast_shapes(*(a.shape[:-1] for a in arrays))
    rows = [
        np.ascontiguousarray(np.broadcast_to(a, (*lead, a.shape[-1]))).reshape(-1, a.shape[-1])
        for a in arrays
    ]
    out = np.empty((len(rows[0]), size))
    for i, row in enumerate(zip(*rows, strict=True)):
        function(out[i], *row)
    return out.reshape(*lead, size)


def quat_multiply(a: ArrayLike, b: ArrayLike) -> NDArray[np.float64]:
    """Hamilton product ``a * b`` of ``(w, x, y, z)`` quaternions (``mju_mulQuat``; broadcasts over leading
    axes)."""
    return _rowwise(mujoco.mju_mulQuat, 4, _floats(a), _floats(b))


def quat_conjugate(q: ArrayLike) -> NDArray[np.float64]:
    """Conjugate (the inverse of a unit quaternion; ``mju_negQuat``)."""
    return _rowwise(mujoco.mju_negQuat, 4, _floats(q))


def _log(out: NDArray[np.float64], q: NDArray[np.float64]) -> None:
    mujoco.mju_quat2Vel(out, q, 1.0)  # the rotation in unit time: axis times angle, the angle wrapped to pi


def quat_to_rotvec(q: ArrayLike) -> NDArray[np.float64]:
    """Rotation vector (axis times angle, angle in ``[0, pi]``) of a unit quaternion, ``2 log(q)``
    (``mju_quat2Vel`` over unit time)."""
    return _rowwise(_log, 3, _floats(q))


def _exp(out: NDArray[np.float64], r: NDArray[np.float64]) -> None:
    axis = r.copy()
    mujoco.mju_axisAngle2Quat(out, axis, mujoco.mju_normalize3(axis))


def quat_from_rotvec(r: ArrayLike) -> NDArray[np.float64]:
    """Unit quaternion of a rotation vector, ``exp(r / 2)`` (``mju_axisAngle2Quat``)."""
    return _rowwise(_exp, 4, _floats(r))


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

    def _substeps(self, state: DMPState, plan: SubSteps) -> DMPState:
        """:meth:`DMPBase._substeps` with the ``mju_*`` calls of :meth:`_error` and :meth:`_advance` on reused
        buffers and the tangent arithmetic on Python floats: the same operations in the same order (the same
        bits) without the per-call array round trips."""
        if self.goal_alpha is not None:  # the moving goal's filter: the generic loop
            return super()._substeps(state, plan)
        h, target = plan.h, _floats(plan.target)
        stiffness, damping, tau2 = self.stiffness, self.alpha * plan.tau, plan.tau**2
        error = self._error(target, state.start).tolist()
        vel, acc = state.xd.tolist(), state.xdd.tolist()
        x = _floats(state.x)
        inverse, relative, rotvec, axis, turn, moved = (np.empty(n) for n in (4, 4, 3, 3, 4, 4))
        for s, forcing in zip(plan.phases, plan.forcings):
            mujoco.mju_negQuat(inverse, x)
            mujoco.mju_mulQuat(relative, target, inverse)
            _log(rotvec, relative)
            for j, (e, f) in enumerate(zip(rotvec.tolist(), forcing.tolist())):
                acc[j] = (stiffness * (e - error[j] * s + f) - damping * vel[j]) / tau2
                vel[j] = vel[j] + h * acc[j]
                axis[j] = h * vel[j]
            mujoco.mju_axisAngle2Quat(turn, axis, mujoco.mju_normalize3(axis))
            mujoco.mju_mulQuat(moved, turn, x)
            x = moved / np.sqrt(moved.dot(moved))  # np.linalg.norm of a vector, without its checks
        return DMPState(state.t, x, np.array(vel), np.array(acc), state.s, state.start, plan.target)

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
