"""Execution monitoring: each plan step's post-condition, checked right after the step.

A post-condition says whether the step left the world as the next step needs it. Two kinds of evidence:

- ``sensed``: the robot's own proprioception (the measured gripper opening, the commanded gripper);
- ``scene``: the task's scene predicates (``info`` of the env: the particle count in the bottle, whether the
  human holds the object, the share of dirt cleared, whether the object stands on its place). **These are an
  oracle**: a real cell would need a camera check (or an operator) for them; they stand in for one here.

The dispatcher (:func:`skills.executor.execute_plan`) re-perceives and retries a step once when its skill
fails or its post-condition does not hold.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from skills.primitives import Binding, ExecutionContext
from skills.primitives.grasping import EMPTY_GRASP

__all__ = ["POSTCONDITIONS", "Check", "check_postcondition"]

#: After a pour at most this share of the liquid may still be in the bottle.
POUR_MAX_LEFT_IN_SOURCE = 0.3
#: After a wipe at least this share of the dirt must be gone.
WIPE_MIN_CLEARED = 0.9


@dataclass(frozen=True)
class Check:
    """A post-condition: its evidence kind and a test returning ``None`` (holds) or the reason it fails."""

    kind: str
    test: Callable[[ExecutionContext, Binding], str | None]


def _held(ctx: ExecutionContext, binding: Binding) -> str | None:
    if ctx.opening < EMPTY_GRASP:
        return f"{binding.object} is not in the gripper (opening {ctx.opening * 1000:.1f} mm)"
    return None


def _released(ctx: ExecutionContext, binding: Binding) -> str | None:
    if ctx.gripper > 0.5 or ctx.opening < EMPTY_GRASP:
        return f"the gripper did not open on {binding.object}"
    return None


def _scene(
    key: str, want: Callable[[float], bool], what: str
) -> Callable[[ExecutionContext, Binding], str | None]:
    def test(ctx: ExecutionContext, binding: Binding) -> str | None:
        info = ctx.info
        if ctx.chain_task is not None and "tasks" in info:  # a chain: the predicates of the step's own task
            info = info["tasks"][ctx.chain_task]
        if key not in info:
            return None  # the task has no such predicate (e.g. a user's task): nothing to check
        value = info[key]
        return None if want(value) else f"{what} ({key} = {value})"

    return test


def _placed(ctx: ExecutionContext, binding: Binding) -> str | None:
    return _released(ctx, binding) or _scene("placed", bool, f"{binding.object} is not on its place")(
        ctx, binding
    )


#: Canonical sub-task label -> its post-condition (``reach`` and ``retract`` have their own skill checks).
POSTCONDITIONS: dict[str, Check] = {
    "pick": Check("sensed", _held),
    "move": Check("sensed", _held),
    "place": Check("sensed+scene", _placed),
    "pour": Check(
        "scene",
        _scene(
            "fraction_in_source", lambda v: v <= POUR_MAX_LEFT_IN_SOURCE, "the liquid is still in the bottle"
        ),
    ),
    "give": Check("scene", _scene("held_by_human", bool, "the human does not hold the object")),
    "wipe": Check(
        "scene", _scene("fraction_cleared", lambda v: v >= WIPE_MIN_CLEARED, "the dirt is not cleared")
    ),
}


def check_postcondition(step: str, ctx: ExecutionContext, binding: Binding) -> str | None:
    """``None`` if ``step``'s post-condition holds (or it has none), else the reason it does not."""
    check = POSTCONDITIONS.get(step)
    return None if check is None else check.test(ctx, binding)
