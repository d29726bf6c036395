"""The demonstrator's right hand and forearm: visual-only mocap parts posed kinematically every frame.

The hand frame is the *grasp frame*: its origin is the point the hand closes around (an object's axis at its
grasp height), its x axis the horizontal approach direction and its z axis world-up. The palm body (a mocap
body carrying the palm, forearm and sleeve geoms) sits at that frame; each finger is two capsule segments,
each its own mocap body, curled in the hand's horizontal plane around the grasp point by the closure
``grip`` (0 = open, 1 = wrapped around an object of the given radius). Nothing of the hand collides: objects
are carried by a weld to the palm body once the fingers have closed.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

PALM_BODY = "demo_palm"
#: Finger name -> (base y sign, base z offset, proximal length, distal length) in hand units (scale 1).
FINGERS: dict[str, tuple[float, float, float, float]] = {
    "index": (1.0, 0.030, 0.046, 0.040),
    "middle": (1.0, 0.010, 0.050, 0.043),
    "ring": (1.0, -0.010, 0.047, 0.040),
    "little": (1.0, -0.028, 0.038, 0.032),
    "thumb": (-1.0, 0.012, 0.040, 0.034),
}
PALM_HALF = (0.012, 0.040, 0.045)
FINGER_RADIUS = 0.0085
#: Distance from the grasp point to the palm's centre (hand units).
PALM_OFFSET = 0.047
OPEN_CURL = 0.12
#: Finger poses remembered per (closure, radius); cleared when full (a closing ramp gives a new closure a frame).
SEGMENT_CACHE_SIZE = 64


@dataclass(frozen=True)
class HandStyle:
    """Appearance of one demonstrator: size factor, skin and sleeve colours."""

    scale: float = 1.0
    skin_rgba: tuple[float, float, float, float] = (0.87, 0.67, 0.53, 1.0)
    sleeve_rgba: tuple[float, float, float, float] = (0.2, 0.3, 0.5, 1.0)


def _visual(rgba: tuple[float, ...]) -> dict:
    return dict(contype=0, conaffinity=0, rgba=list(rgba), group=1, mass=0.0, density=0.0)


def add_demo_hand(world: mujoco.MjsBody, style: HandStyle, rest: np.ndarray) -> None:
    """Add the palm (with forearm and sleeve) and the finger segments as mocap bodies under ``world``."""
    s = style.scale
    palm = world.add_body(name=PALM_BODY, mocap=True, pos=list(rest))
    skin = _visual(style.skin_rgba)
    palm.add_geom(
        name="demo_palm_geom",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[PALM_HALF[0] * s, PALM_HALF[1] * s, PALM_HALF[2] * s],
        pos=[-PALM_OFFSET * s, 0, 0],
        **skin,
    )
    wrist = np.array([-(PALM_OFFSET + 0.01) * s, -0.01 * s, -0.02 * s])
    elbow = wrist + np.array([-0.26, -0.02, 0.11]) * s
    cuff = wrist + 0.45 * (elbow - wrist)
    palm.add_geom(
        name="demo_forearm",
        type=mujoco.mjtGeom.mjGEOM_CAPSULE,
        fromto=[*wrist, *cuff],
        size=[0.026 * s, 0, 0],
        **skin,
    )
    palm.add_geom(
        name="demo_sleeve",
        type=mujoco.mjtGeom.mjGEOM_CAPSULE,
        fromto=[*cuff, *(elbow + (elbow - cuff) * 0.6)],
        size=[0.036 * s, 0, 0],
        **_visual(style.sleeve_rgba),
    )
    for name, (_, _, l1, l2) in FINGERS.items():
        for seg, length in (("p", l1), ("d", l2)):
            body = world.add_body(name=f"demo_{name}_{seg}", mocap=True, pos=list(rest))
            radius = FINGER_RADIUS * s * (1.1 if name == "thumb" else 1.0) * (0.92 if seg == "d" else 1.0)
            body.add_geom(
                name=f"demo_{name}_{seg}_geom",
                type=mujoco.mjtGeom.mjGEOM_CAPSULE,
                fromto=[0, 0, 0, length * s, 0, 0],
                size=[radius, 0, 0],
                **skin,
            )


def _chain(
    base: np.ndarray, sign: float, l1: float, l2: float, curl: float
) -> tuple[np.ndarray, float, float]:
    """Tip position (x, y) and the two segment angles of a finger curled by ``curl`` rad per joint."""
    a1 = -sign * curl
    a2 = -sign * 2 * curl
    p1 = base + l1 * np.array([np.cos(a1), np.sin(a1)])
    tip = p1 + l2 * np.array([np.cos(a2), np.sin(a2)])
    return tip, a1, a2


def closed_curl(radius: float, scale: float, sign: float, l1: float, l2: float) -> float:
    """Curl (rad per joint) at which a finger's tip comes back to a circle ``radius`` around the grasp point."""
    base = _finger_base(scale, sign)
    target = radius + FINGER_RADIUS * scale
    curls = np.linspace(OPEN_CURL, 1.5, 120)
    for curl in curls:
        tip, _, _ = _chain(base, sign, l1 * scale, l2 * scale, float(curl))
        if tip[0] > -0.2 * radius and np.linalg.norm(tip) <= target:
            return float(curl)
    return float(curls[-1])


def _finger_base(scale: float, sign: float) -> np.ndarray:
    return np.array([(-PALM_OFFSET + 0.006) * scale, sign * PALM_HALF[1] * scale])


class HandPoser:
    """Resolves the hand's mocap ids in a compiled model and writes its pose into ``data.mocap_*``."""

    def __init__(self, model: mujoco.MjModel, style: HandStyle) -> None:
        self.style = style
        self.palm_mocap = int(model.body_mocapid[model.body(PALM_BODY).id])
        self.palm_body = model.body(PALM_BODY).id
        self.segments = {
            name: (
                int(model.body_mocapid[model.body(f"demo_{name}_p").id]),
                int(model.body_mocapid[model.body(f"demo_{name}_d").id]),
            )
            for name in FINGERS
        }
        self._curl_cache: dict[float, dict[str, float]] = {}
        self._segment_cache: dict[tuple[float, float], list[tuple[int, np.ndarray, np.ndarray]]] = {}

    def _closed(self, radius: float) -> dict[str, float]:
        key = round(radius, 4)
        if key not in self._curl_cache:
            s = self.style.scale
            self._curl_cache[key] = {
                name: closed_curl(radius, s, sign, l1, l2) for name, (sign, _, l1, l2) in FINGERS.items()
            }
        return self._curl_cache[key]

    def set_palm(self, data: mujoco.MjData, pos: np.ndarray, quat: np.ndarray) -> None:
        data.mocap_pos[self.palm_mocap] = pos
        data.mocap_quat[self.palm_mocap] = quat

    def set_fingers(
        self, data: mujoco.MjData, pos: np.ndarray, quat: np.ndarray, grip: float, radius: float
    ) -> None:
        """Pose every finger segment for closure ``grip`` around an object of ``radius`` (m)."""
        rot = np.empty(9)
        mujoco.mju_quat2Mat(rot, quat)
        rot = rot.reshape(3, 3)
        seg_quat = np.empty(4)
        for mocap, local, turn in self._finger_segments(float(grip), radius):
            data.mocap_pos[mocap] = pos + rot @ local
            mujoco.mju_mulQuat(seg_quat, quat, turn)
            data.mocap_quat[mocap] = seg_quat

    def _finger_segments(self, grip: float, radius: float) -> list[tuple[int, np.ndarray, np.ndarray]]:
        """(mocap id, offset in the hand frame, rotation in the hand frame) of every finger segment at closure
        ``grip`` around ``radius``; remembered, since a demonstration holds a few closures for many frames."""
        key = (grip, round(radius, 4))
        if key not in self._segment_cache:
            if len(self._segment_cache) >= SEGMENT_CACHE_SIZE:  # the closing and opening ramps' grips
                self._segment_cache.clear()
            s, closed, rows = self.style.scale, self._closed(radius), []
            for name, (sign, dz, l1, l2) in FINGERS.items():
                curl = OPEN_CURL + float(np.clip(grip, 0.0, 1.0)) * (closed[name] - OPEN_CURL)
                base = _finger_base(s, sign)
                _, a1, a2 = _chain(base, sign, l1 * s, l2 * s, curl)
                joint = base + l1 * s * np.array([np.cos(a1), np.sin(a1)])
                for mocap, origin, angle in zip(self.segments[name], (base, joint), (a1, a2)):
                    local = np.array([origin[0], origin[1], dz * s])
                    rows.append((mocap, local, np.array([np.cos(angle / 2), 0.0, 0.0, np.sin(angle / 2)])))
            self._segment_cache[key] = rows
        return self._segment_cache[key]
