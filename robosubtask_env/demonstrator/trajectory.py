"""Hand trajectories: labelled segments with minimum-jerk timing along smooth paths through via-points.

Each :class:`Segment` moves the hand from one :class:`HandPose` to the next in ``duration`` seconds. The path is
a cubic spline through the segment's via-points (parameterised by chord length) and the progress along it
follows the minimum-jerk profile ``10 s^3 - 15 s^4 + 6 s^5``, so the hand starts and stops at rest with a
bell-shaped speed profile, as human reaching movements do. Orientation is slerped and the finger closure
interpolated with the same profile. A segment whose start and end coincide is a pause.
"""

from __future__ import annotations

from bisect import bisect_right
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from robosubtask_env.interpolation import Turn, minimum_jerk
from robosubtask_env.subtasks import SUBTASKS


class NaturalSpline:
    """Natural cubic spline through ``points`` (N, 3) at increasing ``knots`` (N,), N >= 3."""

    def __init__(self, knots: np.ndarray, points: np.ndarray) -> None:
        self.knots = np.asarray(knots, dtype=float)
        self.points = np.asarray(points, dtype=float)
        h = np.diff(self.knots)
        n = len(self.knots)
        # Second derivatives m: zero at both ends, a tridiagonal system inside.
        a = np.zeros((n, n))
        rhs = np.zeros((n, self.points.shape[1]))
        a[0, 0] = a[-1, -1] = 1.0
        for i in range(1, n - 1):
            a[i, i - 1], a[i, i], a[i, i + 1] = h[i - 1], 2 * (h[i - 1] + h[i]), h[i]
            rhs[i] = 6 * (
                (self.points[i + 1] - self.points[i]) / h[i]
                - (self.points[i] - self.points[i - 1]) / h[i - 1]
            )
        self.m = np.linalg.solve(a, rhs)
        self.h = h
        # Evaluated at every physics step of a demonstration: Python floats, the array formula's operations in
        # its order (the same bits), and knots searched with bisect (the same index as np.searchsorted).
        self._knots, self._h = self.knots.tolist(), h.tolist()
        self._points, self._m = self.points.tolist(), self.m.tolist()

    def __call__(self, x: float) -> np.ndarray:
        i = min(max(bisect_right(self._knots, x) - 1, 0), len(self._h) - 1)
        h, t0, t1 = self._h[i], self._knots[i], self._knots[i + 1]
        a, b = (t1 - x) / h, (x - t0) / h
        ca, cb, h2 = a**3 - a, b**3 - b, h**2
        p0, p1, m0, m1 = self._points[i], self._points[i + 1], self._m[i], self._m[i + 1]
        return np.array(
            [a * p0[j] + b * p1[j] + (ca * m0[j] + cb * m1[j]) * h2 / 6.0 for j in range(len(p0))]
        )


@dataclass(frozen=True)
class HandPose:
    """Pose of the hand's grasp frame: world position (m), quaternion (w, x, y, z), finger closure 0..1."""

    pos: np.ndarray
    quat: np.ndarray
    grip: float = 0.0

    def moved(self, pos: np.ndarray | None = None, quat: np.ndarray | None = None, grip: float | None = None):
        """A copy with some fields replaced."""
        return HandPose(
            pos=np.asarray(self.pos if pos is None else pos, dtype=float),
            quat=np.asarray(self.quat if quat is None else quat, dtype=float),
            grip=self.grip if grip is None else float(grip),
        )


@dataclass(frozen=True)
class Event:
    """Something the demonstrator does at the end of a segment: ``attach``, ``release`` or ``handover``."""

    kind: str
    role: str


@dataclass
class Segment:
    """One movement of the hand, with the sub-task label of every frame it covers.

    Attributes:
        label: a sub-task of :data:`~robosubtask_env.subtasks.SUBTASKS`.
        start, end: hand poses at the beginning and end.
        duration: seconds (> 0).
        vias: (K, 3) intermediate positions the path passes through (may be empty).
        events: applied once, when the segment ends.
        radius: radius (m) of what the fingers close around during this segment (for finger posing).
    """

    label: str
    start: HandPose
    end: HandPose
    duration: float
    vias: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    events: tuple[Event, ...] = ()
    radius: float = 0.03

    def __post_init__(self) -> None:
        if self.label not in SUBTASKS:
            raise ValueError(f"segment label {self.label!r} is not a sub-task; known: {', '.join(SUBTASKS)}")
        if not self.duration > 0:
            raise ValueError(f"segment {self.label}: duration must be positive, got {self.duration}")
        points = np.vstack([self.start.pos, np.asarray(self.vias, dtype=float).reshape(-1, 3), self.end.pos])
        chords = np.linalg.norm(np.diff(points, axis=0), axis=1)
        keep = np.concatenate([[True], chords > 1e-6])
        points = points[keep]
        self._length = float(chords.sum())
        if len(points) < 3:
            self._spline = None
        else:
            knots = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
            self._length = float(knots[-1])
            self._spline = NaturalSpline(knots, points)
        self._turn = Turn(self.start.quat, self.end.quat)
        self._move = self.end.pos - self.start.pos  # pose(): the same differences, computed once
        self._close = self.end.grip - self.start.grip

    @property
    def path_length(self) -> float:
        return self._length

    def pose(self, t: float) -> HandPose:
        """Hand pose ``t`` seconds after the segment started (clamped to the segment)."""
        u = float(minimum_jerk(t / self.duration))
        if self._spline is None:
            pos = self.start.pos + u * self._move
        else:
            pos = self._spline(u * self._length)
        quat = self._turn(u)
        grip = self.start.grip + u * self._close
        return HandPose(pos=np.asarray(pos, dtype=float), quat=quat, grip=float(grip))


class Trajectory:
    """A whole demonstration: consecutive segments, each starting where the previous one ended."""

    def __init__(self, segments: Sequence[Segment]) -> None:
        if not segments:
            raise ValueError("a trajectory needs at least one segment")
        self.segments = list(segments)
        self.starts = np.concatenate([[0.0], np.cumsum([s.duration for s in self.segments])])
        self._starts = self.starts.tolist()  # searched with bisect at every physics step of a demonstration

    @property
    def duration(self) -> float:
        return float(self.starts[-1])

    def segment_index(self, t: float) -> int:
        """Index of the segment active at time ``t`` (the last one after the end)."""
        i = bisect_right(self._starts, t) - 1
        return min(max(i, 0), len(self.segments) - 1)

    def pose(self, t: float) -> HandPose:
        i = self.segment_index(t)
        return self.segments[i].pose(t - self.starts[i])

    def label(self, t: float) -> str:
        return self.segments[self.segment_index(t)].label

    def frame_labels(self, fps: float) -> list[str]:
        """One label per video frame; frame ``k`` shows the scene at time ``k / fps``."""
        n = self.frame_count(fps)
        return [self.label(k / fps) for k in range(n)]

    def frame_count(self, fps: float) -> int:
        return int(np.floor(self.duration * fps)) + 1

    def label_spans(self) -> list[tuple[str, float, float]]:
        """Consecutive (label, start, end) spans with equal labels merged."""
        spans: list[tuple[str, float, float]] = []
        for seg, t0, t1 in zip(self.segments, self.starts[:-1], self.starts[1:]):
            if spans and spans[-1][0] == seg.label:
                spans[-1] = (seg.label, spans[-1][1], float(t1))
            else:
                spans.append((seg.label, float(t0), float(t1)))
        return spans
