"""Cleaning: wipe the dirt spots off the table with the mop held in the gripper, then retract.

The paper's cleaning sequence (reach, wipe, retract) has no pick, so the episode starts with the mop already in
the gripper, held by friction like any other grasp.
"""

from __future__ import annotations

import mujoco
import numpy as np

from robosubtask_env import predicates as P
from robosubtask_env.rewards import RewardSpec, Shaping, Stage
from robosubtask_env.scene import SceneIndex
from robosubtask_env.task import Binding, Region, TaskSpec
from robosubtask_env.tasks.common import RETRACT_STAGE, arm_still, grasped, pinch_to_ready, retracted

#: Cleaning succeeds when at least this fraction of the dirt spots was covered by the mop head on the table.
MIN_CLEARED = 0.9
#: Half extent (m) of the rectangular patch the dirt spots are scattered in, around the sampled centre.
DIRT_PATCH_HALF = (0.07, 0.05)
#: The reach is done when the mop head's centre is within this horizontal distance (m) of the dirt spots'
#: centre (the patch's half diagonal is 8.6 cm) ...
REACH_PATCH_RADIUS = 0.1
#: ... and lowered to within this height (m) of the table (held at the ready pose it hangs 15 cm above it),
#: the arm nearly still (:func:`~robosubtask_env.tasks.common.arm_still`).
REACH_HEAD_HEIGHT = 0.13


def evaluate(index: SceneIndex, model: mujoco.MjModel, data: mujoco.MjData) -> dict[str, float | bool]:
    cleared = P.cleared_fraction(data, slice(0, index.spec.dirt_count))
    is_retracted = retracted(index, data)
    return {
        "grasped": grasped(index, data, "mop"),
        "fraction_cleared": cleared,
        "cleaned": cleared >= MIN_CLEARED,
        "retracted": is_retracted,
        "success": cleared >= MIN_CLEARED and is_retracted,
    }


def measure(index: SceneIndex, model: mujoco.MjModel, data: mujoco.MjData) -> dict[str, float | bool]:
    """The reward stages' measures: the mop head over the dirt patch (what the dirt bookkeeping reads: the
    head's pose and the spots'), its distance to the patch, the pinch site's to the ready pose."""
    mop = model.body(index.bodies[index.spec.start_holding]).name  # the instance playing the mop's role
    head = data.geom_xpos[model.geom(f"{mop}_head").id]
    centre = data.mocap_pos[index.dirt_mocap].mean(axis=0)
    offset = head - centre
    return {
        "reached": bool(
            np.hypot(offset[0], offset[1]) <= REACH_PATCH_RADIUS and offset[2] <= REACH_HEAD_HEIGHT
        )
        and arm_still(index, data),
        "head_to_dirt": float(np.linalg.norm(offset)),
        "pinch_to_ready": pinch_to_ready(index, data),
    }


#: Reward stages (reach, wipe, retract) with their dense shaping terms.
REWARDS = RewardSpec(
    stages=(
        Stage("reach", "reached", Shaping("head_to_dirt", 0.1)),
        Stage("wipe", "cleaned", Shaping("fraction_cleared")),
        RETRACT_STAGE,
    ),
    measure=measure,
)

CLEANING = TaskSpec(
    name="cleaning",
    objects={"mop": "mop"},
    markers={"dirt": 0.09},
    regions={"dirt": Region(x=(0.42, 0.56), y=(-0.15, 0.15), yaw=(-0.4, 0.4))},
    start_holding="mop",
    dirt_count=8,
    evaluate=evaluate,
    bindings=(Binding("dirt"), Binding("mop", "dirt"), Binding()),  # reach, wipe, retract
    max_episode_steps=500,
    rewards=REWARDS,
)
