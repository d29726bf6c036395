"""Pick & place: move the syrup bottle onto the green target disc, then retract."""

from __future__ import annotations

import mujoco

from robosubtask_env.scene import SceneIndex
from robosubtask_env.task import Binding, Region, TaskSpec
from robosubtask_env.tasks.common import PLACE_RADIUS, grasped, placed, retracted


def evaluate(index: SceneIndex, model: mujoco.MjModel, data: mujoco.MjData) -> dict[str, float | bool]:
    is_placed = placed(index, model, data, "object", "place")
    is_retracted = retracted(index, data)
    return {
        "grasped": grasped(index, data, "object"),
        "placed": is_placed,
        "retracted": is_retracted,
        "success": is_placed and is_retracted,
    }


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
)
