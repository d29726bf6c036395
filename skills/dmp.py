"""Discrete dynamic movement primitive (DMP) in Cartesian position space.

Formulation: the modified DMP of Hoffmann et al. (2009) and Pastor et al. (2009), in which the learnt
forcing term is scaled by the phase only, never by the demonstrated displacement ``g - x0``. With the
scaled velocity ``v = tau * xd`` and the phase ``s``::

    tau * s' = -alpha_s * s                                   (canonical system, s(0) = 1)
    tau * v' = K (g - x) - D v - K (g - x0) s + K f(s)        (transformation system)
    tau * x' = v
    f(s)     = s * sum_i w_i psi_i(s) / sum_i psi_i(s),   psi_i(s) = exp(-h_i (s - c_i)^2)

with ``D = alpha`` and ``K = alpha * beta`` (critically damped for ``beta = alpha / 4``). In the
issue's notation this is ``tau v' = alpha (beta (g - x) - v) + F`` with the forcing
``F = K (f(s) - (g - x0) s)``, i.e. ``tau^2 xdd = alpha (beta (g - x) - tau xd) + F``.

Why this form: Ijspeert's original DMP multiplies ``f`` by ``(g - x0)``, so a motion whose goal equals its
start collapses to nothing and a goal moved across the start mirrors the shape. Here ``f`` is a pure shape
term: with ``g == x0`` the demonstrated excursion is still executed, and moving the goal adds a smooth,
shape-preserving offset instead of a reflection. The term ``-K (g - x0) s`` cancels the initial jump of the
spring ``K (g - x)`` so the motion starts smoothly.

The weights are learnt from one demonstration by regression of the forcing-term target::

    f_target(t) = (tau^2 xdd + D tau xd) / K - (g - x) + (g - x0) s

either by global (ridge) least squares or by Schaal's locally weighted regression. The system is
integrated by semi-implicit Euler (velocity first, then position) at ``integration_dt`` (1 ms by default).
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from skills.dmp_core import DMPBase, DMPState, SubSteps, as_trajectory

__all__ = ["CartesianDMP"]


class CartesianDMP(DMPBase):
    """Discrete DMP for an ``n``-dimensional position (3 for a Cartesian end-effector position).

    The dimension is set by the demonstration given to :meth:`fit`. The API (:meth:`fit`, :meth:`rollout`,
    :meth:`step`, :meth:`to_dict`, :meth:`from_dict`, :meth:`save`, :meth:`load`) is documented on
    :class:`skills.dmp_core.DMPBase`.

    Args:
        n_basis: number of Gaussian basis functions per dimension.
        alpha: damping ``D`` of the transformation system.
        beta: stiffness factor, ``K = alpha * beta``; ``None`` means ``alpha / 4`` (critical damping).
        alpha_s: decay of the canonical phase; ``None`` means ``alpha / 3`` (``s(tau)`` about 2.4e-4).
        regression: ``"ls"`` (ridge least squares, the most accurate) or ``"lwr"`` (locally weighted).
        ridge: relative Tikhonov factor for ``"ls"``.
        goal_alpha: if set, the goal used by :meth:`step` follows a moved target through the first-order
            filter ``tau g' = goal_alpha (g_target - g)`` instead of jumping (useful while servoing).
        integration_dt: largest internal Euler step; a longer :meth:`step` is subdivided.
    """

    kind: ClassVar[str] = "CartesianDMP"

    @property
    def n_dims(self) -> int:
        """Dimension of the learnt motion."""
        return int(self._require_fitted().shape[1])

    def _check_demo(self, values: ArrayLike) -> NDArray[np.float64]:
        return as_trajectory(values, "positions")

    def _check_point(self, value: ArrayLike, name: str) -> NDArray[np.float64]:
        arr = np.asarray(value, dtype=float)
        if arr.shape != (self.n_dims,):
            raise ValueError(f"{name} must have shape ({self.n_dims},), got {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{name} contains NaN or infinite values")
        return arr.copy()

    def _error(self, goal: NDArray[np.float64], x: NDArray[np.float64]) -> NDArray[np.float64]:
        return goal - x

    def _advance(self, x: NDArray[np.float64], xd: NDArray[np.float64], h: float) -> NDArray[np.float64]:
        return x + h * xd

    def _velocities(self, times: NDArray[np.float64], x: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.gradient(x, times, axis=0, edge_order=2)

    def _substeps(self, state: DMPState, plan: SubSteps) -> DMPState:
        """:meth:`DMPBase._substeps` on Python floats, one coordinate at a time: the same IEEE operations in the
        same order as the array code (so the same bits), without numpy's per-call cost on 3-vectors."""
        if self.goal_alpha is not None:  # the moving goal's filter: the generic loop
            return super()._substeps(state, plan)
        h, target = plan.h, plan.target
        stiffness, damping, tau2 = self.stiffness, self.alpha * plan.tau, plan.tau**2
        goal, error = target.tolist(), (target - state.start).tolist()
        pos, vel, acc = state.x.tolist(), state.xd.tolist(), state.xdd.tolist()
        for s, forcing in zip(plan.phases, plan.forcings):
            for j, f in enumerate(forcing.tolist()):
                acc[j] = (stiffness * (goal[j] - pos[j] - error[j] * s + f) - damping * vel[j]) / tau2
                vel[j] = vel[j] + h * acc[j]
                pos[j] = pos[j] + h * vel[j]
        return DMPState(state.t, np.array(pos), np.array(vel), np.array(acc), state.s, state.start, target)
