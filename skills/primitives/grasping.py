"""Reach, pick and place: the skills that bring the gripper to an object, close on it and set it down.

Gripper behaviour: reach keeps the gripper open; pick descends open, closes, waits for the fingers and lifts;
place descends with the gripper closed, opens and rises. Post-conditions come from proprioception: after
closing, the pads must stop at the object's width (an empty grasp closes fully).
"""

from __future__ import annotations

import numpy as np

from robosubtask_env.catalog import get_kind
from skills.primitives.base import Binding, ExecutionContext, Skill, SkillFailure
from skills.primitives.dirt_patch import reach_patch
from skills.primitives.motion import reachable_lift, transport_to, yaw_rotation

__all__ = [
    "Pick",
    "Place",
    "Reach",
    "fetch_tool",
    "grasp_height",
    "grasp_quat",
    "require_held",
    "return_tool",
]

#: An opening below this (m) after closing means the fingers closed on nothing.
EMPTY_GRASP = 0.012
#: Highest an object's top may stand above the pinch site without touching the gripper body (m): the
#: ``gripper_base`` geom's underside is about 46 mm above it; 20 mm are kept free, so that the liquid
#: (13 mm particles) can leave a bottle's mouth when it is tilted (with 10 mm it only did while the bottle
#: slipped 8 mm out of the grasp, which the gripper no longer does).
TOP_CLEARANCE = 0.026
#: Fetching and returning a tool: the pinch site's approach height above the grasp point (m), the gap (m) the
#: tool's underside keeps above the travel height, and the tool's release height above the table (m).
TOOL_APPROACH = 0.08
TOOL_LIFT_MARGIN = 0.02
TOOL_RELEASE = 0.006


def grasp_height(kind) -> float:
    """Grasp point above the object's base: the catalogue's, raised if the top would hit the gripper body."""
    return max(float(kind.grasp_height), float(kind.height) - TOP_CLEARANCE)


def grasp_quat(ctx: ExecutionContext, yaw: float | None) -> np.ndarray:
    """Tool-down orientation whose closing axis is across an object's long axis at ``yaw`` (the ready pose's yaw if None)."""
    if yaw is None:
        return ctx.ready_quat.copy()
    psi = (float(yaw) + np.pi / 2) % np.pi - np.pi / 2  # the same grasp, turned the short way
    return yaw_rotation(ctx.ready_quat, psi)


def require_held(ctx: ExecutionContext, role: str) -> None:
    """Fail unless the gripper is closed on something (proprioceptive check)."""
    if ctx.opening < EMPTY_GRASP:
        raise SkillFailure(f"{role} slipped out of the gripper (opening {ctx.opening * 1000:.1f} mm)")


def _kind(ctx: ExecutionContext, role: str):
    kind = ctx.env.spec_task.objects.get(role)
    if kind is None:
        raise SkillFailure(f"role {role!r} is not an object of task {ctx.env.spec_task.name}")
    return get_kind(kind)


class Reach(Skill):
    """Locate the binding's scan roles and the object, and bring the open gripper above it, turned for the
    grasp. Cleaning's reach in a scene where the mop stands on the table fetches it first; its timeout then
    starts after the fetch (a chained cleaning's fetch took 108-214 of the 400 steps, and a far patch's search
    and approach the rest: rollout seeds 2003, 2033 timed out on the way down to the patch)."""

    name = "reach"
    behaviour = "reach"
    default_params = {"approach_height": 0.1, "speed": 0.35, "timeout_s": 20.0}

    def run(self, ctx: ExecutionContext, binding: Binding) -> None:
        if binding.object is None:
            raise SkillFailure("reach needs an object")
        if binding.object in {p.role for p in ctx.env.spec_task.dirt_sets()}:
            tool = _tool(ctx)
            if ctx.memory.held != tool and ctx.env.spec_task.start_holding is None:
                start = ctx.steps
                fetch_tool(ctx, tool, self.dmps["transport"], self.params["speed"])
                if ctx.skill_deadline is not None:  # the timeout is the reach's: the fetch comes on top
                    ctx.skill_deadline += ctx.steps - start
            reach_patch(ctx, self, binding.object)
            return
        kind = _kind(ctx, binding.object)
        estimates = ctx.memory.estimates
        for role in binding.scan:  # static targets first, seen with an empty gripper
            estimates[role] = ctx.goals.locate(ctx, role)
        est = ctx.goals.locate(ctx, binding.object)
        estimates[binding.object] = est
        quat = grasp_quat(ctx, est.yaw if kind.kind == "box" else None)
        ctx.memory.grasp_quat = quat
        above = est.position + np.array([0.0, 0.0, grasp_height(kind) + self.params["approach_height"]])
        transport_to(ctx, self.dmps["transport"], above, quat, speed=self.params["speed"], gripper=0.0)


def _tool(ctx: ExecutionContext) -> str:
    """The scene's mop (the tool of cleaning)."""
    mops = [r for r, k in ctx.env.spec_task.objects.items() if get_kind(k).base_kind == "mop"]
    if len(mops) != 1:
        raise SkillFailure(f"cleaning needs one mop in the scene, it has {len(mops)}")
    return mops[0]


def _tool_quat(ctx: ExecutionContext, est) -> np.ndarray:
    """The gripper turned with the tool's yaw, so the tool sits in it as the single task's mop does (held
    unturned at the ready pose); the head is symmetric under a half turn."""
    return grasp_quat(ctx, est.yaw)


def _tool_lift(ctx: ExecutionContext, grasps: list, quat: np.ndarray) -> float:
    """How far above its grasp point (m) the tool is carried: its underside above the travel height where
    the arm reaches that over every grasp point in ``grasps`` (the check before the transport), else the
    highest of a few lower lifts it reaches."""
    top = (ctx.memory.travel_height or 0.0) + TOOL_LIFT_MARGIN
    lift = reachable_lift([(g, quat) for g in grasps], [top, top - 0.04, top - 0.08])
    return TOOL_APPROACH if lift is None else lift


def fetch_tool(ctx: ExecutionContext, role: str, dmp, speed: float) -> None:
    """Take the standing tool ``role`` from where it stands (grasped by friction) and lift it clear of the
    table's objects; ``ctx.memory.tool_home`` remembers where it stood."""
    kind = _kind(ctx, role)
    est = ctx.goals.locate(ctx, role)
    ctx.memory.estimates[role] = ctx.memory.tool_home = est
    quat = _tool_quat(ctx, est)
    grasp = est.position + np.array([0.0, 0.0, grasp_height(kind)])
    transport_to(ctx, dmp, grasp + [0.0, 0.0, TOOL_APPROACH], quat, speed=speed, gripper=0.0)
    transport_to(ctx, dmp, grasp, quat, speed=speed / 2, gripper=0.0)
    ctx.wait(12, gripper=1.0)
    if ctx.opening < EMPTY_GRASP:
        raise SkillFailure(f"grasp missed {role}: the gripper closed to {ctx.opening * 1000:.1f} mm")
    lift = _tool_lift(ctx, [grasp], quat)
    transport_to(ctx, dmp, grasp + [0.0, 0.0, lift], quat, speed=speed / 2, gripper=1.0, tolerance=0.01)
    require_held(ctx, role)
    ctx.memory.held = role


def return_tool(ctx: ExecutionContext, role: str, dmp, speed: float) -> None:
    """Put the held tool back upright where :func:`fetch_tool` took it from, release it and rise."""
    home = ctx.memory.tool_home
    if home is None:
        return
    kind = _kind(ctx, role)
    require_held(ctx, role)
    quat = _tool_quat(ctx, home)
    down = home.position + np.array([0.0, 0.0, grasp_height(kind) + TOOL_RELEASE])
    here = np.array([ctx.target_pos[0], ctx.target_pos[1], down[2]])
    up = here + [0.0, 0.0, _tool_lift(ctx, [here, down], quat)]
    transport_to(ctx, dmp, up, quat, speed=speed, gripper=1.0, tolerance=0.01)
    transport_to(ctx, dmp, [down[0], down[1], up[2]], quat, speed=speed, gripper=1.0, tolerance=0.01)
    transport_to(ctx, dmp, down, quat, speed=speed / 2, gripper=1.0, tolerance=0.01)
    ctx.wait(10, gripper=0.0)
    ctx.memory.held = ctx.memory.tool_home = None
    transport_to(
        ctx, dmp, down + [0.0, 0.0, TOOL_APPROACH], quat, speed=speed / 2, gripper=0.0, tolerance=0.01
    )


class Pick(Skill):
    """Descend to the grasp height, close, check the grasp and lift."""

    name = "pick"
    behaviour = "pick"
    default_params = {"close_steps": 12, "lift": 0.12, "speed": 0.15, "timeout_s": 10.0}

    def run(self, ctx: ExecutionContext, binding: Binding) -> None:
        role = binding.object
        est, quat = ctx.memory.estimates.get(role), ctx.memory.grasp_quat
        if est is None or quat is None:
            raise SkillFailure(f"pick before reach: {role} has not been located")
        kind = _kind(ctx, role)
        grasp = est.position + np.array([0.0, 0.0, grasp_height(kind)])
        transport_to(ctx, self.dmps["transport"], grasp, quat, speed=self.params["speed"], gripper=0.0)
        ctx.wait(int(self.params["close_steps"]), gripper=1.0)
        if ctx.opening < EMPTY_GRASP:
            raise SkillFailure(f"grasp missed {role}: the gripper closed to {ctx.opening * 1000:.1f} mm")
        lifted = ctx.target_pos + np.array([0.0, 0.0, self.params["lift"]])
        transport_to(ctx, self.dmps["transport"], lifted, quat, speed=self.params["speed"], gripper=1.0)
        require_held(ctx, role)
        ctx.memory.held = role


class Place(Skill):
    """Lower the held object onto the target place, open the gripper and rise clear."""

    name = "place"
    behaviour = "place"
    default_params = {"release_height": 0.008, "open_steps": 8, "rise": 0.1, "speed": 0.12, "timeout_s": 10.0}

    def run(self, ctx: ExecutionContext, binding: Binding) -> None:
        role, target = binding.object, binding.target
        est = ctx.memory.estimates.get(target)
        if est is None:
            raise SkillFailure(f"place target {target!r} has not been located (no move before place?)")
        require_held(ctx, role)
        kind = _kind(ctx, role)
        down = np.array(
            [est.position[0], est.position[1], grasp_height(kind) + self.params["release_height"]]
        )
        transport_to(
            ctx, self.dmps["transport"], down, None, speed=self.params["speed"], gripper=1.0, tolerance=0.012
        )
        here = np.array([ctx.ee_pos[0], ctx.ee_pos[1], est.position[2]])  # the object's axis, as released
        ctx.wait(int(self.params["open_steps"]), gripper=0.0)
        up = ctx.target_pos + np.array([0.0, 0.0, self.params["rise"]])
        transport_to(
            ctx, self.dmps["transport"], up, None, speed=self.params["speed"], gripper=0.0, tolerance=0.01
        )
        ctx.memory.held = None
        ctx.memory.moved(role, here)
