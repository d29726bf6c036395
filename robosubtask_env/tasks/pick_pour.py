"""Pick & pour: pour the bottle's liquid particles into the cup, put the bottle on its spot, retract."""

from __future__ import annotations

import mujoco

from robosubtask_env import predicates as P
from robosubtask_env.catalog import BOTTLE_SHAPE, CUP_SHAPE
from robosubtask_env.scene import SceneIndex
from robosubtask_env.task import Binding, Region, TaskSpec
from robosubtask_env.tasks.common import PLACE_RADIUS, grasped, placed, retracted

#: A pour succeeds when at least this fraction of the particles ends in the cup ...
POUR_MIN_IN_TARGET = 0.70
#: ... and no more than this fraction is spilled outside both containers.
POUR_MAX_SPILLED = 0.15


def evaluate(index: SceneIndex, model: mujoco.MjModel, data: mujoco.MjData) -> dict[str, float | bool]:
    f_in, f_src, f_spill = P.particle_fractions(
        data,
        index.particles,
        index.bodies["source"],
        BOTTLE_SHAPE.radius,
        BOTTLE_SHAPE.total_height,
        index.bodies["target"],
        CUP_SHAPE.radius,
        CUP_SHAPE.total_height,
    )
    poured = f_in >= POUR_MIN_IN_TARGET and f_spill <= POUR_MAX_SPILLED
    is_placed = placed(index, model, data, "source", "place")
    is_retracted = retracted(index, data)
    return {
        "grasped": grasped(index, data, "source"),
        "fraction_in_target": f_in,
        "fraction_in_source": f_src,
        "fraction_spilled": f_spill,
        "poured": poured,
        "placed": is_placed,
        "retracted": is_retracted,
        "success": poured and is_placed and is_retracted,
    }


PICK_POUR = TaskSpec(
    name="pick_pour",
    objects={"source": "bottle", "target": "cup", "distractor": "bowl"},
    markers={"place": PLACE_RADIUS},
    regions={
        "source": Region(x=(0.38, 0.55), y=(0.12, 0.28)),
        "target": Region(x=(0.42, 0.58), y=(-0.1, 0.05)),
        "place": Region(x=(0.36, 0.5), y=(-0.3, -0.18), yaw=(0.0, 0.0)),
        "distractor": Region(x=(0.57, 0.63), y=(-0.2, 0.1)),  # beyond the cup, clear of the side approach
    },
    evaluate=evaluate,
    bindings=(  # reach, pick, move, pour, move, place, retract
        Binding("source", scan=("target", "place", "distractor")),
        Binding("source"),
        Binding("source", "target"),
        Binding("source", "target"),
        Binding("source", "place"),
        Binding("source", "place"),
        Binding(),
    ),
    particles=20,
    max_episode_steps=800,
)
