"""Cleaning: wipe the dirt spots off the table with the mop held in the gripper, then retract.

The paper's cleaning sequence (reach, wipe, retract) has no pick, so the episode starts with the mop already in
the gripper, held by friction like any other grasp.
"""

from __future__ import annotations

import mujoco

from robosubtask_env import predicates as P
from robosubtask_env.scene import SceneIndex
from robosubtask_env.task import Binding, Region, TaskSpec
from robosubtask_env.tasks.common import grasped, retracted

#: Cleaning succeeds when at least this fraction of the dirt spots was covered by the mop head on the table.
MIN_CLEARED = 0.9
#: Half extent (m) of the rectangular patch the dirt spots are scattered in, around the sampled centre.
DIRT_PATCH_HALF = (0.07, 0.05)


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
)
