"""RoboSubtask skill library: Cartesian and orientation DMPs, demonstration trajectories, sub-task plans."""

from skills.demos import minimum_jerk, tilt_demo, transport_demo, wipe_demo
from skills.dmp import CartesianDMP
from skills.dmp_basis import PhaseBasis
from skills.dmp_core import DMPState
from skills.dmp_orientation import (
    OrientationDMP,
    quat_conjugate,
    quat_from_rotvec,
    quat_multiply,
    quat_to_rotvec,
)
from skills.plan import Plan, PlanError, Segment, make_plan, median_filter, plan_from_file, read_labels

__all__ = [
    "CartesianDMP",
    "DMPState",
    "OrientationDMP",
    "PhaseBasis",
    "Plan",
    "PlanError",
    "Segment",
    "make_plan",
    "median_filter",
    "minimum_jerk",
    "plan_from_file",
    "quat_conjugate",
    "quat_from_rotvec",
    "quat_multiply",
    "quat_to_rotvec",
    "read_labels",
    "tilt_demo",
    "transport_demo",
    "wipe_demo",
]
