"""Sub-task skills (reach, pick, move, pour, place, give, wipe, retract) and what they run on."""

from skills.primitives.base import (
    Binding,
    ExecutionContext,
    Skill,
    SkillFailure,
    SkillOutcome,
    StepBudgetExceeded,
)
from skills.primitives.goals import CameraGoals, GoalResolver, GroundTruthGoals, ObjectEstimate
from skills.primitives.grasping import Pick, Place, Reach
from skills.primitives.motion import fit_transport_dmp, transport_path, transport_to
from skills.primitives.tools import Pour, Wipe, fit_tilt_dmp, fit_wipe_dmp
from skills.primitives.transport import Give, Move, Retract

__all__ = [
    "Binding",
    "CameraGoals",
    "ExecutionContext",
    "Give",
    "GoalResolver",
    "GroundTruthGoals",
    "Move",
    "ObjectEstimate",
    "Pick",
    "Place",
    "Pour",
    "Reach",
    "Retract",
    "Skill",
    "SkillFailure",
    "SkillOutcome",
    "StepBudgetExceeded",
    "Wipe",
    "fit_tilt_dmp",
    "fit_transport_dmp",
    "fit_wipe_dmp",
    "transport_path",
    "transport_to",
]
