"""Pick & place: move the syrup bottle onto the green target disc, then retract."""

from __future__ import annotations

import mujoco
import numpy as np

from robosubtask_env.rewards import RewardSpec, Shaping, Stage
from robosubtask_env.scene import SceneIndex
from robosubtask_env.task import Binding, Region, TaskSpec
from robosubtask_env.tasks.common import (
    PICK_STAGES,
    PLACE_RADIUS,
    RETRACT_STAGE,
    approach_measures,
    carried_over,
    grasped,
    placed,
    retracted,
)


def evaluate(index: SceneIndex, model: mujoco.MjModel, data: mujoco.MjData) -> dict[str, float | bool]:
    is_placed = placed(index, model, data, "object", "place")
    is_retracted = retracted(index, data)
    return {
        "grasped": grasped(index, data, "object"),
        "placed": is_placed,
        "retracted": is_retracted,
        "success": is_placed and is_retracted,
    }


def measure(index: SceneIndex, model: mujoco.MjModel, data: mujoco.MjData) -> dict[str, float | bool]:
    """The reward stages' measures: the reach, the bottle carried over its place, distances to go."""
    place = data.mocap_pos[index.markers["place"]]
    over, _ = carried_over(index, data, "object", place, PLACE_RADIUS)
    return {
        **approach_measures(index, data, "object"),
        "over_place": over,
        "object_to_place": float(np.linalg.norm(data.xpos[index.bodies["object"]] - place)),
    }


#: Reward stages (reach, pick, move, place, retract) with their dense shaping terms.
REWARDS = RewardSpec(
    stages=(
        *PICK_STAGES,
        Stage("move", "over_place", Shaping("object_to_place", 0.1)),
        Stage("place", "placed", Shaping("object_to_place", 0.05)),
        RETRACT_STAGE,
    ),
    measure=measure,
)

PICK_PLACE = TaskSpec(
    name="pick_place",
    objects={"object": "syrup", "distractor": "box"},
    markers={"place": PLACE_RADIUS},
    regions={
        "object": Region(x=(0.38, 0.58), y=(0.08, 0.28)),
        "place": Region(x=(0.38, 0.58), y=(-0.28, -0.08), yaw=(0.0, 0.0)),
        "distractor": Region(x=(0.55, 0.65), y=(-0.15, 0.15)),
    },
    evaluate=evaluate,
    bindings=(  # reach, pick, move, place, retract
        Binding("object", scan=("place",)),
        Binding("object"),
        Binding("object", "place"),
        Binding("object", "place"),
        Binding(),
    ),
    max_episode_steps=500,
    rewards=REWARDS,
)
