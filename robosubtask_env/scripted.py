"""Scripted Cartesian motions through the env's own ``ee_abs`` actions: used by the physics tests and the
rendered demo of ``robosubtask render``. (The skill library in ``skills/`` does the real execution.)"""

from __future__ import annotations

import mujoco
import numpy as np

from robosubtask_env.env import RoboSubtaskEnv

HOME_POS = np.array([0.497, 0.0013, 0.301])


def quat_from_matrix(rot) -> np.ndarray:
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, np.asarray(rot, dtype=float).flatten())
    return quat


def top_down(yaw: float = 0.0) -> np.ndarray:
    """Tool pointing down, closing axis along world (cos yaw', sin yaw') with yaw' = yaw + 90 deg.

    The parallel gripper is symmetric, so ``yaw`` is folded into [-90, 90) deg, the half nearest ``home``.
    """
    yaw = (yaw + np.pi / 2) % np.pi - np.pi / 2
    c, s = np.cos(yaw), np.sin(yaw)
    # columns: tool x (closing), tool y, tool z (approach, down)
    return quat_from_matrix([[-s, c, 0.0], [c, s, 0.0], [0.0, 0.0, -1.0]])


def side(yaw: float = 0.0) -> np.ndarray:
    """Tool horizontal, pointing along world (cos yaw, sin yaw); closing axis horizontal."""
    c, s = np.cos(yaw), np.sin(yaw)
    return quat_from_matrix([[-s, 0.0, c], [c, 0.0, s], [0.0, 1.0, 0.0]])


def rotate_world(quat: np.ndarray, axis, angle: float) -> np.ndarray:
    rot = np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * np.asarray(axis, dtype=float)])
    out = np.empty(4)
    mujoco.mju_mulQuat(out, rot, quat)
    return out


def slerp(q0: np.ndarray, q1: np.ndarray, t: float) -> np.ndarray:
    if np.dot(q0, q1) < 0:
        q1 = -q1
    dot = float(np.clip(np.dot(q0, q1), -1.0, 1.0))
    angle = np.arccos(dot)
    if angle < 1e-6:
        return q1.copy()
    return (np.sin((1 - t) * angle) * q0 + np.sin(t * angle) * q1) / np.sin(angle)


def move(
    env: RoboSubtaskEnv,
    pos,
    quat: np.ndarray,
    gripper: float,
    min_steps: int = 1,
    max_steps: int = 80,
    tol: float = 0.004,
    speed: float | None = 0.3,
):
    """Move the pinch-site target along a straight line at ``speed`` (m/s; ``None`` = jump), then step until
    within ``tol`` (m and ~3 deg) after ``min_steps``."""
    pos = np.asarray(pos, dtype=float)
    start_pos, start_quat = env.target_pose
    if speed is not None:
        n = int(np.ceil(np.linalg.norm(pos - start_pos) / (speed * env.control_dt)))
        for k in range(1, n):
            way = start_pos + (pos - start_pos) * k / n
            env.step(np.concatenate([way, slerp(start_quat, quat, k / n), [gripper]]).astype(np.float32))
    action = np.concatenate([pos, quat, [gripper]]).astype(np.float32)
    obs = info = None
    for i in range(max_steps):
        obs, _, _, truncated, info = env.step(action)
        assert not truncated, info.get("physics_error")
        err = abs(float(np.dot(obs["robot"]["ee_quat"], quat)))
        if i + 1 >= min_steps and np.linalg.norm(obs["robot"]["ee_pos"] - pos) < tol and err > 0.9995:
            break
    return obs, info


def go_home(env: RoboSubtaskEnv, gripper: float = 0.0):
    return move(env, HOME_POS, top_down(0.0), gripper, min_steps=20, max_steps=80, tol=0.002)
