"""The wrist camera's pose from the arm's joint angles: Gen3 forward kinematics plus the fixed hand-eye transform.

A real robot knows its camera pose from its encoders, its kinematic model and a hand-eye calibration, not from
the simulator. :class:`WristCameraPose` keeps a private model of the bare arm (the package's Gen3 MJCF, whose
bracelet carries the camera mount: that mount is the hand-eye transform) and runs MuJoCo's forward kinematics
on it for the measured joint angles. The arm's base mount on the table (a fixed calibration) is read once from
the scene model's body frame; nothing is read from the scene's ``MjData`` except the joint angles.
"""

from __future__ import annotations

import mujoco
import numpy as np
from numpy.typing import NDArray

from robosubtask_env import gen3

__all__ = ["WristCameraPose"]


class WristCameraPose:
    """World pose of ``camera`` for given arm joint angles (radians, Kortex order)."""

    def __init__(self, scene_model: mujoco.MjModel, camera: str = gen3.WRIST_CAMERA) -> None:
        self._model = gen3.load_gen3_spec().compile()
        self._data = mujoco.MjData(self._model)
        cam = self._model.camera(camera).id
        if self._model.cam_mode[cam] != mujoco.mjtCamLight.mjCAMLIGHT_FIXED:
            raise ValueError(f"camera {camera!r} is not rigidly mounted on its body")
        self._mount_body = int(self._model.cam_bodyid[cam])
        mount = np.empty(9)
        mujoco.mju_quat2Mat(mount, self._model.cam_quat[cam])
        #: The hand-eye transform: the camera's pose in its mounting link's frame.
        self.mount_pos = self._model.cam_pos[cam].copy()
        self.mount_rot = mount.reshape(3, 3)
        self._qpos = self._model.jnt_qposadr[[self._model.joint(n).id for n in gen3.JOINT_NAMES]]
        self._arm_base = self._model.body(gen3.BASE_BODY).id
        base = scene_model.body(gen3.BASE_BODY).id
        if scene_model.body_parentid[base] != 0:
            raise ValueError(f"{gen3.BASE_BODY} must be mounted on the world body to have a fixed pose")
        rot = np.empty(9)
        mujoco.mju_quat2Mat(rot, scene_model.body_quat[base])
        #: The base's world pose (the mount calibration): position (3,), rotation (3, 3).
        self.base_pos = scene_model.body_pos[base].copy()
        self.base_rot = rot.reshape(3, 3)

    def in_base(self, q: NDArray) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Camera position and rotation (camera axes as columns) in the arm's base frame."""
        q = np.asarray(q, dtype=float)
        if q.shape != (7,) or not np.all(np.isfinite(q)):
            raise ValueError(f"joint angles must be 7 finite values, got shape {q.shape}")
        self._data.qpos[self._qpos] = q
        mujoco.mj_kinematics(self._model, self._data)
        b_pos, b_rot = self._data.xpos[self._arm_base], self._data.xmat[self._arm_base].reshape(3, 3)
        link_pos, link_rot = (
            self._data.xpos[self._mount_body],
            self._data.xmat[self._mount_body].reshape(3, 3),
        )
        c_pos, c_rot = link_pos + link_rot @ self.mount_pos, link_rot @ self.mount_rot
        return b_rot.T @ (c_pos - b_pos), b_rot.T @ c_rot

    def in_world(self, q: NDArray) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Camera position and rotation in the world frame (through the base mount)."""
        pos, rot = self.in_base(q)
        return self.base_rot @ pos + self.base_pos, self.base_rot @ rot
