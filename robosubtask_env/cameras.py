"""Offscreen RGB-D rendering of named cameras, tuned for software OpenGL, and pinhole intrinsics.

Shadows and reflections are switched off: on Mesa's software renderer a 4096 px shadow map costs about
100 ms a frame, while the images stay good enough for perception and for the segmenter's features.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole intrinsics of a rendered image (pixels), image origin at the top-left corner."""

    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int

    def matrix(self) -> np.ndarray:
        return np.array([[self.fx, 0, self.cx], [0, self.fy, self.cy], [0, 0, 1.0]])


def camera_intrinsics(model: mujoco.MjModel, camera: str | int, width: int, height: int) -> Intrinsics:
    """Intrinsics of ``camera`` rendered at ``width`` x ``height`` (MuJoCo's vertical ``fovy``, square pixels)."""
    cam_id = model.camera(camera).id
    fovy = np.deg2rad(model.cam_fovy[cam_id])
    fy = 0.5 * height / np.tan(fovy / 2)
    return Intrinsics(fx=fy, fy=fy, cx=(width - 1) / 2, cy=(height - 1) / 2, width=width, height=height)


class CameraRig:
    """Renders RGB and depth images of a model's cameras, one lazily created renderer per image size."""

    def __init__(self, model: mujoco.MjModel) -> None:
        self.model = model
        self._renderers: dict[tuple[int, int], mujoco.Renderer] = {}

    def _renderer(self, width: int, height: int) -> mujoco.Renderer:
        key = (width, height)
        if key not in self._renderers:
            if width > self.model.vis.global_.offwidth or height > self.model.vis.global_.offheight:
                raise ValueError(
                    f"image size {width}x{height} exceeds the offscreen buffer "
                    f"{self.model.vis.global_.offwidth}x{self.model.vis.global_.offheight}"
                )
            renderer = mujoco.Renderer(self.model, height=height, width=width)
            renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = False
            renderer.scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = False
            self._renderers[key] = renderer
        return self._renderers[key]

    def rgb(self, data: mujoco.MjData, camera: str, width: int, height: int) -> np.ndarray:
        """(H, W, 3) uint8 colour image."""
        renderer = self._renderer(width, height)
        renderer.disable_depth_rendering()
        renderer.disable_segmentation_rendering()
        renderer.update_scene(data, camera=camera)
        return renderer.render().copy()

    def depth(self, data: mujoco.MjData, camera: str, width: int, height: int) -> np.ndarray:
        """(H, W) float32 depth in metres along the camera's optical axis."""
        renderer = self._renderer(width, height)
        renderer.enable_depth_rendering()
        renderer.update_scene(data, camera=camera)
        out = renderer.render().astype(np.float32)
        renderer.disable_depth_rendering()
        return out

    def segmentation(self, data: mujoco.MjData, camera: str, width: int, height: int) -> np.ndarray:
        """(H, W) int32 geom id per pixel (-1 for background)."""
        renderer = self._renderer(width, height)
        renderer.enable_segmentation_rendering()
        renderer.update_scene(data, camera=camera)
        seg = renderer.render()
        renderer.disable_segmentation_rendering()
        ids = seg[..., 0].astype(np.int32)
        ids[seg[..., 1] != mujoco.mjtObj.mjOBJ_GEOM] = -1
        return ids

    def close(self) -> None:
        for renderer in self._renderers.values():
            renderer.close()
        self._renderers.clear()
