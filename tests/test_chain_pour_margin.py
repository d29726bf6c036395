"""A chain pour leaves its container where it stood: the gripper, swinging down as the bottle tilts, stays
above the rim (it pushed the cup 1.9-2.0 cm in almost every ground-truth chain pour before, against the
judge's 2 cm side-effect rule), and the liquid still goes in."""

from __future__ import annotations

import numpy as np

from robosubtask_env.env import RoboSubtaskEnv
from robosubtask_env.tasks.chain_judge import SIDE_EFFECT_DISTANCE
from robosubtask_env.tasks.pick_pour import POUR_MAX_SPILLED, POUR_MIN_IN_TARGET
from skills.executor import execute_plan
from skills.plan import chain_plan

CHAIN = "pick_pour(green_bottle, red_cup, blue_coaster)"


def test_a_chain_pour_fills_the_cup_without_pushing_it() -> None:
    env = RoboSubtaskEnv("chain", action_mode="ee_abs")
    env.reset(seed=6, options={"chain": CHAIN})
    cup = env.index.bodies["red_cup"]
    start = env.data.xpos[cup].copy()
    result = execute_plan(env, chain_plan(CHAIN), seed=6, perception="ground_truth")
    moved = float(np.linalg.norm(env.data.xpos[cup] - start))
    env.close()
    assert result.success, result.failure
    task = result.predicates["tasks"][0]
    assert task["fraction_in_target"] >= POUR_MIN_IN_TARGET and task["fraction_spilled"] <= POUR_MAX_SPILLED
    assert moved < SIDE_EFFECT_DISTANCE / 4, moved  # not just under the judge's rule: clear of it
