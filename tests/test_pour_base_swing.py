"""A free layout's pour yaw keeps the held bottle's base clear as it swings out on the bottle's side while the
bottle tilts (:func:`skills.primitives.pour_pose._base_swing_clear`): chain seed 28's red cup stood on that line
21 cm from the bowl and the base knocked it over; the start gap and the far-side sweep did not see it."""

from __future__ import annotations

import numpy as np
import pytest

from robosubtask_env.catalog import get_kind
from robosubtask_env.env import RoboSubtaskEnv
from skills.primitives import ExecutionContext, GroundTruthGoals
from skills.primitives.memory import ObjectEstimate
from skills.primitives.pour_pose import (
    FULL_TILT,
    _base_swing_clear,
    choose_pour_yaw,
    end_offset,
    pour_direction,
)


@pytest.fixture(scope="module")
def ctx():
    env = RoboSubtaskEnv("chain", action_mode="ee_abs")
    obs, info = env.reset(seed=28, options={"chain_length": 3})
    ctx = ExecutionContext(env=env, goals=GroundTruthGoals(), obs=obs, info=info, max_steps=10)
    ctx.memory.free_layout = True
    yield ctx
    env.close()


def _kind(ctx, role: str):
    return get_kind(ctx.env.spec_task.objects[role])


def _base_out(ctx, cup, yaw: float) -> np.ndarray:
    """Where the teal bottle's base is at full tilt (xy)."""
    along = end_offset(ctx, cup.role)[0] + _kind(ctx, "teal_bottle").height * np.sin(FULL_TILT)
    return cup.position[:2] + along * pour_direction(yaw)[:2]


def test_an_object_where_the_base_swings_out_rules_the_yaw_out(ctx) -> None:
    bowl = ctx.goals.locate(ctx, "yellow_bowl")
    yaw = choose_pour_yaw(ctx, "teal_bottle", bowl)
    assert _base_swing_clear(ctx, "teal_bottle", bowl, yaw)
    bottle = _kind(ctx, "teal_bottle").footprint_radius
    for est in ctx.goals.obstacles(ctx):  # the chosen base keeps clear of every other object's footprint
        if est.role not in ("teal_bottle", "yellow_bowl"):
            gap = np.linalg.norm(_base_out(ctx, bowl, yaw) - est.position[:2])
            assert gap > _kind(ctx, est.role).footprint_radius + bottle
    # Put the red cup (as the resolver knows it) where that base would swing: the yaw is no longer clear.
    where = _base_out(ctx, bowl, yaw)
    known = ctx.goals.obstacles

    def moved(c):
        return [
            ObjectEstimate(e.role, np.array([*where, 0.0]), None, "test") if e.role == "red_cup" else e
            for e in known(c)
        ]

    ctx.goals.obstacles = moved
    try:
        assert not _base_swing_clear(ctx, "teal_bottle", bowl, yaw)
        again = choose_pour_yaw(ctx, "teal_bottle", bowl)
        assert again != yaw and _base_swing_clear(ctx, "teal_bottle", bowl, again)
    finally:
        del ctx.goals.obstacles


def test_seed_28s_red_cup_is_on_the_base_line_of_the_yaw_chosen_before(ctx) -> None:
    """The yaw the camera run chose (225 degrees, before this check) swings the base onto the red cup."""
    bowl = ctx.goals.locate(ctx, "yellow_bowl")
    cup = ctx.goals.locate(ctx, "red_cup")
    before = np.deg2rad(225.0)
    touching = _kind(ctx, "red_cup").footprint_radius + _kind(ctx, "teal_bottle").footprint_radius
    assert np.linalg.norm(_base_out(ctx, bowl, before) - cup.position[:2]) < touching
    assert not _base_swing_clear(ctx, "teal_bottle", bowl, before)
    assert choose_pour_yaw(ctx, "teal_bottle", bowl) != before
