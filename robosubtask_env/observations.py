"""Observation spaces and their construction.

Every observation is a Dict:

- ``robot``: ``qpos`` (7,), ``qvel`` (7,) of the arm joints, ``ee_pos`` (3,) and ``ee_quat`` (4, w x y z) of the
  pinch site in the world frame, ``gripper`` (1,) the opening between the pads in metres.
- ``objects``: one (7,) pose (position, quaternion) per task role: free objects and markers.
- ``images`` (``obs_mode`` ``rgb`` or ``rgbd``): ``<camera>_rgb`` (H, W, 3) uint8 and, for ``rgbd``,
  ``<camera>_depth`` (H, W, 1) float32 metres.
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from robosubtask_env import gen3
from robosubtask_env.cameras import CameraRig
from robosubtask_env.scene import SceneIndex
from robosubtask_env.task import TaskSpec

OBS_MODES = ("state", "rgb", "rgbd")


def _vec(n: int) -> spaces.Box:
    return spaces.Box(-np.inf, np.inf, shape=(n,), dtype=np.float64)


def pose_roles(spec: TaskSpec) -> list[str]:
    """Roles reported under ``objects``: free objects, then markers with a body (not the single-task dirt patch)."""
    return [*spec.objects, *spec.observed_markers]


def observation_space(
    spec: TaskSpec, obs_mode: str, cameras: tuple[str, ...], size: tuple[int, int]
) -> spaces.Dict:
    robot = spaces.Dict(
        {"qpos": _vec(7), "qvel": _vec(7), "ee_pos": _vec(3), "ee_quat": _vec(4), "gripper": _vec(1)}
    )
    parts: dict[str, spaces.Space] = {
        "robot": robot,
        "objects": spaces.Dict({role: _vec(7) for role in pose_roles(spec)}),
    }
    if obs_mode != "state":
        width, height = size
        images: dict[str, spaces.Space] = {}
        for cam in cameras:
            images[f"{cam}_rgb"] = spaces.Box(0, 255, shape=(height, width, 3), dtype=np.uint8)
            if obs_mode == "rgbd":
                images[f"{cam}_depth"] = spaces.Box(0, np.inf, shape=(height, width, 1), dtype=np.float32)
        parts["images"] = spaces.Dict(images)
    return spaces.Dict(parts)


def build_observation(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    index: SceneIndex,
    ee_pose: tuple[NDArray, NDArray],
    obs_mode: str,
    cameras: tuple[str, ...],
    size: tuple[int, int],
    rig: CameraRig | None,
) -> dict[str, Any]:
    """The observation of the live state: ``ee_pose`` is the pinch site's world pose (position, w x y z
    quaternion); images of ``cameras`` at ``size`` (width, height) are rendered by ``rig`` unless ``obs_mode``
    is ``state``."""
    ee_pos, ee_quat = ee_pose
    obs: dict[str, Any] = {
        "robot": {
            "qpos": data.qpos[index.arm_qpos].copy(),
            "qvel": data.qvel[index.arm_dof].copy(),
            "ee_pos": ee_pos,
            "ee_quat": ee_quat,
            "gripper": np.array([gen3.gripper_opening(model, data)]),
        }
    }
    objects = {}
    for role in pose_roles(index.spec):
        if role in index.bodies:
            body = index.bodies[role]
            objects[role] = np.concatenate([data.xpos[body], data.xquat[body]])
        else:
            mocap = index.markers[role]
            objects[role] = np.concatenate([data.mocap_pos[mocap], data.mocap_quat[mocap]])
    obs["objects"] = objects
    if obs_mode != "state" and rig is not None:
        width, height = size
        images = {}
        for cam in cameras:
            images[f"{cam}_rgb"] = rig.rgb(data, cam, width, height)
            if obs_mode == "rgbd":
                images[f"{cam}_depth"] = rig.depth(data, cam, width, height)[..., None]
        obs["images"] = images
    return obs
