"""The machinery shared by the position and the orientation DMP: learning, integration, persistence.

A concrete DMP supplies three hooks: how to validate its points, the error ``g (-) x`` between a goal and a
point (a vector in the tangent space), and how to advance a point by a tangent velocity. Everything else,
the transformation system (Hoffmann et al. 2009 / Pastor et al. 2009 form, see :mod:`skills.dmp`), the
learning, the integrator and the file format, lives here once.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar, TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from robosubtask_io import write_text
from skills.dmp_basis import REGRESSIONS, PhaseBasis, positive

__all__ = ["DMPBase", "DMPState", "as_trajectory", "sample_times"]

_D = TypeVar("_D", bound="DMPBase")


def as_trajectory(values: ArrayLike, name: str, n_dims: int | None = None) -> NDArray[np.float64]:
    """Validate a ``(n_samples, n_dims)`` array of finite numbers with at least 3 samples."""
    arr = np.asarray(values, dtype=float)
    if arr.ndim != 2:
        raise ValueError(f"{name} must be a 2-D array (n_samples, n_dims), got shape {arr.shape}")
    if arr.shape[0] < 3:
        raise ValueError(f"{name} needs at least 3 samples, got {arr.shape[0]}")
    if n_dims is not None and arr.shape[1] != n_dims:
        raise ValueError(f"{name} has {arr.shape[1]} dimensions per sample, expected {n_dims}")
    if arr.shape[1] < 1:
        raise ValueError(f"{name} has no dimensions")
    if not np.all(np.isfinite(arr)):
        bad = int(np.argwhere(~np.isfinite(arr))[0, 0])
        raise ValueError(f"{name} contains NaN or infinite values (first at sample {bad})")
    return arr


def sample_times(t: float | ArrayLike, n_samples: int) -> NDArray[np.float64]:
    """Sample times (starting at 0) from a step ``dt`` or from an explicit strictly increasing array."""
    if np.ndim(t) == 0:
        return positive(t, "dt") * np.arange(n_samples, dtype=float)
    times = np.asarray(t, dtype=float)
    if times.ndim != 1 or times.shape[0] != n_samples:
        raise ValueError(f"times must have shape ({n_samples},) to match the samples, got {times.shape}")
    if not np.all(np.isfinite(times)):
        raise ValueError("times contain NaN or infinite values")
    if np.any(np.diff(times) <= 0):
        raise ValueError("times must be strictly increasing")
    return times - times[0]


@dataclass(frozen=True)
class DMPState:
    """A running DMP: time, point, tangent velocity and acceleration, phase, start and current goal."""

    t: float
    x: NDArray[np.float64]
    xd: NDArray[np.float64]
    xdd: NDArray[np.float64]
    s: float
    start: NDArray[np.float64]
    goal: NDArray[np.float64]


@dataclass(frozen=True)
class SubSteps:
    """What one :meth:`DMPBase.step` integrates: the goal target, each sub-step's phase and forcing term, the
    duration ``tau`` and the sub-step ``h``."""

    target: NDArray[np.float64]
    phases: list[float]
    forcings: list[NDArray[np.float64]]
    tau: float
    h: float


class DMPBase:
    """Transformation system, learning, integration and persistence; see :class:`skills.dmp.CartesianDMP`.

    Subclasses implement :meth:`_check_demo`, :meth:`_check_point`, :meth:`_error`, :meth:`_advance` and
    :meth:`_velocities`, and set :attr:`kind` (the ``"type"`` written by :meth:`to_dict`).
    """

    kind: ClassVar[str] = ""

    def __init__(
        self,
        n_basis: int = 30,
        alpha: float = 25.0,
        beta: float | None = None,
        alpha_s: float | None = None,
        regression: str = "ls",
        ridge: float = 1e-10,
        goal_alpha: float | None = None,
        integration_dt: float = 1e-3,
    ) -> None:
        self.alpha = positive(alpha, "alpha")
        self.beta = self.alpha / 4.0 if beta is None else positive(beta, "beta")
        self.basis = PhaseBasis(n_basis, self.alpha / 3.0 if alpha_s is None else alpha_s)
        if regression not in REGRESSIONS:
            raise ValueError(f"regression must be one of {REGRESSIONS}, got {regression!r}")
        self.regression = regression
        if not (math.isfinite(ridge) and ridge >= 0):
            raise ValueError(f"ridge must be a non-negative finite number, got {ridge!r}")
        self.ridge = float(ridge)
        self.goal_alpha = None if goal_alpha is None else positive(goal_alpha, "goal_alpha")
        self.integration_dt = positive(integration_dt, "integration_dt")
        self.weights: NDArray[np.float64] | None = None
        self.tau: float | None = None
        self.demo_start: NDArray[np.float64] | None = None
        self.demo_goal: NDArray[np.float64] | None = None

    # ------------------------------------------------------------------ hooks
    def _check_demo(self, values: ArrayLike) -> NDArray[np.float64]:
        raise NotImplementedError

    def _check_point(self, value: ArrayLike, name: str) -> NDArray[np.float64]:
        raise NotImplementedError

    def _error(self, goal: NDArray[np.float64], x: NDArray[np.float64]) -> NDArray[np.float64]:
        """``goal (-) x`` in the tangent space; ``x`` may be one point or a stack of points."""
        raise NotImplementedError

    def _advance(self, x: NDArray[np.float64], xd: NDArray[np.float64], h: float) -> NDArray[np.float64]:
        """The point reached from ``x`` moving with tangent velocity ``xd`` for ``h`` seconds."""
        raise NotImplementedError

    def _velocities(self, times: NDArray[np.float64], x: NDArray[np.float64]) -> NDArray[np.float64]:
        raise NotImplementedError

    # ------------------------------------------------------------------ properties
    @property
    def stiffness(self) -> float:
        """Spring constant ``K = alpha * beta``."""
        return self.alpha * self.beta

    @property
    def n_basis(self) -> int:
        return self.basis.n_basis

    @property
    def alpha_s(self) -> float:
        return self.basis.alpha_s

    @property
    def is_fitted(self) -> bool:
        return self.weights is not None

    def _require_fitted(self) -> NDArray[np.float64]:
        if self.weights is None:
            raise ValueError(f"the {self.kind} has not been fitted: call fit() or from_dict() first")
        return self.weights

    # ------------------------------------------------------------------ learning
    def fit(
        self: _D,
        t: float | ArrayLike,
        values: ArrayLike,
        velocities: ArrayLike | None = None,
        accelerations: ArrayLike | None = None,
    ) -> _D:
        """Learn the weights from one demonstration.

        Args:
            t: the sample step ``dt`` (float) or the sample times, shape ``(n,)``, strictly increasing.
            values: the demonstrated points, shape ``(n, dims)``, ``n >= 3``.
            velocities, accelerations: optional tangent derivatives, shape ``(n, tangent_dims)``; estimated
                by second-order finite differences when omitted.

        Returns:
            ``self``; the demonstration's start, goal and duration become the defaults of :meth:`rollout`.
        """
        x = self._check_demo(values)
        times = sample_times(t, x.shape[0])
        vel = self._velocities(times, x) if velocities is None else as_trajectory(velocities, "velocities")
        tangent = vel.shape[1]
        if vel.shape[0] != x.shape[0]:
            raise ValueError(f"velocities have {vel.shape[0]} samples, the demonstration {x.shape[0]}")
        if accelerations is None:
            acc = np.gradient(vel, times, axis=0, edge_order=2)
        else:
            acc = as_trajectory(accelerations, "accelerations", tangent)
            if acc.shape[0] != x.shape[0]:
                raise ValueError(f"accelerations have {acc.shape[0]} samples, the demonstration {x.shape[0]}")
        tau = float(times[-1])
        x0, g = x[0], x[-1]
        err = self._error(g, x)
        if vel.shape[1] != err.shape[1]:
            raise ValueError(f"velocities have {vel.shape[1]} dimensions per sample, expected {err.shape[1]}")
        s = self.basis.phase(times, tau)
        targets = (
            (tau**2 * acc + self.alpha * tau * vel) / self.stiffness - err + np.outer(s, self._error(g, x0))
        )
        self.weights = self.basis.fit(s, targets, self.regression, self.ridge)
        self.tau, self.demo_start, self.demo_goal = tau, x0.copy(), g.copy()
        return self

    # ------------------------------------------------------------------ execution
    def acceleration(
        self,
        x: NDArray[np.float64],
        xd: NDArray[np.float64],
        s: float,
        start: NDArray[np.float64],
        goal: NDArray[np.float64],
        tau: float,
    ) -> NDArray[np.float64]:
        """Tangent acceleration of the transformation system at point ``x``, velocity ``xd``, phase ``s``."""
        forcing = self.basis.forcing(s, self._require_fitted())
        return self._acceleration(x, xd, s, self._error(goal, start), forcing, goal, tau)

    def _acceleration(
        self,
        x: NDArray[np.float64],
        xd: NDArray[np.float64],
        s: float,
        start_error: NDArray[np.float64],
        forcing: NDArray[np.float64],
        goal: NDArray[np.float64],
        tau: float,
    ) -> NDArray[np.float64]:
        """:meth:`acceleration` from its parts: ``start_error = goal (-) start`` and the forcing term at ``s``."""
        drive = self.stiffness * (self._error(goal, x) - start_error * s + forcing)
        return (drive - self.alpha * tau * xd) / tau**2

    def initial_state(
        self, start: ArrayLike, goal: ArrayLike, velocity: ArrayLike | None = None, tau: float | None = None
    ) -> DMPState:
        """State at ``t = 0`` of a motion from ``start`` to ``goal``, at rest unless ``velocity`` is given."""
        weights = self._require_fitted()
        x0 = self._check_point(start, "start")
        g = self._check_point(goal, "goal")
        tau = positive(self.tau if tau is None else tau, "tau")
        xd = np.zeros(weights.shape[1])
        if velocity is not None:
            xd = np.asarray(velocity, dtype=float)
            if xd.shape != (weights.shape[1],) or not np.all(np.isfinite(xd)):
                raise ValueError(f"velocity must be a finite vector of shape ({weights.shape[1]},)")
        return DMPState(0.0, x0, xd, self.acceleration(x0, xd, 1.0, x0, g, tau), 1.0, x0, g)

    def step(
        self, state: DMPState, dt: float, goal: ArrayLike | None = None, tau: float | None = None
    ) -> DMPState:
        """Advance ``state`` by ``dt`` seconds (semi-implicit Euler, sub-stepped at ``integration_dt``).

        Args:
            state: the current state (from :meth:`initial_state` or a previous call).
            dt: time to advance, > 0 (e.g. one control period).
            goal: new goal target (may move between calls, e.g. while servoing); ``None`` keeps the goal.
            tau: duration of the motion; ``None`` means the demonstration's duration.
        """
        dt = positive(dt, "dt")
        tau = positive(self.tau if tau is None else tau, "tau")
        target = state.goal if goal is None else self._check_point(goal, "goal")
        n_sub = max(1, math.ceil(dt / self.integration_dt - 1e-9))
        h = dt / n_sub
        decay = math.exp(-self.alpha_s * h / tau)
        s = state.s
        # The phase of every sub-step is known in advance, so the basis is evaluated for all of them at once
        # (the same numbers as one sub-step at a time, to the last bit); so are the forcing terms.
        phases = np.empty(n_sub)
        for i in range(n_sub):
            phases[i] = s
            s *= decay
        forcings = [row @ self._require_fitted() for row in self.basis.features(phases)]
        end = self._substeps(state, SubSteps(target, phases.tolist(), forcings, tau, h))
        return DMPState(state.t + dt, end.x, end.xd, end.xdd, s, state.start, end.goal)

    def _substeps(self, state: DMPState, plan: SubSteps) -> DMPState:
        """The semi-implicit Euler sub-steps of :meth:`step` from ``state``: the state after the last one (its
        ``x``, ``xd``, ``xdd`` and ``goal``; time and phase are the caller's). A subclass may run the same
        arithmetic faster."""
        target, tau, h = plan.target, plan.tau, plan.h
        x, xd, xdd, g, start = state.x, state.xd, state.xdd, state.goal, state.start
        start_error = self._error(target, start) if self.goal_alpha is None else None
        for s, forcing in zip(plan.phases, plan.forcings):
            if start_error is None:
                g = self._advance(g, self._error(target, g), h * self.goal_alpha / tau)
                error = self._error(g, start)
            else:
                g, error = target, start_error
            xdd = self._acceleration(x, xd, s, error, forcing, g, tau)
            xd = xd + h * xdd
            x = self._advance(x, xd, h)
        return DMPState(state.t, x, xd, xdd, state.s, start, g)

    def rollout(
        self,
        start: ArrayLike | None = None,
        goal: ArrayLike | None = None,
        tau: float | None = None,
        dt: float = 1e-3,
        duration: float | None = None,
        start_velocity: ArrayLike | None = None,
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Integrate the DMP open loop from ``start`` to ``goal``.

        Args:
            start, goal: new start and goal (default: the demonstration's).
            tau: movement duration (default: the demonstration's); it scales the timing, not the shape.
            dt: output and integration step.
            duration: how long to integrate (default ``tau``).
            start_velocity: initial tangent velocity (default: at rest).

        Returns:
            ``(t, x, xd, xdd)``: times from 0 in steps of ``dt``, the points and their tangent derivatives.
        """
        self._require_fitted()
        tau = positive(self.tau if tau is None else tau, "tau")
        dt = positive(dt, "dt")
        duration = positive(tau if duration is None else duration, "duration")
        state = self.initial_state(
            self.demo_start if start is None else start,
            self.demo_goal if goal is None else goal,
            start_velocity,
            tau,
        )
        n = int(round(duration / dt)) + 1
        xs = np.empty((n, state.x.shape[0]))
        xds, xdds = np.empty((n, state.xd.shape[0])), np.empty((n, state.xd.shape[0]))
        xs[0], xds[0], xdds[0] = state.x, state.xd, state.xdd
        for i in range(1, n):
            state = self.step(state, dt, tau=tau)
            xs[i], xds[i], xdds[i] = state.x, state.xd, state.xdd
        return dt * np.arange(n), xs, xds, xdds

    # ------------------------------------------------------------------ persistence
    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable description: hyper-parameters, weights, demonstration start, goal, duration."""
        weights = self._require_fitted()
        return {
            "type": self.kind,
            "version": 1,
            "n_basis": self.n_basis,
            "alpha": self.alpha,
            "beta": self.beta,
            "alpha_s": self.alpha_s,
            "regression": self.regression,
            "ridge": self.ridge,
            "goal_alpha": self.goal_alpha,
            "integration_dt": self.integration_dt,
            "tau": self.tau,
            "demo_start": self.demo_start.tolist(),  # type: ignore[union-attr]
            "demo_goal": self.demo_goal.tolist(),  # type: ignore[union-attr]
            "weights": weights.tolist(),
        }

    def _load_fitted(self, data: dict[str, Any]) -> None:
        weights = np.asarray(data["weights"], dtype=float)
        if weights.ndim != 2 or weights.shape[0] != self.n_basis or not np.all(np.isfinite(weights)):
            raise ValueError(
                f"weights must be a finite ({self.n_basis}, dims) array, got shape {weights.shape}"
            )
        self.weights = weights
        self.tau = positive(data["tau"], "tau")
        self.demo_start = self._check_point(data["demo_start"], "demo_start")
        self.demo_goal = self._check_point(data["demo_goal"], "demo_goal")

    @classmethod
    def from_dict(cls: type[_D], data: dict[str, Any]) -> _D:
        """Inverse of :meth:`to_dict`; raises ``ValueError`` naming a wrong type or a missing field."""
        if not isinstance(data, dict) or data.get("type") != cls.kind:
            found = data.get("type") if isinstance(data, dict) else type(data).__name__
            raise ValueError(f"not a {cls.kind} description (type={found!r})")
        required = ("n_basis", "alpha", "beta", "alpha_s", "tau", "demo_start", "demo_goal", "weights")
        missing = [key for key in required if key not in data]
        if missing:
            raise ValueError(f"{cls.kind} description lacks {', '.join(missing)}")
        dmp = cls(
            n_basis=data["n_basis"],
            alpha=data["alpha"],
            beta=data["beta"],
            alpha_s=data["alpha_s"],
            regression=data.get("regression", "ls"),
            ridge=data.get("ridge", 1e-10),
            goal_alpha=data.get("goal_alpha"),
            integration_dt=data.get("integration_dt", 1e-3),
        )
        dmp._load_fitted(data)
        return dmp

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write :meth:`to_dict` as JSON atomically (temporary file in the same folder, then rename)."""
        target = Path(path)
        if not target.parent.is_dir():
            raise FileNotFoundError(f"folder for the DMP file does not exist: {target.parent}")
        return write_text(target, json.dumps(self.to_dict(), indent=1))

    @classmethod
    def load(cls: type[_D], path: str | os.PathLike[str]) -> _D:
        """Read a file written by :meth:`save`."""
        source = Path(path)
        if not source.is_file():
            raise FileNotFoundError(f"DMP file not found: {source}")
        try:
            data = json.loads(source.read_text(encoding="utf-8"))
        except json.JSONDecodeError as exc:
            raise ValueError(f"{source} is not valid JSON: {exc}") from exc
        return cls.from_dict(data)
