"""Scene predicates: pure functions of a MuJoCo model and its state that judge sub-task and task success.

Each predicate reads only ``model`` and ``data`` (positions, contacts, equality activations, mocap poses,
``data.userdata``) plus the static ids it is given, so it gives the same answer for the same state, whoever
calls it. They do not call ``mj_forward``: the caller keeps ``data`` forward-consistent (the env does after
every step and reset).
"""

from __future__ import annotations

from collections.abc import Sequence

import mujoco
import numpy as np

#: An object counts as upright when its z axis is within this angle of the world's z axis.
UPRIGHT_TOLERANCE_RAD = np.deg2rad(15.0)


def body_geoms(model: mujoco.MjModel, body_id: int) -> np.ndarray:
    """Ids of the geoms attached directly to ``body_id``."""
    start, count = model.body_geomadr[body_id], model.body_geomnum[body_id]
    return np.arange(start, start + count)


def in_contact(data: mujoco.MjData, geoms_a: np.ndarray, geoms_b: np.ndarray) -> bool:
    """True if any active contact touches a geom of ``geoms_a`` and a geom of ``geoms_b``."""
    n = data.ncon
    if n == 0:
        return False
    contact = data.contact  # a new view at every attribute access: read it once
    g1, g2 = contact.geom1[:n], contact.geom2[:n]
    a, b = np.asarray(geoms_a).ravel(), np.asarray(geoms_b).ravel()
    hit = (_member(g1, a) & _member(g2, b)) | (_member(g2, a) & _member(g1, b))
    return bool((hit & (contact.exclude[:n] == 0)).any())


def _member(ids: np.ndarray, geoms: np.ndarray) -> np.ndarray:
    """``np.isin(ids, geoms)`` for a few geoms against tens of contacts, without np.isin's setup cost."""
    return ids == geoms[0] if geoms.size == 1 else (ids[:, None] == geoms).any(1)


def is_upright(data: mujoco.MjData, body_id: int, tolerance: float = UPRIGHT_TOLERANCE_RAD) -> bool:
    """The body's local z axis points up within ``tolerance`` radians."""
    z_axis_z = data.xmat[body_id].reshape(3, 3)[2, 2]
    return bool(z_axis_z >= np.cos(tolerance))


def is_released(data: mujoco.MjData, object_geoms: np.ndarray, gripper_geoms: np.ndarray) -> bool:
    """No contact between the object and any gripper geom."""
    return not in_contact(data, object_geoms, gripper_geoms)


def is_grasped(data: mujoco.MjData, object_geoms: np.ndarray, left_pad: int, right_pad: int) -> bool:
    """Both finger pads touch the object."""
    pad_l = np.array([left_pad])
    pad_r = np.array([right_pad])
    return in_contact(data, object_geoms, pad_l) and in_contact(data, object_geoms, pad_r)


def placed_in_region(
    data: mujoco.MjData,
    body_id: int,
    region_centre: np.ndarray,
    region_radius: float,
    max_height: float = 0.01,
) -> bool:
    """The body's origin (its base) lies within ``region_radius`` of the region's centre in the table plane and
    no higher than ``max_height`` above it (i.e. it rests on the table there)."""
    pos = data.xpos[body_id]
    horizontal = float(np.linalg.norm(pos[:2] - region_centre[:2]))
    return horizontal <= region_radius and abs(float(pos[2] - region_centre[2])) <= max_height


def points_in_container(
    data: mujoco.MjData, points: np.ndarray, container_body: int, inner_radius: float, height: float
) -> np.ndarray:
    """Boolean mask of world ``points`` (N, 3) inside a container's cylinder (body origin = floor underside)."""
    rot = data.xmat[container_body].reshape(3, 3)
    local = (points - data.xpos[container_body]) @ rot
    radial = np.linalg.norm(local[:, :2], axis=1)
    return (radial <= inner_radius) & (local[:, 2] >= 0.0) & (local[:, 2] <= height)


def particle_fractions(
    data: mujoco.MjData,
    particle_bodies: Sequence[int] | np.ndarray,
    source_body: int,
    source_radius: float,
    source_height: float,
    target_body: int,
    target_radius: float,
    target_height: float,
) -> tuple[float, float, float]:
    """Fractions of particles (in target, still in source, spilled elsewhere)."""
    pts = data.xpos[np.asarray(particle_bodies)]
    in_target = points_in_container(data, pts, target_body, target_radius, target_height)
    in_source = points_in_container(data, pts, source_body, source_radius, source_height) & ~in_target
    n = len(pts)
    spilled = ~(in_target | in_source)  # counted, not 1 - the others: no rounding at thresholds
    return float(in_target.sum()) / n, float(in_source.sum()) / n, float(spilled.sum()) / n


def weld_active(data: mujoco.MjData, eq_id: int) -> bool:
    """The equality constraint ``eq_id`` is switched on."""
    return bool(data.eq_active[eq_id])


def held_by_human(
    data: mujoco.MjData,
    weld_eq: int,
    object_geoms: np.ndarray,
    robot_geoms: np.ndarray,
) -> bool:
    """The human hand holds the object (its grasp weld is active) and the robot no longer touches it."""
    return weld_active(data, weld_eq) and not in_contact(data, object_geoms, robot_geoms)


def cleared_fraction(data: mujoco.MjData, flag_slice: slice) -> float:
    """Fraction of dirt markers whose cleared flag (kept in ``data.userdata``) is set."""
    flags = data.userdata[flag_slice]
    return float(np.mean(flags > 0.5)) if flags.size else 0.0


def footprint_contains(
    model: mujoco.MjModel, data: mujoco.MjData, geom_id: int, points: np.ndarray, margin: float = 0.0
) -> np.ndarray:
    """Mask of world ``points`` (N, 3) whose projection lies inside a box geom's footprint (its local x-y)."""
    rot = data.geom_xmat[geom_id].reshape(3, 3)
    local = (np.atleast_2d(points) - data.geom_xpos[geom_id]) @ rot
    half = model.geom_size[geom_id, :2] + margin
    return np.all(np.abs(local[:, :2]) <= half, axis=1)


def at_joint_pose(
    qpos_arm: np.ndarray, qvel_arm: np.ndarray, q_goal: np.ndarray, tol: float = 0.12, vel_tol: float = 0.2
) -> bool:
    """Arm joints within ``tol`` rad of ``q_goal`` (angles wrapped) and nearly at rest."""
    err = np.angle(np.exp(1j * (qpos_arm - q_goal)))
    return bool(np.max(np.abs(err)) <= tol and np.max(np.abs(qvel_arm)) <= vel_tol)


def at_pinch_pose(
    data: mujoco.MjData,
    site_id: int,
    goal_pos: np.ndarray,
    goal_mat: np.ndarray,
    qvel_arm: np.ndarray,
    pos_tol: float = 0.02,
    rot_tol: float = np.deg2rad(10.0),
    vel_tol: float = 0.2,
) -> bool:
    """The pinch site is within ``pos_tol`` m and ``rot_tol`` rad of a goal pose and the arm nearly at rest.

    Judged in Cartesian space, so any of the redundant 7-DoF arm's elbow postures that put the tool there counts.
    """
    pos_err = float(np.linalg.norm(data.site_xpos[site_id] - goal_pos))
    rel = goal_mat.T @ data.site_xmat[site_id].reshape(3, 3)
    angle = float(np.arccos(np.clip((np.trace(rel) - 1.0) / 2.0, -1.0, 1.0)))
    return pos_err <= pos_tol and angle <= rot_tol and float(np.max(np.abs(qvel_arm))) <= vel_tol
