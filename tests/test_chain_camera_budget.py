"""The camera in the chain scene: survey order, a reach retry's scan, the chain episode's time limit, the
obstacles seen beside a located object, a patch between the survey views."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from robosubtask_env.catalog import get_kind
from robosubtask_env.env import RoboSubtaskEnv
from robosubtask_env.task import Binding
from robosubtask_env.tasks import get_task
from robosubtask_env.tasks.chain_scene import CHAIN_MAX_STEPS, CHAIN_TIME_FACTOR, SINGLE_TASKS
from skills.executor import start_memory, unscanned
from skills.library import default_library
from skills.plan import chain_plan
from skills.primitives import CameraGoals, ExecutionContext, GroundTruthGoals, SkillFailure
from skills.primitives.dirt_patch import PATCH_SURVEY, locate_patch
from skills.primitives.goals import SURVEY_POSES, survey_order
from skills.primitives.memory import ObjectEstimate

#: An object seen obliquely and cut off by the image border, not servoed on: its blob's base point is off by up to
#: this beyond its footprint (m; as tests/test_perception_chain.py's SURVEY_TOL).
OBLIQUE = 0.03


def _ctx(free: bool, at) -> SimpleNamespace:
    return SimpleNamespace(memory=SimpleNamespace(free_layout=free), target_pos=np.asarray(at, dtype=float))


def test_the_single_tasks_survey_in_the_fixed_order() -> None:
    order = survey_order(_ctx(False, SURVEY_POSES[-1]), SURVEY_POSES)
    assert [tuple(p) for p in order] == list(SURVEY_POSES)


def test_a_free_layout_surveys_nearest_first_and_visits_every_pose() -> None:
    start = np.array([0.36, -0.35, 0.2])  # near the hand-over corner, far from the first fixed pose
    order = [tuple(float(v) for v in p) for p in survey_order(_ctx(True, start), SURVEY_POSES)]
    assert sorted(order) == sorted(SURVEY_POSES)
    assert order[0] == min(SURVEY_POSES, key=lambda p: np.linalg.norm(np.asarray(p) - start))
    path = lambda seq: sum(np.linalg.norm(np.subtract(a, b)) for a, b in zip([start, *seq], seq))  # noqa: E731
    assert path(order) < path(SURVEY_POSES)


def test_a_reach_retry_skips_the_scan_roles_its_first_attempt_located() -> None:
    old = ObjectEstimate("red_cup", np.zeros(3), None, "camera")
    before = {"red_cup": old, "pink_coaster": old}
    after = {**before, "pink_coaster": ObjectEstimate("pink_coaster", np.ones(3), None, "camera")}
    binding = Binding("green_bottle", scan=("red_cup", "pink_coaster", "blue_coaster"))
    assert unscanned(binding, before, after).scan == ("red_cup", "blue_coaster")
    assert unscanned(binding, before, dict(before)).scan == binding.scan


def test_a_chain_episode_gets_its_tasks_time_limits_times_the_factor_and_the_single_tasks_keep_theirs() -> (
    None
):
    assert {n: get_task(n).max_episode_steps for n in SINGLE_TASKS} == {
        n: s.max_episode_steps for n, s in SINGLE_TASKS.items()
    }
    assert get_task("pick_pour").max_episode_steps == 800 and get_task("cleaning").max_episode_steps == 500
    env = RoboSubtaskEnv("chain", action_mode="ee_abs")
    try:
        _, info = env.reset(seed=3, options={"chain_length": 3})
        tasks = chain_plan(info["chain"]).chain.tasks
        limit = sum(SINGLE_TASKS[t.task].max_episode_steps for t in tasks)
        assert env.spec_task.max_episode_steps == int(CHAIN_TIME_FACTOR * limit) > limit
    finally:
        env.close()
    assert CHAIN_MAX_STEPS == int(CHAIN_TIME_FACTOR * 4 * SINGLE_TASKS["pick_pour"].max_episode_steps)


def _camera_context(seed: int, length: int):
    env = RoboSubtaskEnv("chain", action_mode="ee_abs")
    obs, info = env.reset(seed=seed, options={"chain_length": length})
    goals = CameraGoals(env)
    ctx = ExecutionContext(env=env, goals=goals, obs=obs, info=info, max_steps=10_000)
    start_memory(ctx, default_library(), free_layout=True)
    return env, goals, ctx


def test_the_camera_keeps_the_objects_it_saw_beside_a_located_one_as_obstacles() -> None:
    # Seed 19 (length 1): the mop stands 16 cm from the red cup; unknown to the pour, the bottle knocked it over.
    env, goals, ctx = _camera_context(19, 1)
    try:
        ctx.memory.estimates["red_cup"] = goals.locate(ctx, "red_cup")
        seen = {e.role: e for e in goals.obstacles(ctx)}
    finally:
        goals.close()
        env.close()
    assert "red_cup" in seen and "mop" in seen
    # a neighbour (perhaps cut off by the image border, seen obliquely) is within its footprint
    for role, est in seen.items():
        radius = get_kind(env.spec_task.objects[role]).footprint_radius
        assert np.linalg.norm(est.position[:2] - ctx.obs["objects"][role][:2]) < radius + OBLIQUE, role


def test_a_free_layout_patch_between_survey_views_is_found_whole() -> None:
    # Seed 7 (length 3): dirt_left lies between the survey views; without the centring views 4 of 8 spots.
    env, goals, ctx = _camera_context(7, 3)
    try:
        spots = goals.locate_group(ctx, "dirt_left", 0)
        truth = GroundTruthGoals().locate_group(ctx, "dirt_left", 0)
    finally:
        goals.close()
        env.close()
    assert len(spots) == len(truth) == 8
    for s in spots:
        assert min(np.linalg.norm(s.position[:2] - t.position[:2]) for t in truth) < 0.01


def test_a_free_layout_patch_far_from_the_single_tasks_views_is_found() -> None:
    # Seed 35 (length 3): dirt_left lies at x 0.26, y 0.46, beyond every view of PATCH_SURVEY (none found).
    env, goals, ctx = _camera_context(35, 3)
    try:
        ctx.memory.group_survey = PATCH_SURVEY
        with pytest.raises(SkillFailure, match="no dirt_left detected"):
            goals.locate_group(ctx, "dirt_left", 0)
        spots = locate_patch(ctx, "dirt_left", 0)
        truth = GroundTruthGoals().locate_group(ctx, "dirt_left", 0)
    finally:
        goals.close()
        env.close()
    assert len(spots) >= 5
    for s in spots:
        assert min(np.linalg.norm(s.position[:2] - t.position[:2]) for t in truth) < 0.01
