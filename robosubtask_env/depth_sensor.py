"""A stereo depth-sensor model (RealSense D410-like) applied to MuJoCo's exact rendered depth.

An active stereo camera measures disparity; its depth error grows with the square of the distance,
``sigma_z = z^2 * sigma_d / (f * b)`` (subpixel disparity noise ``sigma_d``, focal length ``f`` in pixels of
the depth stream, baseline ``b``). Its output is quantised to a depth unit, is invalid (0) closer than a
minimum range and beyond a maximum one, and is invalid next to depth discontinuities, where one imager sees
background the other cannot (the stereo "shadow" of a near edge). Everything random comes from the generator
passed in, so the same seed gives the same images.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["DepthSensorModel", "INVALID_DEPTH"]

#: Value of a pixel without a measurement (as in RealSense depth streams).
INVALID_DEPTH = 0.0
#: D410: 55 mm baseline; depth stream 848 x 480 with an 87 deg horizontal field: f = 424 / tan(43.5 deg) px.
D410_BASELINE = 0.055
D410_FOCAL_PX = 424.0 / np.tan(np.deg2rad(43.5))
#: Subpixel disparity noise of the D4xx stereo matcher (px, RMS) on a textured target.
D410_SUBPIXEL_RMS = 0.08
#: The z16 depth unit (m), the minimum range at the depth stream's resolution and the maximum range (m).
D410_DEPTH_UNIT = 0.001
D410_MIN_RANGE = 0.16
D410_MAX_RANGE = 4.0
#: A jump larger than this between 4-neighbours (m) is a depth edge; the far side of an edge loses its
#: measurement with probability EDGE_DROPOUT.
EDGE_JUMP = 0.02
EDGE_DROPOUT = 0.6


@dataclass(frozen=True)
class DepthSensorModel:
    """Noise, quantisation and invalid pixels of a stereo depth sensor (defaults: a D410)."""

    baseline: float = D410_BASELINE
    focal_px: float = D410_FOCAL_PX
    subpixel_rms: float = D410_SUBPIXEL_RMS
    depth_unit: float = D410_DEPTH_UNIT
    min_range: float = D410_MIN_RANGE
    max_range: float = D410_MAX_RANGE
    edge_jump: float = EDGE_JUMP
    edge_dropout: float = EDGE_DROPOUT

    def __post_init__(self) -> None:
        for name in ("baseline", "focal_px", "depth_unit", "min_range", "max_range", "edge_jump"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"depth sensor {name} must be positive and finite, got {value!r}")
        if not (self.subpixel_rms >= 0 and 0.0 <= self.edge_dropout <= 1.0):
            raise ValueError("depth sensor subpixel_rms must be >= 0 and edge_dropout in [0, 1]")
        if self.min_range >= self.max_range:
            raise ValueError(f"min_range {self.min_range} must be below max_range {self.max_range}")

    def sigma(self, z: NDArray | float) -> NDArray:
        """Standard deviation (m) of the depth noise at depth ``z`` (m), before quantisation."""
        z = np.asarray(z, dtype=float)
        return z * z * self.subpixel_rms / (self.focal_px * self.baseline)

    def apply(self, depth: NDArray, rng: np.random.Generator) -> NDArray[np.float32]:
        """A measured depth image (float32 m, 0 = invalid) from an exact one of shape (H, W)."""
        z = np.asarray(depth, dtype=float)
        if z.ndim != 2:
            raise ValueError(f"depth must be an (H, W) image, got shape {z.shape}")
        noisy = z + rng.standard_normal(z.shape) * self.sigma(z)
        out = np.round(noisy / self.depth_unit) * self.depth_unit
        shadowed = self._far_side_of_edges(z) & (rng.random(z.shape) < self.edge_dropout)
        out[(z < self.min_range) | (z > self.max_range) | shadowed] = INVALID_DEPTH
        return out.astype(np.float32)

    def _far_side_of_edges(self, z: NDArray) -> NDArray[np.bool_]:
        """Pixels more than :attr:`edge_jump` farther than one of their 4-neighbours."""
        pad = np.pad(z, 1, mode="edge")
        nearest = np.minimum.reduce([pad[:-2, 1:-1], pad[2:, 1:-1], pad[1:-1, :-2], pad[1:-1, 2:]])
        return z - nearest > self.edge_jump
