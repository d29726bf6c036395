"""Keeping a demonstration's carried object clear of what else stands on a crowded table (the chain scene).

The demonstrator's hand is kinematic and visual-only, but what it carries collides. On the single-task tables
nothing stands in the way; on the chain scene's table a transport, a pour or a wipe would knock neighbours over.
:class:`Obstacles` models every standing instance as a vertical cylinder (its footprint radius and height) and
answers three questions the scripts ask: how high must a carry pass to clear the instances beside its straight
line, is a held bottle at a pour pose clear, and how far can a mop stroke reach before its head meets one.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

#: Gap (m) kept between a carried object (or the hand) and any other instance.
MARGIN = 0.025
#: The empty hand's lowest point below its grasp point and its half width (m): a reach passes over neighbours.
HAND_DEPTH, HAND_RADIUS = 0.05, 0.05
#: Points sampled along a held bottle's axis when its pour poses are checked.
AXIS_SAMPLES = 6


@dataclass
class Obstacle:
    """A standing instance: centre (x, y), footprint radius, height and how high its base is (m)."""

    xy: np.ndarray
    radius: float
    height: float
    bottom: float = 0.0

    @property
    def top(self) -> float:
        return self.bottom + self.height


def _segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """Horizontal distance from ``p`` to the segment ``a``-``b`` (x, y)."""
    ab = b - a
    length2 = float(ab @ ab)
    s = 0.0 if length2 < 1e-12 else float(np.clip((p - a) @ ab / length2, 0.0, 1.0))
    return float(np.linalg.norm(p - (a + s * ab)))


class Obstacles:
    """The standing instances of a table, updated as the demonstration moves them."""

    def __init__(self, items: dict[str, Obstacle]) -> None:
        self.items = dict(items)

    def move(self, name: str, xy: np.ndarray, bottom: float = 0.0) -> None:
        """``name`` now stands at ``xy`` (its base ``bottom`` m above the table, e.g. held by the partner)."""
        item = self.items[name]
        self.items[name] = Obstacle(np.asarray(xy[:2], dtype=float), item.radius, item.height, bottom)

    def _others(self, exclude: Iterable[str]) -> list[Obstacle]:
        skip = set(exclude)
        return [o for name, o in self.items.items() if name not in skip]

    def pass_height(
        self, a: np.ndarray, b: np.ndarray, radius: float, depth: float, exclude: Iterable[str]
    ) -> float | None:
        """The grasp-point height at which a carry from ``a`` to ``b`` clears every instance beside its line
        (``radius``: the carried thing's, ``depth``: its lowest point below the grasp point), or ``None`` when
        the straight carry already clears them."""
        low = min(a[2], b[2]) - depth
        tops = [
            o.top
            for o in self._others(exclude)
            if _segment_distance(o.xy, a[:2], b[:2]) < o.radius + radius + MARGIN and o.top + MARGIN > low
        ]
        return None if not tops else max(tops) + MARGIN + depth

    def carry_vias(
        self,
        a: np.ndarray,
        b: np.ndarray,
        vias: list[np.ndarray],
        radius: float,
        depth: float,
        exclude: Iterable[str],
    ) -> list[np.ndarray]:
        """``vias`` of a move from ``a`` to ``b``, replaced by a pass over the top (up above ``a``, across,
        down above ``b``) when something stands in the way."""
        height = self.pass_height(a, b, radius, depth, exclude)
        if height is None:
            return vias
        up = np.array([a[0], a[1], max(height, a[2])])
        down = np.array([b[0], b[1], max(height, b[2])])
        return [up, down] if np.linalg.norm(up[:2] - down[:2]) > 1e-3 else [up]

    def axis_clear(self, points: np.ndarray, radius: float, exclude: Iterable[str]) -> bool:
        """Whether a held object whose axis passes through ``points`` (N, 3) with ``radius`` touches nothing."""
        for o in self._others(exclude):
            near = np.linalg.norm(points[:, :2] - o.xy, axis=1) < o.radius + radius + MARGIN
            if np.any(near & (points[:, 2] - radius < o.top + MARGIN)):
                return False
        return True

    def stroke_reach(
        self,
        centre: np.ndarray,
        axis: np.ndarray,
        rows: tuple[float, float],
        head_half: tuple[float, float],
        reach: float,
        least: float,
        exclude: Iterable[str],
    ) -> float:
        """The longest stroke half-length in [``least``, ``reach``] along ``axis`` (a unit vector) for which a
        mop head of ``head_half`` (along, across), swept over both ``rows`` (offsets across), stays clear of
        every instance."""
        normal = np.array([-axis[1], axis[0]])
        across = (min(rows) - head_half[1], max(rows) + head_half[1])
        others = self._others(exclude)
        local = [((o.xy - centre[:2]) @ axis, (o.xy - centre[:2]) @ normal, o.radius) for o in others]
        for r in np.linspace(reach, least, 8):
            along = r + head_half[0]
            if all(
                np.hypot(max(abs(u) - along, 0.0), max(across[0] - v, v - across[1], 0.0)) >= rad + MARGIN
                for u, v, rad in local
            ):
                return float(r)
        return float(least)
