"""Sub-task skills (reach, pick, move, pour, place, give, wipe, retract) and what they run on."""

from skills.primitives.base import (
    Binding,
    ExecutionContext,
    GoalResolver,
    Skill,
    SkillFailure,
    SkillOutcome,
    StepBudgetExceeded,
    TaskDone,
)
from skills.primitives.goals import CameraGoals
from skills.primitives.grasping import Pick, Place, Reach
from skills.primitives.memory import DirtPatch, ObjectEstimate, PourStart, SkillMemory
from skills.primitives.motion import fit_transport_dmp, transport_path, transport_to
from skills.primitives.tools import Pour, Wipe, fit_tilt_dmp, fit_wipe_dmp
from skills.primitives.transport import Give, Move, Retract
from skills.primitives.truth_goals import GroundTruthGoals

__all__ = [
    "Binding",
    "CameraGoals",
    "DirtPatch",
    "ExecutionContext",
    "Give",
    "GoalResolver",
    "GroundTruthGoals",
    "Move",
    "ObjectEstimate",
    "Pick",
    "Place",
    "Pour",
    "PourStart",
    "Reach",
    "Retract",
    "Skill",
    "SkillFailure",
    "SkillMemory",
    "SkillOutcome",
    "StepBudgetExceeded",
    "TaskDone",
    "Wipe",
    "fit_tilt_dmp",
    "fit_transport_dmp",
    "fit_wipe_dmp",
    "transport_path",
    "transport_to",
]
