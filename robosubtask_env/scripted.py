"""Scripted Cartesian motions through the env's own ``ee_abs`` actions: used by the physics tests and by
``robosubtask bench-grasp``'s standard motion. (The skill library in ``skills/`` does the real execution.)"""

from __future__ import annotations

import mujoco
import numpy as np

from robosubtask_env.catalog import get_kind
from robosubtask_env.env import RoboSubtaskEnv
from robosubtask_env.interpolation import slerp

READY_POS = np.array([0.497, 0.0013, 0.301])


def quat_from_matrix(rot) -> np.ndarray:
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, np.asarray(rot, dtype=float).flatten())
    return quat


def top_down(yaw: float = 0.0) -> np.ndarray:
    """Tool pointing down, closing axis along world (cos yaw', sin yaw') with yaw' = yaw + 90 deg.

    The parallel gripper is symmetric, so ``yaw`` is folded into [-90, 90) deg, the half nearest ``ready``.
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


def go_ready(env: RoboSubtaskEnv, gripper: float = 0.0):
    move(env, READY_POS, top_down(0.0), gripper, min_steps=20, max_steps=150, tol=0.002)
    return move(
        env, READY_POS, top_down(0.0), gripper, min_steps=10, max_steps=10, speed=None
    )  # come to rest


def grasp_point_in_gripper(env: RoboSubtaskEnv, role: str, height: float) -> np.ndarray:
    """The object's point at ``height`` above its base, in the pinch-site frame."""
    data, index = env.data, env.index
    body = index.bodies[role]
    point = data.xpos[body] + data.xmat[body].reshape(3, 3) @ [0.0, 0.0, height]
    rot = data.site_xmat[index.pinch_site].reshape(3, 3)
    return rot.T @ (point - data.site_xpos[index.pinch_site])


def pick(env: RoboSubtaskEnv, obs, role: str):
    """Grasp ``role`` the way its catalogue entry says (top or side), return (obs, info, height)."""
    kind = get_kind(env.spec_task.objects[role])
    pos = obs["objects"][role][:3].copy()
    grasp = pos + [0.0, 0.0, kind.grasp_height]
    if kind.grasp == "side":
        quat = side(0.0)
        # Turn the tool horizontal high above and behind the object, then come down and in.
        move(env, [grasp[0] - 0.14, grasp[1], 0.3], quat, 0.0, min_steps=10)
        move(env, grasp + [-0.12, 0.0, 0.03], quat, 0.0, min_steps=10)
        move(env, grasp + [-0.12, 0.0, 0.0], quat, 0.0, min_steps=10, tol=0.002)
        move(env, grasp, quat, 0.0, min_steps=10, speed=0.1)  # slide the open fingers around it slowly
    else:
        # Close across the object's narrow side: its local x axis for a box, any direction for a cylinder.
        yaw = 2 * np.arctan2(obs["objects"][role][6], obs["objects"][role][3])
        quat = top_down(yaw - np.pi / 2)
        move(env, grasp + [0.0, 0.0, 0.12], quat, 0.0, min_steps=10)
        move(env, grasp, quat, 0.0, min_steps=10)
    obs, info = move(env, grasp, quat, 1.0, min_steps=15, max_steps=15)
    return obs, info, kind.grasp_height, quat


def wipe(env: RoboSubtaskEnv, obs, press: float) -> dict:
    """Zig-zag strokes along the gripper's closing axis (world y here), so the head's drag twists the handle
    against the pads' faces rather than against their weak torsional friction."""
    dirt = env.data.mocap_pos[env.index.dirt_mocap]
    centre = dirt.mean(axis=0)
    quat = obs["robot"]["ee_quat"]
    height = get_kind("mop").grasp_height - press  # pinch height that puts the head on the table
    info = {}
    move(env, [centre[0] - 0.05, centre[1] - 0.12, height + 0.05], quat, 1.0, min_steps=10)
    for dx in (-0.05, 0.05):
        move(env, [centre[0] + dx, centre[1] - 0.12, height], quat, 1.0, max_steps=20)
        _, info = move(env, [centre[0] + dx, centre[1] + 0.12, height], quat, 1.0, max_steps=25)
        move(env, [centre[0] + dx, centre[1] + 0.12, height + 0.03], quat, 1.0, max_steps=20)
    move(env, [centre[0], centre[1], height + 0.1], quat, 1.0, min_steps=10)
    _, info = go_ready(env, gripper=1.0)
    return info


def pour(env: RoboSubtaskEnv, obs, quat: np.ndarray, angle_deg: float = 120.0, steps: int = 30):
    """With the bottle held in a side grasp, go over the cup (offset towards the bottle's side) and roll the
    wrist about the tool axis so the mouth tips over the cup; hold there, then return (obs, info)."""
    src, cup = obs["objects"]["source"][:3], obs["objects"]["target"][:3]
    toward = 1.0 if src[1] > cup[1] else -1.0
    pivot = cup + [0.0, toward * 0.09, 0.20]
    move(env, obs["robot"]["ee_pos"] + [0, 0, 0.15], quat, 1.0, min_steps=10)
    move(env, pivot, quat, 1.0, min_steps=10)
    angle = toward * np.deg2rad(angle_deg)
    for k in range(1, steps + 1):
        move(env, pivot, rotate_world(quat, [1, 0, 0], angle * k / steps), 1.0, max_steps=1)
    return move(env, pivot, rotate_world(quat, [1, 0, 0], angle), 1.0, min_steps=30, max_steps=30)
