"""Predicates shared by several tasks, phrased on a :class:`~robosubtask_env.scene.SceneIndex`."""

from __future__ import annotations

import mujoco
import numpy as np

from robosubtask_env import predicates as P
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
