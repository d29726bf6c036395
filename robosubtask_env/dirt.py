"""Dirt bookkeeping for the cleaning task: a spot is cleared once the mop head, touching the table, covers it.

The cleared flags live in ``data.userdata`` (part of MuJoCo's state), so the cleaning predicate stays a pure
function of the state and a reset or a state restore brings them back exactly.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from robosubtask_env import predicates as P

#: A spot counts as covered when its centre lies within the head's footprint grown by this margin (m).
COVER_MARGIN = 0.004


@dataclass(frozen=True)
class DirtTracker:
    head_geom: int
    table_geom: int
    dirt_mocap: np.ndarray

    def update(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Mark the spots under the mop head as cleared if the head is in contact with the table now."""
        if not P.in_contact(data, np.array([self.head_geom]), np.array([self.table_geom])):
            return
        covered = P.footprint_contains(
            model, data, self.head_geom, data.mocap_pos[self.dirt_mocap], COVER_MARGIN
        )
        flags = data.userdata[: len(self.dirt_mocap)]
        flags[covered] = 1.0
