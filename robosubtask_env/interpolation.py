"""Interpolating between two states: the minimum-jerk time profile.

The world's demonstrator and the skill library both time their motions with :func:`minimum_jerk`; this
module is its one copy.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["minimum_jerk"]


def minimum_jerk(u: ArrayLike) -> NDArray[np.float64]:
    """Minimum-jerk progress ``10 u^3 - 15 u^4 + 6 u^5`` for normalised time ``u`` (clipped to [0, 1]).

    It starts and ends at rest with a bell-shaped speed, as human reaching movements do.
    """
    u = np.clip(np.asarray(u, dtype=float), 0.0, 1.0)
    return u**3 * (10.0 - 15.0 * u + 6.0 * u**2)
