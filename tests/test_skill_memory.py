"""What the skills pass on to later steps: one typed record (ctx.memory), filled by the steps that know it."""

from __future__ import annotations

import numpy as np
import pytest

from robosubtask_env.catalog import get_kind
from robosubtask_env.env import RoboSubtaskEnv
from skills.library import default_library
from skills.primitives import (
    Binding,
    CameraGoals,
    ExecutionContext,
    GroundTruthGoals,
    ObjectEstimate,
    SkillMemory,
)
from skills.primitives.memory import PLACED


@pytest.fixture(scope="module")
def library():
    return default_library()


def _context(task: str, seed: int, goals=None) -> tuple[RoboSubtaskEnv, ExecutionContext]:
    env = RoboSubtaskEnv(task, action_mode="ee_abs")
    obs, info = env.reset(seed=seed)
    goals = goals(env) if goals else GroundTruthGoals()
    return env, ExecutionContext(env=env, goals=goals, obs=obs, info=info, max_steps=600)


def test_reach_and_pick_record_the_estimates_the_grasp_and_the_held_role(library):
    env, ctx = _context("pick_place", 2)
    assert ctx.memory == SkillMemory()
    assert library.get("reach").execute(ctx, Binding("object", scan=("place",))).ok
    assert set(ctx.memory.estimates) == {"object", "place"}
    assert all(isinstance(e, ObjectEstimate) for e in ctx.memory.estimates.values())
    assert ctx.memory.grasp_quat is not None and ctx.memory.held is None
    assert library.get("pick").execute(ctx, Binding("object")).ok
    assert ctx.memory.held == "object"
    env.close()


def test_steps_out_of_order_fail_with_a_reason(library):
    env, ctx = _context("pick_pour", 0)
    pick = library.get("pick").execute(ctx, Binding("source"))
    assert not pick.ok and "pick before reach" in pick.reason and pick.steps == 0
    pour = library.get("pour").execute(ctx, Binding("source", "target"))
    assert not pour.ok and "move to the cup first" in pour.reason
    env.close()
    env, ctx = _context("cleaning", 0)
    wipe = library.get("wipe").execute(ctx, Binding("mop", "dirt"))
    assert not wipe.ok and "dirt patch located" in wipe.reason
    env.close()


def test_cleaning_reach_records_the_patch_and_the_tool_calibration(library):
    env, ctx = _context("cleaning", 1)
    assert library.get("reach").execute(ctx, Binding("dirt")).ok
    patch = ctx.memory.patch
    assert patch is not None and ctx.memory.patch_spots == env.spec_task.dirt_count
    np.testing.assert_allclose(patch.rot @ patch.rot.T, np.eye(2), atol=1e-12)
    assert patch.a[0] < patch.a[1] and patch.b[0] < patch.b[1]
    assert ctx.memory.head_offset == get_kind("mop").grasp_height
    env.close()


def test_camera_perception_needs_the_survey_dmp():
    env, ctx = _context("cleaning", 0, goals=CameraGoals)
    with pytest.raises(ValueError, match="ctx.memory.survey_dmp"):  # the dirt search moves between views
        ctx.goals.locate_group(ctx, "dirt", env.spec_task.dirt_count)
    assert ctx.steps == 0
    ctx.goals.close()
    env.close()


def test_a_moved_object_is_known_where_it_was_set_down_and_its_old_sightings_are_forgotten():
    memory = SkillMemory()
    memory.estimates["box"] = ObjectEstimate("box", np.array([0.40, 0.06, 0.0]), 1.2, "camera")
    memory.neighbours["box"] = ObjectEstimate("box", np.array([0.44, 0.40, 0.0]), None, "camera")
    memory.neighbours["box#1"] = ObjectEstimate("box", np.array([0.30, 0.30, 0.0]), None, "camera")
    memory.neighbours["red_cup"] = ObjectEstimate("red_cup", np.array([0.6, 0.0, 0.0]), None, "camera")
    memory.moved("box", np.array([0.49, 0.40, 0.002]))
    assert memory.estimates["box"].source == PLACED
    np.testing.assert_allclose(memory.estimates["box"].position, [0.49, 0.40, 0.002])
    assert set(memory.neighbours) == {"red_cup"}
    memory.moved("red_cup", None)  # handed over: no longer on the table
    assert "red_cup" not in memory.estimates and not memory.neighbours


def test_place_records_where_the_object_now_stands_and_give_forgets_it(library):
    env, ctx = _context("pick_place", 2)
    for step, binding in [
        ("reach", Binding("object", scan=("place",))),
        ("pick", Binding("object")),
        ("move", Binding("object", "place")),
        ("place", Binding("object", "place")),
    ]:
        assert library.get(step).execute(ctx, binding).ok, step
    est = ctx.memory.estimates["object"]
    true = env.data.xpos[env.index.bodies["object"]]
    assert est.source == PLACED and np.linalg.norm(est.position[:2] - true[:2]) < 0.01
    env.close()
    env, ctx = _context("pick_give", 0)
    for step, binding in [
        ("reach", Binding("object")),
        ("pick", Binding("object")),
        ("give", Binding("object", "hand")),
    ]:
        assert library.get(step).execute(ctx, binding).ok, step
    assert "object" not in ctx.memory.estimates and "hand" in ctx.memory.estimates
    env.close()
