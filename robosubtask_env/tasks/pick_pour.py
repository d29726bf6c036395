"""Pick & pour: pour the bottle's liquid particles into the cup, put the bottle on its spot, retract."""

from __future__ import annotations

import mujoco
import numpy as np

from robosubtask_env import predicates as P
from robosubtask_env.catalog import BOTTLE_SHAPE, CUP_SHAPE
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

#: A pour succeeds when at least this fraction of the particles ends in the cup ...
POUR_MIN_IN_TARGET = 0.70
#: ... and no more than this fraction is spilled outside both containers.
POUR_MAX_SPILLED = 0.15
#: The bottle counts as moved to the cup when its base is within this horizontal distance (m) of the cup's:
#: a pour starts with the bottle beside the cup (outer radii 3.1 + 4.6 cm), its mouth over the rim.
POUR_NEAR = 0.12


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


def measure(index: SceneIndex, model: mujoco.MjModel, data: mujoco.MjData) -> dict[str, float | bool]:
    """The reward stages' measures: the reach, the bottle carried to the cup and over its place, distances."""
    cup = data.xpos[index.bodies["target"]]
    place = data.mocap_pos[index.markers["place"]]
    at_cup, to_cup = carried_over(index, data, "source", cup, POUR_NEAR)
    over_place, _ = carried_over(index, data, "source", place, PLACE_RADIUS)
    return {
        **approach_measures(index, data, "source"),
        "at_cup": at_cup,
        "source_to_cup": to_cup,
        "over_place": over_place,
        "source_to_place": float(np.linalg.norm(data.xpos[index.bodies["source"]] - place)),
    }


#: Reward stages (reach, pick, move, pour, move, place, retract) with their dense shaping terms.
REWARDS = RewardSpec(
    stages=(
        *PICK_STAGES,
        Stage("move", "at_cup", Shaping("source_to_cup", 0.1)),
        Stage("pour", "poured", Shaping("fraction_in_target")),
        Stage("move", "over_place", Shaping("source_to_place", 0.1)),
        Stage("place", "placed", Shaping("source_to_place", 0.05)),
        RETRACT_STAGE,
    ),
    measure=measure,
)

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
    rewards=REWARDS,
)
