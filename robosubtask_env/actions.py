"""Action modes of the task envs: their spaces, validation and decoding into arm targets.

``ee_delta`` (default), Box(7): ``[dx, dy, dz, rx, ry, rz, gripper]``. The first six are in [-1, 1] and scale to
a translation of up to :data:`MAX_DELTA_POS` m and a rotation (axis-angle, world frame) of up to
:data:`MAX_DELTA_ROT` rad per control step, applied to the env's current pinch-site *target* (so a zero action
holds the pose). ``gripper`` is in [0, 1]: 0 = open (85 mm), 1 = closed.

``ee_abs``, Box(8): ``[x, y, z, qw, qx, qy, qz, gripper]``, an absolute pinch-site target in the world frame
(position inside :data:`WORKSPACE_LOW`/:data:`WORKSPACE_HIGH`, quaternion normalised by the env).

``joint``, Box(8): seven joint-angle targets (rad, within the joint limits; ±2π on the continuous joints) and
the gripper command. The env rate-limits them to the Gen3's joint speeds.

Every mode: actions outside the Box are clipped to it; an action of the wrong shape or with NaN/inf raises
``ValueError`` naming the problem; a zero quaternion in ``ee_abs`` raises too.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from gymnasium import spaces

ACTION_MODES = ("ee_delta", "ee_abs", "joint")
MAX_DELTA_POS = 0.05
MAX_DELTA_ROT = 0.3
WORKSPACE_LOW = np.array([0.05, -0.65, 0.0])
WORKSPACE_HIGH = np.array([0.85, 0.65, 0.75])
JOINT_RANGE = 2 * np.pi


@dataclass(frozen=True)
class ArmCommand:
    """A decoded action: either a Cartesian pinch target (world frame) or joint targets, and the gripper."""

    gripper: float
    position: np.ndarray | None = None
    quaternion: np.ndarray | None = None
    joints: np.ndarray | None = None


def action_space(mode: str, joint_limits: np.ndarray) -> spaces.Box:
    """The Box for ``mode``; ``joint_limits`` is (7, 2) with ±inf on the continuous joints."""
    if mode == "ee_delta":
        low = np.array([-1.0] * 6 + [0.0])
        high = np.ones(7)
    elif mode == "ee_abs":
        low = np.concatenate([WORKSPACE_LOW, -np.ones(4), [0.0]])
        high = np.concatenate([WORKSPACE_HIGH, np.ones(4), [1.0]])
    elif mode == "joint":
        lim = np.clip(joint_limits, -JOINT_RANGE, JOINT_RANGE)
        low = np.concatenate([lim[:, 0], [0.0]])
        high = np.concatenate([lim[:, 1], [1.0]])
    else:
        raise ValueError(f"unknown action_mode {mode!r}; expected one of {ACTION_MODES}")
    return spaces.Box(low=low.astype(np.float32), high=high.astype(np.float32), dtype=np.float32)


def validate_and_clip(action: object, space: spaces.Box) -> np.ndarray:
    """Return ``action`` as float64 clipped to ``space``; raise ``ValueError`` on bad shape or non-finite values."""
    arr = np.asarray(action, dtype=np.float64)
    if arr.shape != space.shape:
        raise ValueError(f"action has shape {arr.shape}, expected {space.shape}")
    bad = ~np.isfinite(arr)
    if bad.any():
        raise ValueError(
            f"action has non-finite values at indices {np.flatnonzero(bad).tolist()}: {arr.tolist()}"
        )
    return np.clip(arr, space.low, space.high)


def decode(mode: str, action: np.ndarray, current_pos: np.ndarray, current_quat: np.ndarray) -> ArmCommand:
    """Turn a clipped action into an :class:`ArmCommand`, relative to the current target for ``ee_delta``."""
    gripper = float(action[-1])
    if mode == "joint":
        return ArmCommand(gripper=gripper, joints=action[:7].copy())
    if mode == "ee_abs":
        quat = action[3:7]
        norm = np.linalg.norm(quat)
        if norm < 1e-6:
            raise ValueError("ee_abs action has a zero quaternion (indices 3-6)")
        return ArmCommand(gripper=gripper, position=action[:3].copy(), quaternion=quat / norm)
    position = np.clip(current_pos + MAX_DELTA_POS * action[:3], WORKSPACE_LOW, WORKSPACE_HIGH)
    rotvec = MAX_DELTA_ROT * action[3:6]
    delta = np.empty(4)
    mujoco.mju_axisAngle2Quat(delta, rotvec / (np.linalg.norm(rotvec) or 1.0), float(np.linalg.norm(rotvec)))
    quat = np.empty(4)
    mujoco.mju_mulQuat(quat, delta, current_quat)
    return ArmCommand(gripper=gripper, position=position, quaternion=quat / np.linalg.norm(quat))
