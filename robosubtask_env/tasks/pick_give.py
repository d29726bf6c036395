"""Pick & give: hand the box to the human hand, which takes it once the robot opens, then retract."""

from __future__ import annotations

import mujoco
import numpy as np

from robosubtask_env import predicates as P
from robosubtask_env.rewards import RewardSpec, Shaping, Stage
from robosubtask_env.scene import SceneIndex
from robosubtask_env.task import Binding, Region, TaskSpec
from robosubtask_env.tasks.common import PICK_STAGES, RETRACT_STAGE, approach_measures, grasped, retracted


def evaluate(index: SceneIndex, model: mujoco.MjModel, data: mujoco.MjData) -> dict[str, float | bool]:
    given = P.held_by_human(data, index.weld_eq, index.geoms["object"], index.robot_geoms)
    is_retracted = retracted(index, data)
    return {
        "grasped": grasped(index, data, "object"),
        "held_by_human": given,
        "retracted": is_retracted,
        "success": given and is_retracted,
    }


def measure(index: SceneIndex, model: mujoco.MjModel, data: mujoco.MjData) -> dict[str, float | bool]:
    """The reward stages' measures: the reach and the distances to the box and from it to the human hand."""
    hand = data.site_xpos[index.hand_grasp_site]
    return {
        **approach_measures(index, data, "object"),
        "object_to_hand": float(np.linalg.norm(data.xpos[index.bodies["object"]] - hand)),
    }


#: Reward stages (reach, pick, give, retract) with their dense shaping terms.
REWARDS = RewardSpec(
    stages=(
        *PICK_STAGES,
        Stage("give", "held_by_human", Shaping("object_to_hand", 0.1)),
        RETRACT_STAGE,
    ),
    measure=measure,
)

PICK_GIVE = TaskSpec(
    name="pick_give",
    objects={"object": "box"},
    regions={"object": Region(x=(0.4, 0.6), y=(0.0, 0.25))},
    hand_region=((0.4, 0.5), (-0.42, -0.32), (0.22, 0.3)),
    evaluate=evaluate,
    # reach, pick, give, retract
    bindings=(Binding("object", scan=("hand",)), Binding("object"), Binding("object", "hand"), Binding()),
    max_episode_steps=500,
    rewards=REWARDS,
)
