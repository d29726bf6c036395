"""What the skills of one episode learn and pass on to the next: located roles, the grasp, the pour, the dirt.

One typed record, :class:`SkillMemory`, held by the execution context (``ctx.memory``). A skill writes what
a later step needs (``reach`` the estimates and the grasp orientation, ``pick`` the held role, ``move`` the
pour start, cleaning's ``reach`` the dirt patch) and reads what an earlier step left; an unset field is
``None`` (or an empty mapping), so a step run out of order fails with a clear reason.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from skills.dmp import CartesianDMP

__all__ = ["PLACED", "DirtPatch", "ObjectEstimate", "PourStart", "SkillMemory"]

#: The source of an estimate the robot knows from having put the object down (not from seeing it).
PLACED = "placed"


@dataclass(frozen=True)
class ObjectEstimate:
    """A role's estimated base-centre position (world frame, m), its long-axis yaw if known, and its source."""

    role: str
    position: NDArray[np.float64]
    yaw: float | None
    source: str


@dataclass(frozen=True)
class PourStart:
    """Where ``move`` brought the bottle for the pour: the cup's estimate, the mouth's height above the pinch
    site (m) and the pour's ``yaw`` about the vertical (rad; 0: from the cup's +y side, pi: from its -y side;
    :mod:`skills.primitives.pour_pose`)."""

    cup: ObjectEstimate
    mouth_offset: float
    yaw: float


@dataclass(frozen=True)
class DirtPatch:
    """The patch the dirt spots form: its centre (world, m), its direction ``yaw`` (rad) and that rotation
    ``rot`` (2x2), the two rows' offsets ``b`` across it and the spots' extent ``a`` along it (m)."""

    centre: NDArray[np.float64]
    yaw: float
    rot: NDArray[np.float64]
    b: tuple[float, float]
    a: tuple[float, float]


@dataclass
class SkillMemory:
    """The facts the skills of one episode share (see module docstring).

    Attributes:
        estimates: role -> its latest estimate (static roles located once, re-located on a retry).
        grasp_quat: the tool orientation ``reach`` chose for the grasp.
        held: the role in the gripper (set by ``pick``, cleared by ``place`` and ``give``).
        pour: the pour start ``move`` reached beside the cup.
        patch: the dirt patch cleaning's ``reach`` fitted; ``patch_spots`` how many spots it was fitted to.
        patch_seen: in a free layout, per patch role, the spots (name -> world position) the camera has seen
            while a cleaning ``reach`` searched for them: a reach that ran out of time before it reached the
            patch leaves them for its retry, which goes on from them instead of searching again.
        head_offset: the mop head's underside below the pinch site (m): the tool's calibration.
        survey_dmp: the transport DMP perception uses for its survey moves (set by whoever runs the skills).
        group_survey: the camera views a group search (the dirt) tries after the current one; ``None``: the
            resolver's own survey poses.
        free_layout: objects may stand anywhere, among others (the chain scene; set by the executor): the pour
            searches its side, a carried object travels above ``travel_height`` and comes down vertically.
        travel_height: the height (m) a carried object's base keeps between its pick and its goal in a free
            layout (the tallest standing object plus a margin); ``None``: the move's own safe height.
        tool_home: where a tool fetched from the table (the chain scene's mop) stood, to put it back there.
        neighbours: in a free layout, the other objects the camera saw in its final view of a located role
            (obstacles the pour keeps clear of; never goals).
        neighbour_range: per neighbour, how far (m, horizontally) from the view's pinch site it was seen: a
            later sighting replaces it only from as near (far off the image's middle an estimate is worse).
    """

    estimates: dict[str, ObjectEstimate] = field(default_factory=dict)
    grasp_quat: NDArray[np.float64] | None = None
    held: str | None = None
    pour: PourStart | None = None
    patch: DirtPatch | None = None
    patch_spots: int = 0
    patch_seen: dict[str, dict[str, NDArray[np.float64]]] = field(default_factory=dict)
    head_offset: float | None = None
    survey_dmp: CartesianDMP | None = None
    group_survey: tuple[tuple[float, float, float], ...] | None = None
    free_layout: bool = False
    travel_height: float | None = None
    tool_home: ObjectEstimate | None = None
    neighbours: dict[str, ObjectEstimate] = field(default_factory=dict)
    neighbour_range: dict[str, float] = field(default_factory=dict)

    def moved(self, role: str, where: NDArray[np.float64] | None) -> None:
        """The robot has moved ``role``: where the camera saw it no longer holds. Its estimate becomes
        ``where`` (its base centre where it was set down; source ``placed``), or with ``None`` (handed over:
        it no longer stands on the table) goes; its sightings beside other objects are forgotten. Obstacle
        checks (the pour's side, :meth:`~skills.primitives.base.GoalResolver.obstacles`) then see it where
        it now is; a later step that needs it as a goal locates it again."""
        self.neighbours = {k: e for k, e in self.neighbours.items() if e.role != role}
        self.neighbour_range = {k: d for k, d in self.neighbour_range.items() if k in self.neighbours}
        if where is None:
            self.estimates.pop(role, None)
        else:
            self.estimates[role] = ObjectEstimate(role, np.asarray(where, dtype=float).copy(), None, PLACED)
