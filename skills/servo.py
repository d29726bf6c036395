"""The paper's proportional visual-servoing law, for a camera that looks along its optical axis.

In the paper's camera frame (x along the optical axis, y and z across it) the law is::

    v_x = k_x (d - d_ref),   v_y = k_pz e_y,   v_z = k_pz e_z

with ``d`` the measured distance to the object, ``d_ref`` the stand-off distance and ``e_y, e_z`` the
object's lateral offsets from the optical axis (m, from the box centre and the depth). Each component is zero
inside its tolerance band and the command is saturated in norm. :func:`servo_velocity` evaluates it in
MuJoCo's camera convention (optical axis = camera -z) and returns the velocity in the world frame; the
skills integrate it into the pinch-site target each control step until :attr:`ServoCommand.converged`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from skills.perception import Detection, Frame, deproject

__all__ = ["ServoCommand", "ServoGains", "servo_velocity"]


@dataclass(frozen=True)
class ServoGains:
    """Gains (1/s), stand-off (m), saturation (m/s) and tolerance bands (m) of the P-law."""

    k_x: float = 2.5
    k_pz: float = 2.5
    d_ref: float = 0.3
    max_speed: float = 0.2
    lateral_tolerance: float = 0.003
    depth_tolerance: float = 0.01

    def __post_init__(self) -> None:
        for name in ("k_x", "k_pz", "d_ref", "max_speed", "lateral_tolerance", "depth_tolerance"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"servo gain {name} must be positive and finite, got {value!r}")


@dataclass(frozen=True)
class ServoCommand:
    """The law's output: a world-frame velocity (m/s), the errors it came from, and convergence."""

    velocity: NDArray[np.float64]
    lateral_error: NDArray[np.float64]
    depth_error: float
    converged: bool


def servo_velocity(detection: Detection, frame: Frame, gains: ServoGains) -> ServoCommand:
    """Evaluate the P-law for ``detection`` seen in ``frame``."""
    u, v = detection.centre
    offset = deproject(u, v, detection.depth, frame.intrinsics)  # camera frame: x right, y up, -z forward
    e_lat = offset[:2].copy()
    e_depth = float(detection.depth - gains.d_ref)
    v_cam = np.zeros(3)
    lateral_ok = np.abs(e_lat) <= gains.lateral_tolerance
    v_cam[:2] = np.where(lateral_ok, 0.0, gains.k_pz * e_lat)
    depth_ok = abs(e_depth) <= gains.depth_tolerance
    v_cam[2] = 0.0 if depth_ok else -gains.k_x * e_depth  # moving along -z (forward) shortens the distance
    speed = float(np.linalg.norm(v_cam))
    if speed > gains.max_speed:
        v_cam *= gains.max_speed / speed
    return ServoCommand(
        velocity=frame.cam_rot @ v_cam,
        lateral_error=e_lat,
        depth_error=e_depth,
        converged=bool(lateral_ok.all() and depth_ok),
    )
