"""Wrist RGB-D perception: detect a task object, take its box centre, read depth, deproject into the base frame.

This is the simulated counterpart of the paper's YOLOv8 + RealSense + TF2 chain:

1. Capture the ``wrist`` camera. :meth:`WristCamera.capture_rgbd` is what a robot has (the default,
   ``camera`` perception): the RGB image, a depth image through the D410-like sensor model
   (:class:`~robosubtask_env.depth_sensor.DepthSensorModel`) and the camera pose from the arm's joint angles
   (:class:`~skills.camera_pose.WristCameraPose`). :meth:`WristCamera.capture` is the **oracle**: exact depth,
   MuJoCo's segmentation buffer mapped to task roles and the simulator's camera pose (ablations, labels).
2. Detect the object: :class:`~skills.pixel_detector.ColourDepthDetector` (colour, height and nominal size,
   the YOLOv8-n role) on the robot's frames, :class:`SegmentationDetector` (exact masks) on the oracle's.
3. Take the bounding-box centre ``(u, v)``, read the depth there and deproject with the pinhole intrinsics.
   The depth read at the centre of an open container lands inside it, so the depth used is that of the
   object's top plane (a high percentile of the depths in its mask, i.e. the nearest surface), which for a
   solid object is the depth at the centre itself.
4. Transform camera -> world -> robot base with the camera's and the base's poses (the TF2 step).

The position reported for an object is its base centre (its body origin): the top point minus the height
of its model's highest point (:func:`top_height`); for markers, the hand and dirt spots it is the detected
top point itself.
MuJoCo cameras look along their local -z axis with +y up; image rows grow downwards.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from robosubtask_env.cameras import CameraRig, Intrinsics, camera_intrinsics
from robosubtask_env.depth_sensor import DepthSensorModel
from robosubtask_env.scene import SceneIndex

__all__ = [
    "Detection",
    "Frame",
    "SegmentationDetector",
    "WristCamera",
    "deproject",
    "locate_in_frame",
    "top_height",
]

#: Pixels whose world height is within this of the top plane count as the object's top face (m).
TOP_BAND = 0.01
#: Percentile of mask heights taken as the top plane (robust to a few stray pixels).
TOP_PERCENTILE = 95.0
#: Fewer mask pixels than this is no detection.
MIN_PIXELS = 12


@dataclass(frozen=True)
class Frame:
    """One wrist capture: depth (m along the optical axis, 0 = invalid), role labels per pixel (oracle
    captures only), the camera pose and the RGB image (robot captures)."""

    depth: NDArray[np.float32]
    labels: NDArray[np.int32] | None
    cam_pos: NDArray[np.float64]
    cam_rot: NDArray[np.float64]
    intrinsics: Intrinsics
    rgb: NDArray[np.uint8] | None = None


@dataclass(frozen=True)
class Detection:
    """A detected object in one frame.

    Attributes:
        role: task role (``object``, ``target``, ``place``, ``hand``, ``dirt3`` ...).
        bbox: ``(u_min, v_min, u_max, v_max)`` pixel box, inclusive.
        centre: box centre ``(u, v)`` in pixels.
        depth: depth of the top plane along the optical axis at the box centre (m).
        n_pixels: mask size.
        touches_border: the box touches the image border (the object may be cut off).
        point_world: deprojected top point on the centre ray, world frame.
        position: estimated base centre (body origin) in the robot base frame.
        yaw: direction of the top face's long axis in the base frame (rad, modulo pi); ``None`` if round.
        pixel_error: box centre minus image centre ``(du, dv)`` in pixels.
        top_centroid: centroid of the top-face points, robot base frame.
    """

    role: str
    bbox: tuple[int, int, int, int]
    centre: tuple[float, float]
    depth: float
    n_pixels: int
    touches_border: bool
    point_world: NDArray[np.float64]
    position: NDArray[np.float64]
    yaw: float | None
    pixel_error: tuple[float, float]
    top_centroid: NDArray[np.float64]


def deproject(u: NDArray | float, v: NDArray | float, depth: NDArray | float, intr: Intrinsics) -> NDArray:
    """Camera-frame points (MuJoCo convention: x right, y up, looking along -z) of pixels at given depths."""
    u, v, d = np.asarray(u, dtype=float), np.asarray(v, dtype=float), np.asarray(depth, dtype=float)
    x = (u - intr.cx) / intr.fx * d
    y = -(v - intr.cy) / intr.fy * d
    return np.stack([x, y, -d], axis=-1)


class WristCamera:
    """Renders one camera of an env's model at a fixed size: oracle frames or the robot's RGB-D frames."""

    def __init__(
        self, model: mujoco.MjModel, camera: str = "wrist", size: tuple[int, int] = (128, 128)
    ) -> None:
        if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera) < 0:
            raise ValueError(f"unknown camera {camera!r}")
        self.model = model
        self.camera = camera
        self.width, self.height = int(size[0]), int(size[1])
        self.intrinsics = camera_intrinsics(model, camera, self.width, self.height)
        self._cam_id = model.camera(camera).id
        self._rig = CameraRig(model)
        self.sensor = DepthSensorModel()

    def capture(self, data: mujoco.MjData, geom_roles: NDArray[np.int32]) -> Frame:
        """Render a frame; ``geom_roles`` maps geom id -> role index (-1 for none)."""
        depth = self._rig.depth(data, self.camera, self.width, self.height)
        seg = self._rig.segmentation(data, self.camera, self.width, self.height)
        labels = np.where(seg >= 0, geom_roles[np.clip(seg, 0, None)], -1).astype(np.int32)
        return Frame(
            depth=depth,
            labels=labels,
            cam_pos=data.cam_xpos[self._cam_id].copy(),
            cam_rot=data.cam_xmat[self._cam_id].reshape(3, 3).copy(),
            intrinsics=self.intrinsics,
        )

    def capture_rgbd(
        self, data: mujoco.MjData, cam_pose: tuple[NDArray, NDArray], rng: np.random.Generator | None
    ) -> Frame:
        """What the robot's camera gives: RGB, sensor-model depth (exact if ``rng`` is None) and the camera
        pose the caller computed from the joint angles."""
        rgb = self._rig.rgb(data, self.camera, self.width, self.height)
        depth = self._rig.depth(data, self.camera, self.width, self.height)
        if rng is not None:
            depth = self.sensor.apply(depth, rng)
        pos, rot = cam_pose
        return Frame(depth, None, np.asarray(pos), np.asarray(rot), self.intrinsics, rgb)

    def close(self) -> None:
        self._rig.close()


class SegmentationDetector:
    """Object detector on the rendered segmentation buffer (the stand-in for YOLOv8-n, see module docstring).

    Roles: the task's free objects and markers, ``hand`` (the human hand, if any) and ``dirt0`` ...
    (each dirt spot on its own; in a scene of several patches ``dirt_left0`` ..., ``dirt_right0`` ...).
    """

    def __init__(self, model: mujoco.MjModel, index: SceneIndex) -> None:
        self.roles: list[str] = []
        self.geom_roles = np.full(model.ngeom, -1, dtype=np.int32)
        self.heights: dict[str, float] = {}
        spec = index.spec
        for role in spec.objects:
            self._add(role, index.geoms[role])
            self.heights[role] = top_height(model, index.geoms[role])
        for role in index.markers:
            self._add(role, _body_geoms(model, model.body(role).id))
        for patch in spec.dirt_sets():  # spot i of patch P is role ``{P}{i}`` (``dirt3``, ``dirt_left3``)
            for i in range(patch.count):
                self._add(f"{patch.role}{i}", _body_geoms(model, model.body(f"{patch.prefix}{i}").id))
        if index.hand_mocap >= 0:
            self._add("hand", _body_geoms(model, model.body("human_hand").id))

    def _add(self, role: str, geoms: NDArray) -> None:
        self.geom_roles[np.asarray(geoms, dtype=int)] = len(self.roles)
        self.roles.append(role)

    def role_id(self, role: str) -> int:
        if role not in self.roles:
            raise ValueError(f"unknown role {role!r} for this scene; known: {', '.join(self.roles)}")
        return self.roles.index(role)

    def detect(self, frame: Frame, role: str, base_pose: tuple[NDArray, NDArray]) -> Detection | None:
        """Detect ``role`` in ``frame``; ``None`` if it is not visible (too few pixels)."""
        mask = frame.labels == self.role_id(role)
        return locate_in_frame(frame, mask, role, base_pose, self.heights.get(role, 0.0))


def top_height(model: mujoco.MjModel, geoms: NDArray) -> float:
    """Height of the highest point of ``geoms`` above their body's origin (the object model's visual top,
    visual-only parts such as a bottle cap included, since the camera sees them)."""
    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
    top = 0.0
    for g in np.asarray(geoms, dtype=int):
        centre, half = model.geom_aabb[g, :3], model.geom_aabb[g, 3:]
        rot = np.empty(9)
        mujoco.mju_quat2Mat(rot, model.geom_quat[g])
        corners = (centre + signs * half) @ rot.reshape(3, 3).T + model.geom_pos[g]
        top = max(top, float(corners[:, 2].max()))
    return top


def _body_geoms(model: mujoco.MjModel, body: int) -> NDArray:
    return np.arange(model.body_geomadr[body], model.body_geomadr[body] + model.body_geomnum[body])


def locate_in_frame(
    frame: Frame,
    mask: NDArray[np.bool_],
    role: str,
    base_pose: tuple[NDArray, NDArray],
    height: float = 0.0,
    min_pixels: int = MIN_PIXELS,
) -> Detection | None:
    """Box centre, depth, deprojection and base-frame position of the object covered by ``mask``.

    Args:
        base_pose: world position (3,) and rotation matrix (3, 3) of the robot base.
        height: the object's height; the reported position is the top point lowered by it.
        min_pixels: a smaller mask is no detection.
    """
    vs, us = np.nonzero(mask)
    if us.size < min_pixels:
        return None
    intr = frame.intrinsics
    depths = frame.depth[vs, us].astype(float)
    valid = depths > 0  # a depth sensor leaves pixels without a measurement
    if valid.sum() < max(min_pixels // 2, 1):
        return None
    world = deproject(us[valid], vs[valid], depths[valid], intr) @ frame.cam_rot.T + frame.cam_pos
    top_z = float(np.percentile(world[:, 2], TOP_PERCENTILE))
    bbox = (int(us.min()), int(vs.min()), int(us.max()), int(vs.max()))
    u_c, v_c = (bbox[0] + bbox[2]) / 2.0, (bbox[1] + bbox[3]) / 2.0
    # The centre ray, intersected with the top plane z = top_z (the depth "read" at the box centre).
    ray = frame.cam_rot @ deproject(u_c, v_c, 1.0, intr)
    if abs(ray[2]) < 1e-6:
        return None
    scale = (top_z - frame.cam_pos[2]) / ray[2]
    point = frame.cam_pos + scale * ray
    depth = float(scale)  # the unit-depth ray has a camera z of -1, so the scale is the depth itself
    base_pos, base_rot = base_pose
    top_base = base_rot.T @ (point - base_pos)
    position = top_base - base_rot.T @ np.array([0.0, 0.0, height])
    top = (world[world[:, 2] >= top_z - TOP_BAND] - base_pos) @ base_rot
    yaw = _long_axis_yaw(top)
    border = bbox[0] == 0 or bbox[1] == 0 or bbox[2] == intr.width - 1 or bbox[3] == intr.height - 1
    return Detection(
        role=role,
        bbox=bbox,
        centre=(u_c, v_c),
        depth=depth,
        n_pixels=int(us.size),
        touches_border=bool(border),
        point_world=point,
        position=position,
        yaw=yaw,
        pixel_error=(u_c - intr.cx, v_c - intr.cy),
        top_centroid=top.mean(axis=0),
    )


def _long_axis_yaw(points: NDArray[np.float64]) -> float | None:
    """Angle of the principal axis of points' x-y spread; ``None`` when the spread is nearly isotropic."""
    if points.shape[0] < 5:
        return None
    xy = points[:, :2] - points[:, :2].mean(axis=0)
    evals, evecs = np.linalg.eigh(xy.T @ xy / len(xy))
    if evals[1] < 1.3 * max(evals[0], 1e-12):
        return None
    axis = evecs[:, 1]
    return float(np.arctan2(axis[1], axis[0]))
