"""Predicates shared by several tasks, phrased on a :class:`~robosubtask_env.scene.SceneIndex`."""

from __future__ import annotations

import mujoco
import numpy as np

from robosubtask_env import predicates as P
from robosubtask_env.rewards import Shaping, Stage
from robosubtask_env.scene import SceneIndex

#: Placement region radius (m) and the object speed (m/s) below which it counts as resting.
PLACE_RADIUS = 0.05
REST_SPEED = 0.05


def retracted(index: SceneIndex, data: mujoco.MjData) -> bool:
    """The tool is back at its ``ready`` pose (2 cm, 10 deg) and the arm nearly still."""
    return P.at_pinch_pose(
        data, index.pinch_site, index.ready_pinch_pos, index.ready_pinch_mat, data.qvel[index.arm_dof]
    )


def placed(index: SceneIndex, model: mujoco.MjModel, data: mujoco.MjData, role: str, marker: str) -> bool:
    """``role`` rests upright inside the ``marker`` region and the gripper has let go of it."""
    body = index.bodies[role]
    centre = data.mocap_pos[index.markers[marker]]
    speed = float(np.linalg.norm(data.cvel[body, 3:]))
    return (
        P.placed_in_region(data, body, centre, PLACE_RADIUS)
        and P.is_upright(data, body)
        and P.is_released(data, index.geoms[role], index.gripper_geoms)
        and speed <= REST_SPEED
    )


def grasped(index: SceneIndex, data: mujoco.MjData, role: str) -> bool:
    """Both finger pads touch ``role``."""
    return P.is_grasped(data, index.geoms[role], index.left_pad, index.right_pad)


# ------------------------------------------------------------------------------ reward stages' measures
# The measures below read the same state as the predicates above (body and site poses, finger contacts): the
# reward stages of :mod:`robosubtask_env.rewards` name them, and each task's ``measure`` puts them together.

#: A reach is done when the pinch site is within this horizontal distance (m) of the object's axis (its body
#: origin, the centre of its base, which :func:`placed` reads too) ...
REACH_RADIUS = 0.02
#: ... and above its base by no more than this (m; the skills' pre-grasp poses are 17-23 cm up), with the
#: arm's joints slower than :data:`REACH_REST_SPEED` (rad/s): the gripper waits over the object, ready to
#: descend (a tool sweeping past does not count).
REACH_HEIGHT = 0.3
REACH_REST_SPEED = 0.5

#: The reward stages every pick task starts with (the measures of :func:`approach_measures`) ...
PICK_STAGES = (
    Stage("reach", "reached", Shaping("pinch_to_object", 0.1)),
    Stage("pick", "grasped", Shaping("pinch_to_object", 0.05)),
)
#: ... and every task's last stage: its success predicate, shaped by the way back to the ready pose.
RETRACT_STAGE = Stage("retract", "success", Shaping("pinch_to_ready", 0.1), final=True)


def arm_still(index: SceneIndex, data: mujoco.MjData) -> bool:
    """Every arm joint slower than :data:`REACH_REST_SPEED`."""
    return float(np.max(np.abs(data.qvel[index.arm_dof]))) <= REACH_REST_SPEED


def pinch_to_ready(index: SceneIndex, data: mujoco.MjData) -> float:
    """Distance (m) of the pinch site from its ``ready`` position (what :func:`retracted` reads)."""
    return float(np.linalg.norm(data.site_xpos[index.pinch_site] - index.ready_pinch_pos))


def approach_measures(index: SceneIndex, data: mujoco.MjData, role: str) -> dict[str, float | bool]:
    """``reached`` (the pinch site waits over ``role``), ``pinch_to_object`` and ``pinch_to_ready`` (m)."""
    pinch = data.site_xpos[index.pinch_site]
    offset = pinch - data.xpos[index.bodies[role]]
    return {
        "reached": bool(np.hypot(offset[0], offset[1]) <= REACH_RADIUS and 0.0 <= offset[2] <= REACH_HEIGHT)
        and arm_still(index, data),
        "pinch_to_object": float(np.linalg.norm(offset)),
        "pinch_to_ready": pinch_to_ready(index, data),
    }


def carried_over(
    index: SceneIndex, data: mujoco.MjData, role: str, goal: np.ndarray, radius: float
) -> tuple[bool, float]:
    """Whether ``role`` is grasped with its base within ``radius`` (m) of ``goal`` in the table plane, and that
    horizontal distance (m)."""
    base = data.xpos[index.bodies[role]]
    horizontal = float(np.hypot(*(base[:2] - goal[:2])))
    return horizontal <= radius and grasped(index, data, role), horizontal
