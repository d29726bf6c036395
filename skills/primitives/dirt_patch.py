"""The dirt patch of cleaning: find the spots, fit the patch they form, and reach above the sweep's start.

``reach`` on the dirt locates the spots (all of them, over several camera views), fits the patch (the
direction along which the spots form two tight rows) and brings the mop head above the first row, turned
along it; the wipe (:class:`skills.primitives.tools.Wipe`) maps its sweep onto the same patch.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from robosubtask_env.catalog import MOP_SHAPE, get_kind
from robosubtask_env.task import SINGLE_DIRT_ROLE
from skills.primitives.base import ExecutionContext, Skill, SkillFailure, StepBudgetExceeded
from skills.primitives.goals import (
    EDGE_POSES,
    LOOK_DOWN_HEIGHTS,
    SURVEY_POSES,
    CameraGoals,
    _within_patch,
    survey_order,
)
from skills.primitives.memory import DirtPatch, ObjectEstimate
from skills.primitives.motion import reachable_lift, transport_to, yaw_rotation

__all__ = [
    "COMPLETE_VIEWS",
    "HEAD_REACH",
    "PATCH_SURVEY",
    "PATCH_VIEW_RANGE",
    "complete_patch",
    "fit_patch",
    "locate_patch",
    "patch_to_world",
    "patch_views",
    "reach_patch",
]

#: Camera views (pinch positions, world m) that the dirt search tries after the current view.
PATCH_SURVEY = ((0.36, 0.0, 0.42), (0.36, 0.14, 0.42), (0.36, -0.14, 0.42), (0.46, 0.0, 0.45))
#: How far the sweep's ends stop short of the outermost spots (m): the mop head's half length less 1 cm.
HEAD_REACH = MOP_SHAPE.head_half[0] - 0.01
#: A free layout's patch of which the camera search found fewer than its spots is looked at again from above the
#: middle of those found and from beside it (offsets, m), each from the highest of
#: :data:`~skills.primitives.goals.LOOK_DOWN_HEIGHTS` the arm reaches there. The search's own views from above the
#: middle are at the survey height only and it gives up when the arm does not reach that: a patch 0.6 m out (chain
#: seed 1012, exec layout 2436793100) had its two far spots seen only at the image border, 6 of 8 found, a quarter
#: of the patch never wiped.
COMPLETE_VIEWS = ((0.0, 0.0), (-0.1, 0.0), (0.0, 0.1), (0.0, -0.1), (0.1, 0.0))
#: A free layout's patch whose side of the table the scene gives (its placement region, the chain scene's
#: ``dirt_left`` / ``dirt_right``) is searched from the table-wide survey and edge views whose pinch lies within
#: this distance (m) of that region grown by the patch's radius (from the survey height the image reaches some
#: 20 cm around the pinch), nearest first; the views above and beside the spots then find the rest. Searched from
#: the single task's patch views first and then from every survey view in turn, a chained cleaning's reach (mop
#: fetch, search, approach) ran out of its 20 s on far ``dirt_left`` patches and its retry searched again from the
#: start: the wipe and the mop's return then ran out of the chain's steps (rollout seeds 2003, 2016, 2033).
#: Stopping at the first view that saw a spot left tuning seed 44's near row half unseen (6 of 8, the wipe 0.875):
#: the side's views go on until one adds none.
PATCH_VIEW_RANGE = 0.15


def fit_patch(points: NDArray) -> DirtPatch:
    """Patch frame from spot positions: the direction (1 degree steps) along which the spots form two rows
    most tightly, the rows' offsets across it and the spots' extent along it."""
    centre = points.mean(axis=0)
    xy = points[:, :2] - centre[:2]
    best = None
    for yaw in np.deg2rad(np.arange(-90.0, 90.0, 1.0)):
        rot = np.array([[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]])
        local = xy @ rot
        order = np.sort(local[:, 1])
        cut = order[int(np.argmax(np.diff(order)))] if len(order) > 1 else order[0]
        rows = [local[local[:, 1] <= cut], local[local[:, 1] > cut]]
        rows = [r if len(r) else local for r in rows]
        spread = max(float(np.max(np.abs(r[:, 1] - r[:, 1].mean()))) for r in rows)
        if best is None or spread < best[0] - 1e-4:
            best = (spread, yaw, rot, rows)
    _, yaw, rot, rows = best
    return DirtPatch(
        centre=centre,
        yaw=float(yaw),
        rot=rot,
        b=(float(rows[0][:, 1].mean()), float(rows[1][:, 1].mean())),
        a=(min(float(r[:, 0].min()) for r in rows), max(float(r[:, 0].max()) for r in rows)),
    )


def patch_to_world(patch: DirtPatch, local: NDArray, head_reach: float) -> NDArray:
    """Map normalised sweep points (a_n, b_n in [-1, 1]) onto the patch (world x, y)."""
    lo, hi = patch.a
    mid, half = (lo + hi) / 2, max((hi - lo) / 2 - head_reach, 0.0)
    b0, b1 = patch.b
    a = mid + local[:, 0] * half
    b = (b0 + b1) / 2 + local[:, 1] * (b1 - b0) / 2
    return patch.centre[:2] + np.column_stack([a, b]) @ patch.rot.T


def patch_views(region, radius: float) -> list[tuple[float, float, float]]:
    """The survey and edge views (pinch positions) within :data:`PATCH_VIEW_RANGE` of the placement region
    ``region`` (a :class:`~robosubtask_env.task.Region`) grown by ``radius`` (m)."""
    views = []
    for pose in (*SURVEY_POSES, *EDGE_POSES):
        dx = max(region.x[0] - radius - pose[0], 0.0, pose[0] - region.x[1] - radius)
        dy = max(region.y[0] - radius - pose[1], 0.0, pose[1] - region.y[1] - radius)
        if np.hypot(dx, dy) <= PATCH_VIEW_RANGE:
            views.append(pose)
    return views


def _sided(ctx: ExecutionContext, role: str):
    """The placement region of the patch ``role`` where a free layout's camera search knows it, else None."""
    goals = ctx.goals
    if not (ctx.memory.free_layout and isinstance(goals, CameraGoals) and goals.source == "camera"):
        return None
    return goals.detector.scene.patches.get(role)


def search_patch(ctx: ExecutionContext, role: str, count: int, region) -> list:
    """The spots of the free layout's patch ``role`` lying in ``region`` (its side of the table): look from the
    current view, then from :func:`patch_views` nearest first until one adds no spot and has every spot it sees
    clear of the image border (the table-wide search's rule), then from above and beside the spots seen (the
    resolver's centre and side views). What is seen is kept in ``ctx.memory.patch_seen``: a retry goes on from it
    (no survey again; the centre and side views only while fewer than ``count`` are known)."""
    goals, memory = ctx.goals, ctx.memory
    found = memory.patch_seen.setdefault(role, {})
    resumed = bool(found)
    if not resumed:
        goals._view_group(ctx, role, count, found)
        radius = ctx.env.spec_task.markers.get(role, 0.0)
        for pose in survey_order(ctx, patch_views(region, radius)):
            transport_to(ctx, memory.survey_dmp, np.asarray(pose), None, speed=0.3, tolerance=0.02)
            if goals._group_complete(*goals._view_group(ctx, role, count, found), pose):
                break
    if found and not (resumed and len(found) >= count):
        goals._centre_on_group(ctx, role, count, found)
    kept = _within_patch(found, ctx.env.spec_task.markers.get(role))
    if not kept:
        raise SkillFailure(f"no {role} detected by the wrist camera")
    return [ObjectEstimate(r, p, None, goals.source) for r, p in kept.items()]


def locate_patch(ctx: ExecutionContext, role: str, count: int) -> list:
    """The spots of the patch ``role``, searched from the single task's views (:data:`PATCH_SURVEY`), or in a free
    layout whose scene gives the patch's side of the table by :func:`search_patch`; in a free layout (a patch
    anywhere on the table) a patch neither sees is searched again from the table-wide survey poses."""
    region = _sided(ctx, role)
    try:
        if region is not None:
            return search_patch(ctx, role, count, region)
        ctx.memory.group_survey = PATCH_SURVEY
        return ctx.goals.locate_group(ctx, role, count)
    except StepBudgetExceeded:
        raise
    except SkillFailure:
        if not ctx.memory.free_layout:
            raise
    ctx.memory.group_survey = SURVEY_POSES
    return ctx.goals.locate_group(ctx, role, count)


def complete_patch(ctx: ExecutionContext, role: str, count: int, spots: list) -> list:
    """The spots of the patch ``role`` with those the camera adds from :data:`COMPLETE_VIEWS` while fewer than
    ``count`` are known (a free layout's camera search only; else ``spots`` as they are), kept within the patch's
    radius of their median like the search's own."""
    goals = ctx.goals
    if not (ctx.memory.free_layout and isinstance(goals, CameraGoals) and goals.source == "camera"):
        return spots
    if not spots or len(spots) >= count:
        return spots
    found = {f"{role}{i}": np.asarray(s.position, dtype=float) for i, s in enumerate(spots)}
    ctx.memory.patch_seen[role] = found  # what a retry goes on from (:func:`search_patch`)
    for offset in COMPLETE_VIEWS:
        if len(found) >= count:
            break
        middle = np.median(np.array(list(found.values())), axis=0)
        xy = np.array([middle[0] + offset[0], middle[1] + offset[1], 0.0])
        height = reachable_lift([(xy, ctx.target_quat)], list(LOOK_DOWN_HEIGHTS))
        if height is not None:
            transport_to(ctx, ctx.memory.survey_dmp, xy + [0.0, 0.0, height], None, speed=0.3, tolerance=0.02)
            goals._view_group(ctx, role, count, found)
    found = _within_patch(found, ctx.env.spec_task.markers.get(role))
    return [ObjectEstimate(r, p, None, goals.source) for r, p in found.items()]


def reach_patch(ctx: ExecutionContext, skill: Skill, role: str = SINGLE_DIRT_ROLE) -> None:
    """Cleaning's reach: find every spot of the dirt patch ``role``, fit the patch, bring the mop head above
    the sweep's start (in a free layout first above it at the travel height, then down)."""
    patch_set = next(p for p in ctx.env.spec_task.dirt_sets() if p.role == role)
    spots = locate_patch(ctx, patch_set.role, patch_set.count)
    spots = complete_patch(ctx, patch_set.role, patch_set.count, spots)
    patch = fit_patch(np.array([s.position for s in spots]))
    quat = yaw_rotation(ctx.ready_quat, patch.yaw)
    start_xy = patch_to_world(patch, np.array([[-1.0, -1.0]]), HEAD_REACH)[0]
    # The tool's calibration: the mop is held at its catalogue grasp height above the head's underside.
    if ctx.memory.head_offset is None:
        ctx.memory.head_offset = get_kind("mop").grasp_height
    head = ctx.memory.head_offset
    above = np.array([start_xy[0], start_xy[1], head + skill.params["approach_height"]])
    ctx.memory.patch, ctx.memory.patch_spots = patch, len(spots)
    if ctx.memory.free_layout and ctx.target_pos[2] > above[2]:
        # over the patch at the carrying height where the arm reaches that there (else lower), then down
        heights = [float(ctx.target_pos[2]) - above[2] - d for d in (0.0, 0.04, 0.08)]
        lift = reachable_lift([(above, quat)], [h for h in heights if h > 0.0])
        if lift is not None:
            high = above + [0.0, 0.0, lift]
            transport_to(
                ctx, skill.dmps["transport"], high, quat, speed=skill.params["speed"], tolerance=0.01
            )
    transport_to(ctx, skill.dmps["transport"], above, quat, speed=skill.params["speed"])
    ctx.memory.patch_seen.pop(role, None)  # reached: a later reach (a wipe's retry) looks afresh
