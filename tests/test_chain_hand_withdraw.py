"""The chain scene's human draws a taken object out of the arm's way; the single hand-over task's hand does not."""

from __future__ import annotations

import numpy as np

from robosubtask_env.catalog import get_kind
from robosubtask_env.env import RoboSubtaskEnv
from robosubtask_env.human import WITHDRAW_DISTANCE
from robosubtask_env.predicates import points_in_container
from robosubtask_env.tasks.chain_scene import HAND_WITHDRAW, TABLE_REGION
from skills.executor import execute_plan
from skills.library import default_library
from skills.plan import chain_plan


def test_the_single_hand_over_task_keeps_its_withdrawal() -> None:
    env = RoboSubtaskEnv("pick_give", action_mode="ee_abs")
    try:
        env.reset(seed=0)
        assert env._receiver.withdraw_distance == WITHDRAW_DISTANCE < HAND_WITHDRAW
    finally:
        env.close()


def test_a_bottle_handed_over_in_the_chain_scene_ends_beyond_the_table_edge_full() -> None:
    env = RoboSubtaskEnv("chain", action_mode="ee_abs")
    try:
        _, info = env.reset(seed=0, options={"chain": "pick_give(teal_bottle)"})
        result = execute_plan(
            env, chain_plan(info["chain"]), seed=0, library=default_library(), perception="ground_truth"
        )
        assert result.success, result.failure
        body = env.index.bodies["teal_bottle"]
        where = env.data.xpos[body]
        assert where[1] < TABLE_REGION.y[0]  # out over the table's edge, where no arm motion of a task goes
        shape = get_kind("teal_bottle").container
        pts = env.data.xpos[env.index.particle_sets["teal_bottle"]]
        assert points_in_container(env.data, pts, body, shape.radius, shape.total_height).all()
    finally:
        env.close()


def test_a_hand_over_in_the_chain_scene_carries_the_object_above_the_standing_ones() -> None:
    # Seed 20: the box carried from its pick straight to the hand knocked the green bottle over on the way.
    env = RoboSubtaskEnv("chain", action_mode="ee_abs")
    heights: list[tuple[float, float, float]] = []
    try:
        _, info = env.reset(seed=20, options={"chain": "pick_give(box)"})
        box = env.index.bodies["box"]
        start = env.data.xpos[box].copy()
        tallest = max(get_kind(k).height for k in env.spec_task.objects.values())

        def record(e) -> None:
            if not e.data.eq_active[e.index.hand_welds["box"]]:
                heights.append((*e.data.xpos[box][:2], e.data.xpos[box][2]))

        result = execute_plan(
            env,
            chain_plan(info["chain"]),
            seed=20,
            library=default_library(),
            perception="ground_truth",
            on_step=record,
        )
        assert result.success, result.failure
        hand = env.data.xpos[box].copy()
    finally:
        env.close()
    path = np.array(heights)
    away = np.linalg.norm(path[:, :2] - start[:2], axis=1) > 0.05
    away &= np.linalg.norm(path[:, :2] - hand[:2], axis=1) > 0.25  # the hand drew it back 30 cm
    assert away.any() and path[away, 2].min() > tallest  # its base over every standing object's top
