"""A free layout's carry to a pour start at the reach's edge keeps its base above the objects standing near the
way (skills.primitives.transport.WAY_GAP): the height the arm reaches over both ends there left the base 12 cm
high, and the carried bottle swept the green bottle standing on its coaster between the pick and the pour start
over (execution layout 2289473672; 2383560814 likewise)."""

from __future__ import annotations

import os

import numpy as np
import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

from robosubtask_env.catalog import get_kind  # noqa: E402
from robosubtask_env.env import RoboSubtaskEnv  # noqa: E402
from skills.executor import start_memory  # noqa: E402
from skills.library import default_library  # noqa: E402
from skills.primitives import ExecutionContext  # noqa: E402
from skills.primitives import goals as goals_module  # noqa: E402
from skills.primitives.memory import ObjectEstimate  # noqa: E402
from skills.primitives.pour_pose import _gripper_quat  # noqa: E402
from skills.primitives.transport import SAFE_HEIGHT, WAY_GAP, carry_height  # noqa: E402

#: The layout's carry (world, m): the teal bottle lifted where it stood, the pour start beside the red cup at
#: the lateral edge, the green bottle on the blue coaster between them, and the pour's yaw (rad).
START, GOAL, NEIGHBOUR, YAW = (0.492, 0.23, 0.251), (0.508, 0.483, 0.156), (0.516, 0.387, 0.0), 1.5 * np.pi


@pytest.mark.parametrize("reach_down", [True, False])
def test_the_carry_to_an_edge_pour_start_clears_a_bottle_near_the_way(reach_down: bool) -> None:
    env = RoboSubtaskEnv("chain", action_mode="ee_abs")
    try:
        obs, info = env.reset(seed=2289473672, options={"chain_length": 3})
        ctx = ExecutionContext(env=env, goals=goals_module.CameraGoals(env), obs=obs, info=info, max_steps=10)
        start_memory(ctx, default_library(), free_layout=True)
        ctx.memory.held = "teal_bottle"
        ctx.memory.estimates["green_bottle"] = ObjectEstimate(
            "green_bottle", np.array(NEIGHBOUR), None, "camera"
        )
        ctx.target_pos = np.array(START)
        kind = get_kind(env.spec_task.objects["teal_bottle"])
        base = carry_height(ctx, kind, np.array(GOAL), _gripper_quat(ctx, YAW), SAFE_HEIGHT, reach_down)
        top = get_kind("bottle").height
        if reach_down:
            assert base >= top + WAY_GAP
        else:  # the height over both ends: the reason
            assert base < top
    finally:
        env.close()
