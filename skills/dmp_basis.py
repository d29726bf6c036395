"""Canonical phase and normalised Gaussian basis functions of a discrete DMP, with weight regression."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["REGRESSIONS", "PhaseBasis", "positive"]

#: Regression methods accepted by :meth:`PhaseBasis.fit`.
REGRESSIONS: tuple[str, ...] = ("ls", "lwr")


def positive(value: object, name: str) -> float:
    """``value`` as a float if it is a positive finite number, else a ValueError naming ``name``."""
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a positive finite number, got {value!r}") from None
    if not (math.isfinite(number) and number > 0):
        raise ValueError(f"{name} must be a positive finite number, got {value!r}")
    return number


class PhaseBasis:
    """Canonical phase ``tau s' = -alpha_s s`` and normalised Gaussian basis functions on it.

    The ``n_basis`` centres are spaced evenly in *time* over the demonstration (``c_i = exp(-alpha_s i /
    (n - 1))``) and their widths are chosen so that neighbouring Gaussians cross at ``exp(-1/2)``.
    """

    def __init__(self, n_basis: int, alpha_s: float) -> None:
        if isinstance(n_basis, bool) or int(n_basis) != n_basis or n_basis < 2:
            raise ValueError(f"n_basis must be an integer >= 2, got {n_basis!r}")
        self.n_basis = int(n_basis)
        self.alpha_s = positive(alpha_s, "alpha_s")
        self.centers = np.exp(-self.alpha_s * np.linspace(0.0, 1.0, self.n_basis))
        gaps = -np.diff(self.centers)
        self.widths = 0.5 / np.append(gaps, gaps[-1]) ** 2

    def phase(self, t: ArrayLike, tau: float) -> NDArray[np.float64]:
        """Closed-form phase ``s(t) = exp(-alpha_s t / tau)``."""
        return np.exp(-self.alpha_s * np.asarray(t, dtype=float) / tau)

    def _psi(self, s: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.exp(-self.widths * (s[:, None] - self.centers[None, :]) ** 2)

    def features(self, s: ArrayLike) -> NDArray[np.float64]:
        """Regressors ``s psi_i(s) / sum_j psi_j(s)``, shape ``(len(s), n_basis)``."""
        s = np.atleast_1d(np.asarray(s, dtype=float))
        psi = self._psi(s)
        return s[:, None] * psi / np.maximum(psi.sum(axis=1, keepdims=True), 1e-300)

    def forcing(self, s: float, weights: NDArray[np.float64]) -> NDArray[np.float64]:
        """Forcing term ``f(s)`` for weights of shape ``(n_basis, n_dims)``."""
        return (self.features(s) @ weights)[0]

    def fit(
        self, s: NDArray[np.float64], targets: NDArray[np.float64], regression: str, ridge: float
    ) -> NDArray[np.float64]:
        """Weights ``(n_basis, n_dims)`` making ``f(s_k)`` approximate ``targets[k]``.

        ``"ls"``: global least squares with a Tikhonov term ``ridge * mean(diag(Phi^T Phi))``.
        ``"lwr"``: Schaal's locally weighted regression, one independent weight per basis function.
        """
        if regression == "ls":
            phi = self.features(s)
            gram = phi.T @ phi
            scale = ridge * max(float(np.trace(gram)) / self.n_basis, 1e-300)
            return np.linalg.solve(gram + scale * np.eye(self.n_basis), phi.T @ targets)
        if regression == "lwr":
            psi = self._psi(s)
            num = (psi * s[:, None]).T @ targets
            den = (psi * (s**2)[:, None]).sum(axis=0)
            return num / np.maximum(den, 1e-300)[:, None]
        raise ValueError(f"regression must be one of {REGRESSIONS}, got {regression!r}")
