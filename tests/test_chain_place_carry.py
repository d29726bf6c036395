"""A free layout's carry to a place from a pour start at the far edge of the reach first rises, on its slant
towards the arm's base, above the known objects near the way (skills.primitives.transport.way_rise): the height
the arm reaches over both ends there left the bottle's base 15 cm high, and it swept the 18-cm mop standing on
the way over (execution layout 3495426590, the from-video benchmark's length-1 episode 1043)."""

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
from skills.primitives.transport import SAFE_HEIGHT, WAY_GAP, carry_height, way_rise  # noqa: E402

#: The episode's carry (world, m): the pinch at the pour start beside the yellow bowl, 0.70 m out, its yaw (rad),
#: the pinch above the pink coaster, and the mop as the camera located it.
START, YAW, GOAL, MOP = (0.689, -0.111, 0.155), np.deg2rad(300.0), (0.395, 0.465, 0.162), (0.579, -0.049, 0.0)


@pytest.fixture()
def ctx():
    env = RoboSubtaskEnv("chain", action_mode="ee_abs")
    obs, info = env.reset(seed=3495426590, options={"chain_length": 1})
    ctx = ExecutionContext(env=env, goals=goals_module.CameraGoals(env), obs=obs, info=info, max_steps=10)
    start_memory(ctx, default_library(), free_layout=True)
    ctx.memory.held = "teal_bottle"
    ctx.target_pos = np.array(START)
    ctx.target_quat = _gripper_quat(ctx, YAW)
    yield ctx
    env.close()


def test_the_carry_from_an_edge_pour_start_rises_above_the_mop_near_the_way(ctx) -> None:
    ctx.memory.estimates["mop"] = ObjectEstimate("mop", np.array(MOP), None, "camera")
    kind = get_kind(ctx.env.spec_task.objects["teal_bottle"])
    top = get_kind("mop").height
    assert carry_height(ctx, kind, np.array(GOAL), None, SAFE_HEIGHT) < top  # over both ends: the reason
    assert way_rise(ctx, kind, np.array(GOAL), None, SAFE_HEIGHT) >= top + WAY_GAP


def test_nothing_near_the_way_leaves_the_rise_as_it_was(ctx) -> None:
    ctx.memory.estimates["mop"] = ObjectEstimate("mop", np.array([0.3, -0.4, 0.0]), None, "camera")
    kind = get_kind(ctx.env.spec_task.objects["teal_bottle"])
    assert way_rise(ctx, kind, np.array(GOAL), None, SAFE_HEIGHT) == SAFE_HEIGHT
