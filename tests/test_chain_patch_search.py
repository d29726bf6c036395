"""A chained cleaning's reach fits its time (skills.primitives.dirt_patch.search_patch, grasping.Reach): fresh
rollout seeds 2003, 2016 and 2033 (cleaning(dirt_left), camera) ran out of the chain's 750 steps in the wipe or
the mop's return, because the reach (mop fetch, dirt search, approach) timed out after its 400 steps and its
retry searched the whole table again. The search of a patch whose side the scene gives looks from that side's
views only, nearest first, until a view adds no spot; a retry goes on from the spots seen; the reach's timeout
starts after the mop's fetch."""

from __future__ import annotations

import os
from types import SimpleNamespace

import numpy as np
import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

import skills.primitives.dirt_patch as dirt_patch  # noqa: E402
import skills.primitives.goals as goals  # noqa: E402
import skills.primitives.grasping as grasping  # noqa: E402
from robosubtask_env.tasks.chain_scene import DIRT_PATCH_RADIUS, PATCHES  # noqa: E402
from skills.primitives import CameraGoals, StepBudgetExceeded  # noqa: E402
from skills.primitives.dirt_patch import PATCH_SURVEY, locate_patch  # noqa: E402
from skills.primitives.goals import EDGE_POSES, SURVEY_POSES  # noqa: E402
from skills.primitives.memory import SkillMemory  # noqa: E402

#: The view from which the fake camera sees dirt_left's first spots (two, clear of the image border).
SIGHTING = (0.45, 0.18, 0.42)


class _Camera(CameraGoals):
    """Camera perception whose views see two spots of the patch from ``SIGHTING`` (and those seen so far from the
    views after it) and the rest (up to 8) from the centre views; moves are instant and recorded in ``visited``; a move after ``moves_left`` runs out raises
    the skill's timeout."""

    def __init__(self, moves_left: int = 100, sighting=SIGHTING) -> None:
        self.source = "camera"
        self.sighting = sighting
        self.detector = SimpleNamespace(scene=SimpleNamespace(patches=dict(PATCHES)))
        self.visited: list = []
        self.centred = 0
        self.moves_left = moves_left

    def move(self, ctx, pose) -> None:
        if self.moves_left <= 0:
            raise StepBudgetExceeded("skill timed out")
        self.moves_left -= 1
        self.visited.append(tuple(float(v) for v in np.round(pose, 3)))
        ctx.target_pos = np.asarray(pose, dtype=float)

    def _view_group(self, ctx, prefix, count, found):
        new = 0
        if tuple(np.round(ctx.target_pos, 3)) == self.sighting:
            for k in range(2):
                found[f"{prefix}{len(found)}"] = np.array([0.25 + 0.05 * k, 0.40, 0.0])
            new = 2
        return [SimpleNamespace(touches_border=False)] * min(len(found), 1), new

    def _centre_on_group(self, ctx, prefix, count, found):
        self.centred += 1
        self.move(ctx, (0.27, 0.42, 0.42))
        while len(found) < count:
            found[f"{prefix}{len(found)}"] = np.array([0.22 + 0.02 * len(found), 0.45, 0.0])


def _ctx(camera: _Camera, monkeypatch) -> SimpleNamespace:
    for module in (dirt_patch, goals):
        monkeypatch.setattr(module, "transport_to", lambda ctx, dmp, pose, *a, **k: camera.move(ctx, pose))
    memory = SkillMemory(free_layout=True)
    memory.survey_dmp = object()
    radii = {"dirt_left": DIRT_PATCH_RADIUS, "dirt_right": DIRT_PATCH_RADIUS}
    spec = SimpleNamespace(markers=radii, dirt_patches={}, dirt_sets=lambda: [])
    # where the mop's fetch leaves the arm (seed 2016: the mop at (0.26, -0.38))
    return SimpleNamespace(
        memory=memory,
        goals=camera,
        target_pos=np.array([0.26, -0.38, 0.4]),
        env=SimpleNamespace(spec_task=spec),
    )


def test_a_sided_patch_is_searched_from_its_side_nearest_first_until_a_spot_is_seen(monkeypatch) -> None:
    camera = _Camera()
    spots = locate_patch(_ctx(camera, monkeypatch), "dirt_left", 8)
    assert len(spots) == 8 and camera.centred == 1
    # (0.45, 0.0) on the way, the sighting, the next view adds none: the centre view; no view of the right side,
    # nor the single task's patch views (before: the 4 of PATCH_SURVEY, then the table-wide survey in its order)
    assert camera.visited == [(0.45, 0.0, 0.42), SIGHTING, (0.36, 0.3, 0.42), (0.27, 0.42, 0.42)]
    assert not set(camera.visited) & set(PATCH_SURVEY)


def test_a_patch_its_sides_views_do_not_see_is_searched_for_table_wide(monkeypatch) -> None:
    camera = _Camera(sighting=SURVEY_POSES[3])  # seen from a view of the other side only (a misplaced patch)
    spots = locate_patch(_ctx(camera, monkeypatch), "dirt_left", 8)
    assert len(spots) == 8 and SURVEY_POSES[3] in camera.visited
    assert camera.visited[:4] == [(0.45, 0.0, 0.42), (0.45, 0.18, 0.42), (0.36, 0.3, 0.42), EDGE_POSES[0]]


def test_the_views_of_a_patch_are_those_of_its_side() -> None:
    left = dirt_patch.patch_views(PATCHES["dirt_left"], DIRT_PATCH_RADIUS)
    right = dirt_patch.patch_views(PATCHES["dirt_right"], DIRT_PATCH_RADIUS)
    assert all(p[1] >= 0.0 for p in left) and all(p[1] <= 0.0 for p in right)
    assert set(EDGE_POSES) <= set(left) and (0.45, 0.0, 0.42) in left and (0.45, 0.0, 0.42) in right
    assert set(left) | set(right) == set(SURVEY_POSES) | set(EDGE_POSES)


@pytest.mark.parametrize("moves", [1, 2])
def test_a_search_cut_short_by_the_timeout_is_gone_on_with_by_the_retry(monkeypatch, moves) -> None:
    """Out of time on the way to the sighting (1 move) the retry searches on, from the spots seen none; out of
    time after it (2 moves) it goes on from the 2 spots seen, with no survey view again."""
    camera = _Camera(moves_left=moves)
    ctx = _ctx(camera, monkeypatch)
    with pytest.raises(StepBudgetExceeded):
        locate_patch(ctx, "dirt_left", 8)
    seen = len(ctx.memory.patch_seen["dirt_left"])
    assert seen == (0 if moves == 1 else 2)
    camera.moves_left, camera.visited = 100, []
    spots = locate_patch(ctx, "dirt_left", 8)
    assert len(spots) == 8
    if seen:
        assert camera.visited == [(0.27, 0.42, 0.42)]
    else:
        assert camera.visited[-3:] == [SIGHTING, (0.36, 0.3, 0.42), (0.27, 0.42, 0.42)]


def test_a_retry_after_a_complete_search_goes_straight_to_the_patch(monkeypatch) -> None:
    camera = _Camera()
    ctx = _ctx(camera, monkeypatch)
    locate_patch(ctx, "dirt_left", 8)  # the reach's first attempt, timed out after its search (seed 2003)
    camera.visited = []
    assert len(locate_patch(ctx, "dirt_left", 8)) == 8 and camera.visited == [] and camera.centred == 1


def test_the_reach_timeout_starts_after_the_mop_fetch(monkeypatch) -> None:
    """A fetch of 300 steps leaves the reach's search and approach their 400 (20 s at 0.05 s per step)."""
    left = []

    def fetch(ctx, tool, dmp, speed):
        ctx.steps += 300
        ctx.memory.held = tool

    monkeypatch.setattr(grasping, "fetch_tool", fetch)
    monkeypatch.setattr(
        grasping, "reach_patch", lambda ctx, skill, role: left.append(ctx.skill_deadline - ctx.steps)
    )
    spec = SimpleNamespace(
        objects={"mop": "mop"}, dirt_sets=lambda: [SimpleNamespace(role="dirt_left")], start_holding=None
    )
    ctx = SimpleNamespace(
        steps=0,
        skill=None,
        skill_deadline=None,
        memory=SkillMemory(free_layout=True),
        env=SimpleNamespace(spec_task=spec, control_dt=0.05),
    )
    reach = grasping.Reach(dmps={"transport": None})
    assert reach.execute(ctx, SimpleNamespace(object="dirt_left")).ok
    assert left == [400]


def test_seed_2016s_chained_cleaning_of_a_far_patch_fits_the_chain_budget() -> None:
    """The whole episode (camera): before, its reach timed out in the survey, searched again in the retry and took
    727 of the 750 steps."""
    from robosubtask_cli.chain_rollout import chain_episode

    row = chain_episode((1, 2016, "camera", None, False))
    assert str(row["chain"]) == "cleaning(dirt_left)"
    reach = row["steps"][0]
    assert row["success"] and reach["retries"] == 0 and reach["steps"] < 400
