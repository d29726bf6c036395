"""Rendered wrist-camera frames with oracle labels, for measuring the pixel detector (and for tests).

Each frame: a random layout of a task (``env.reset(seed)``, optionally with the scene variation), the arm posed
by inverse kinematics (set directly, without physics: a test set-up, not a motion) with the tool pointing down
above one of the task's roles from a random height, offset and yaw, then one robot capture (RGB, sensor-model
depth, camera pose from the joint angles) and, from the same state, the oracle's role labels (segmentation).
A tool held at reset moves with the gripper.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from robosubtask_env.ik import ArmIK
from skills.camera_pose import WristCameraPose
from skills.perception import Frame, SegmentationDetector, WristCamera

__all__ = ["LabelledFrame", "pose_tool_down", "wrist_frames"]

#: Pinch-site heights above the viewed role (m), lateral offsets (m) and tool yaws (rad) of the viewpoints.
HEIGHT_RANGE = (0.18, 0.45)
OFFSET = 0.08
YAW_RANGE = 0.6
#: IK iterations to reach a viewpoint and the largest pinch error accepted (m).
IK_ITERATIONS = 80
IK_TOLERANCE = 0.01


@dataclass(frozen=True)
class LabelledFrame:
    """A robot frame and the oracle's labels of the same state (role index per pixel, -1 none)."""

    task: str
    seed: int
    frame: Frame
    labels: NDArray[np.int32]
    roles: tuple[str, ...]


def _viewpoints(env, rng: np.random.Generator) -> list[NDArray]:
    roles = list(env.index.bodies) + list(env.index.markers)
    points = [env.data.xpos[env.index.bodies[r]] if r in env.index.bodies else None for r in roles]
    points = [p if p is not None else env.data.mocap_pos[env.index.markers[r]] for p, r in zip(points, roles)]
    if env.index.hand_mocap >= 0:
        points.append(env.data.mocap_pos[env.index.hand_mocap])
    if len(env.index.dirt_mocap):
        points.append(env.data.mocap_pos[env.index.dirt_mocap].mean(axis=0))
    held = env.spec_task.start_holding
    if held is not None:
        points = [p for p, r in zip(points, [*roles, None, None]) if r != held]
    return [np.asarray(p, dtype=float).copy() for p in points]


def _pose_arm(env, ik: ArmIK, pos: NDArray, quat: NDArray) -> bool:
    """Put the arm at the IK solution for the pinch pose (base frame = world frame in these scenes); a held tool
    keeps its pose relative to the hand."""
    q0 = env.data.qpos[env.index.arm_qpos].copy()
    ik.reset(q0)
    for _ in range(IK_ITERATIONS):
        ik.solve(pos, quat)
    if np.linalg.norm(ik.pinch_pose()[0] - pos) > IK_TOLERANCE:
        return False
    held = env.spec_task.start_holding
    if held is not None:
        site = env.index.pinch_site
        rot0 = env.data.site_xmat[site].reshape(3, 3).copy()
        rel = rot0.T @ (env.data.xpos[env.index.bodies[held]] - env.data.site_xpos[site])
        adr = env.index.free_qpos[held]
        q_obj = env.data.qpos[adr + 3 : adr + 7].copy()
    env.data.qpos[env.index.arm_qpos] = ik.q_arm
    mujoco.mj_kinematics(env.model, env.data)
    if held is not None:
        rot1 = env.data.site_xmat[site].reshape(3, 3)
        env.data.qpos[adr : adr + 3] = env.data.site_xpos[site] + rot1 @ rel
        delta, quat_new = np.empty(4), np.empty(4)
        mujoco.mju_mat2Quat(delta, (rot1 @ rot0.T).flatten())
        mujoco.mju_mulQuat(quat_new, delta, q_obj)
        env.data.qpos[adr + 3 : adr + 7] = quat_new
    mujoco.mj_forward(env.model, env.data)
    return True


def pose_tool_down(env, pos: NDArray, ik: ArmIK | None = None) -> bool:
    """Put the arm (set, without physics) with the pinch site at ``pos`` (world, m) and the tool pointing down
    as at the ``ready`` pose (the survey views' orientation); ``False`` if the IK does not get there."""
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, env.index.ready_pinch_mat.flatten())
    return _pose_arm(env, ik or ArmIK(env.control_dt), np.asarray(pos, dtype=float), quat)


def wrist_frames(
    env, n: int, seed: int, variation: bool = False, size: tuple[int, int] = (128, 128)
) -> Iterator[LabelledFrame]:
    """``n`` labelled frames of ``env``'s task: layout seeds ``seed, seed + 1, ...``, four views per layout.

    Args:
        env: a ``RoboSubtaskEnv`` (its state is overwritten).
        variation: reset with the scene variation (lighting, table colour, clutter).
    """
    camera = WristCamera(env.model, "wrist", size)
    oracle = SegmentationDetector(env.model, env.index)
    kinematics = WristCameraPose(env.model)
    ik = ArmIK(env.control_dt)
    rng = np.random.default_rng(seed)
    made, layout = 0, seed
    try:
        while made < n:
            env.reset(seed=layout, options={"variation": variation})
            layout += 1
            home = env.data.site_xmat[env.index.pinch_site].reshape(3, 3).copy()
            state = mujoco.MjData(env.model)
            mujoco.mj_copyData(state, env.model, env.data)
            for _ in range(4):
                if made >= n:
                    break
                mujoco.mj_copyData(env.data, env.model, state)
                points = _viewpoints(env, rng)
                target = points[int(rng.integers(len(points)))]
                yaw = float(rng.uniform(-YAW_RANGE, YAW_RANGE))
                rz = np.array([[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1.0]])
                quat = np.empty(4)
                mujoco.mju_mat2Quat(quat, (rz @ home).flatten())
                pos = target + np.array([*rng.uniform(-OFFSET, OFFSET, 2), rng.uniform(*HEIGHT_RANGE)])
                pos[2] = max(pos[2], target[2] + HEIGHT_RANGE[0])
                if not _pose_arm(env, ik, pos, quat):
                    continue
                q = env.data.qpos[env.index.arm_qpos].copy()
                frame = camera.capture_rgbd(env.data, kinematics.in_world(q), env.np_random)
                labels = camera.capture(env.data, oracle.geom_roles).labels
                yield LabelledFrame(env.spec_task.name, layout - 1, frame, labels, tuple(oracle.roles))
                made += 1
    finally:
        camera.close()
