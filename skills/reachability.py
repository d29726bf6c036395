"""Plan-stage reachability of pinch-site goals: the Pinocchio checker lives in :mod:`robosubtask_env.reachability`
(the chain scene's layout sampler needs it too, and the world may not import the skills); the skills use it
from here."""

from robosubtask_env.reachability import (
    TABLE_TOP_Z,
    Pose,
    ReachabilityChecker,
    ReachResult,
    Unreachable,
    reachable,
)

__all__ = ["TABLE_TOP_Z", "Pose", "ReachResult", "ReachabilityChecker", "Unreachable", "reachable"]
