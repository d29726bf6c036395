"""RoboSubtask skill library: Cartesian and orientation DMPs, demonstration trajectories, sub-task plans,
wrist-camera perception and servoing, the sub-task skills, their library and the plan executor.

The execution side (perception, servoing, skills, library, executor) needs MuJoCo and the simulated world;
its names are imported on first use, so that DMPs and plans stay light to import.
"""

from importlib import import_module
from typing import Any

from skills.demos import transport_demo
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

#: Lazily imported name -> its module.
_LAZY = {
    **dict.fromkeys(("ExecutionResult", "execute_plan"), "skills.executor"),
    **dict.fromkeys(("SkillLibrary", "default_library", "register_behaviour"), "skills.library"),
    **dict.fromkeys(("Detection", "SegmentationDetector", "WristCamera", "deproject"), "skills.perception"),
    **dict.fromkeys(
        ("Binding", "CameraGoals", "GroundTruthGoals", "Skill", "SkillFailure", "SkillOutcome"),
        "skills.primitives",
    ),
    **dict.fromkeys(("ServoGains", "servo_velocity"), "skills.servo"),
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'skills' has no attribute {name!r}")


__all__ = [
    "Binding",
    "CameraGoals",
    "CartesianDMP",
    "DMPState",
    "Detection",
    "ExecutionResult",
    "GroundTruthGoals",
    "OrientationDMP",
    "PhaseBasis",
    "Plan",
    "PlanError",
    "Segment",
    "SegmentationDetector",
    "ServoGains",
    "Skill",
    "SkillFailure",
    "SkillLibrary",
    "SkillOutcome",
    "WristCamera",
    "default_library",
    "deproject",
    "execute_plan",
    "make_plan",
    "median_filter",
    "plan_from_file",
    "quat_conjugate",
    "quat_from_rotvec",
    "quat_multiply",
    "quat_to_rotvec",
    "read_labels",
    "register_behaviour",
    "servo_velocity",
    "transport_demo",
]
