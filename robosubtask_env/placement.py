"""Writing a sampled :class:`~robosubtask_env.task.Layout` into the simulation state at reset.

Free objects get their free-joint pose, markers and the human hand their mocap pose, liquid particles a
stacked arrangement inside the source container, dirt spots a jittered grid in their patch. Only ``data`` is
written, so a reset never changes the model.
"""

from __future__ import annotations

import mujoco
import numpy as np

from robosubtask_env.catalog import get_kind
from robosubtask_env.human import PALM_QUAT
from robosubtask_env.scene import PARTICLE_RADIUS, SceneIndex
from robosubtask_env.task import Layout
from robosubtask_env.tasks.cleaning import DIRT_PATCH_HALF

#: Objects start this far above the table and settle onto it.
DROP_HEIGHT = 0.002


def yaw_quat(yaw: float) -> np.ndarray:
    """Orientation (w, x, y, z) turned by ``yaw`` (rad) about world z: how objects stand on the table."""
    return np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])


def set_free_pose(data: mujoco.MjData, qpos_adr: int, pos: np.ndarray, quat: np.ndarray) -> None:
    data.qpos[qpos_adr : qpos_adr + 3] = pos
    data.qpos[qpos_adr + 3 : qpos_adr + 7] = quat


def set_particle_position(data: mujoco.MjData, qpos_adr: int, pos: np.ndarray) -> None:
    """Put a liquid particle (three slide joints from ``qpos_adr``, see :func:`~robosubtask_env.parts.add_particles`)
    at world position ``pos``."""
    data.qpos[qpos_adr : qpos_adr + 3] = pos


def particle_positions(count: int, inner_radius: float, floor: float, rng: np.random.Generator) -> np.ndarray:
    """Local positions of ``count`` spheres stacked in rings inside a container (body frame), slightly jittered."""
    r = PARTICLE_RADIUS
    ring = max(inner_radius - r - 0.001, 0.0)
    per_layer = max(1, int(2 * np.pi * ring / (2.05 * r))) if ring > 0 else 1
    pts = []
    layer = 0
    while len(pts) < count:
        offset = 0.5 * layer
        for k in range(per_layer):
            ang = 2 * np.pi * (k + offset) / per_layer
            pts.append([ring * np.cos(ang), ring * np.sin(ang), floor + r + 0.001 + layer * (2 * r + 0.001)])
            if len(pts) == count:
                break
        layer += 1
    pts_arr = np.asarray(pts)
    pts_arr[:, :2] += rng.uniform(-0.0005, 0.0005, size=(count, 2))
    return pts_arr


def dirt_positions(centre: tuple[float, float, float], count: int, rng: np.random.Generator) -> np.ndarray:
    """World x, y of ``count`` dirt spots: a 4-column grid over the patch, jittered, rotated by the patch yaw."""
    cx, cy, yaw = centre
    cols = min(4, count)
    rows = int(np.ceil(count / cols))
    hx, hy = DIRT_PATCH_HALF
    xs = np.linspace(-hx, hx, cols) if cols > 1 else np.zeros(1)
    ys = np.linspace(-hy, hy, rows) if rows > 1 else np.zeros(1)
    grid = np.array([(x, y) for y in ys for x in xs][:count])
    grid += rng.uniform(-0.008, 0.008, size=grid.shape)
    rot = np.array([[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]])
    return grid @ rot.T + np.array([cx, cy])


def apply_layout(
    model: mujoco.MjModel, data: mujoco.MjData, index: SceneIndex, layout: Layout, rng: np.random.Generator
) -> None:
    """Place everything of ``layout`` (the arm is left as it is) and run ``mj_forward``."""
    spec = index.spec
    for role, (x, y, yaw) in layout.poses.items():
        if role in index.free_qpos:
            set_free_pose(data, index.free_qpos[role], np.array([x, y, DROP_HEIGHT]), yaw_quat(yaw))
        elif role in index.markers:
            data.mocap_pos[index.markers[role]] = [x, y, 0.0]
    offset = 0
    for liquid in spec.particle_sets():
        shape = get_kind(spec.objects[liquid.role]).container
        assert shape is not None
        x, y, yaw = layout.poses[liquid.role]
        local = particle_positions(liquid.count, shape.radius, shape.floor, rng)
        rot = np.array([[np.cos(yaw), -np.sin(yaw), 0], [np.sin(yaw), np.cos(yaw), 0], [0, 0, 1.0]])
        world = local @ rot.T + np.array([x, y, DROP_HEIGHT])
        for adr, pos in zip(index.particle_qpos[offset : offset + liquid.count], world):
            set_particle_position(data, int(adr), pos)
        offset += liquid.count
    for patch in spec.dirt_sets():
        spots = index.dirt_mocap[patch.start : patch.start + patch.count]
        data.mocap_pos[spots, :2] = dirt_positions(layout.poses[patch.role], patch.count, rng)
        data.mocap_pos[spots, 2] = 0.0
        data.userdata[patch.start : patch.start + patch.count] = 0.0
    if layout.hand is not None:
        data.mocap_pos[index.hand_mocap] = layout.hand
        data.mocap_quat[index.hand_mocap] = PALM_QUAT
    mujoco.mj_forward(model, data)


def place_in_gripper(model: mujoco.MjModel, data: mujoco.MjData, index: SceneIndex, role: str) -> None:
    """Stand ``role`` upright with its grasp point at the pinch site (the gripper still has to close on it)."""
    kind = get_kind(index.spec.objects[role])
    pinch = data.site_xpos[index.pinch_site]
    pos = np.array([pinch[0], pinch[1], pinch[2] - kind.grasp_height])
    set_free_pose(data, index.free_qpos[role], pos, np.array([1.0, 0, 0, 0]))
    mujoco.mj_forward(model, data)
