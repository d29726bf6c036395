"""The ``hand`` extractor: what the demonstrator's hand does relative to the scene, in a few dozen numbers.

The ``grid`` extractor's thumbnails record the training camera's pixel layout. These channels describe the
moving hand / arm instead, in coordinates of the table's own image extent, so a camera moved a few
centimetres, a different light or other skin, sleeve and table colours change them little:

* the hand is found by what moves, never by its colour: a pixel moves when its colour differs from
  ``LAG`` frames earlier by more than the clip's noise (``MOTION_GREY`` + ``NOISE_GAIN`` x the frame's
  median difference), so pixel noise and light level do not make motion;
* the table is the first frame's region flood-filled from the image's lower centre (:func:`table_box`);
  positions are given in its bounding box, velocities in its width;
* the optical flow (DIS, :class:`~segmenter.extract.flow.FlowEstimator`, reset per clip) inside the moving
  region gives its direction, speed and an affine fit whose divergence and curl mark lifting towards the
  camera and the tilt of a pour;
* a tracker keeps the hand's last position while it rests (grasping, pouring), and everything is also given
  relative to where the hand was when it first moved;
* pixels that changed since the first frame but have not moved recently are the scene's changes (an
  object put somewhere else, handed away or wiped over); their extent and position relative to the hand.

Two streams of ``STREAM_DIM`` channels, so RoboSubtaskNet's two-stream fusion applies: "where"
(:data:`WHERE_CHANNELS`) and "motion" (:data:`MOTION_CHANNELS`). Everything is computed on frames
reduced to ``FLOW_WIDTH`` / 2 pixels (the flow at ``FLOW_WIDTH``), about half a millisecond a frame.
"""

from __future__ import annotations

from collections.abc import Iterable

import cv2
import numpy as np

from robosubtask_vision import table_surface
from segmenter.extract.default import GridExtractor
from segmenter.extract.flow import FlowEstimator

#: The flow is computed at this width (DIS ultrafast is 7x slower at 80 than at 96), everything else at half.
FLOW_WIDTH = 96
#: Gaussian blur (pixels at FLOW_WIDTH) of the grey frames the flow is computed on: suppresses sensor noise.
FLOW_BLUR = 1.0
#: Motion is the colour change over this many frames (slow hands move well under a pixel a frame).
LAG = 2
#: A pixel moves when its colour change exceeds this (of 255) plus NOISE_GAIN x the frame's median change.
MOTION_GREY = 8.0
NOISE_GAIN = 3.0
#: The hand's front: the moving pixels nearest the camera (lowest in the image), this share of the motion.
FRONT_SHARE = 0.2
#: The tracker moves to a frame's measurement by energy / (energy + TRACK_ENERGY): still frames keep it.
TRACK_ENERGY = 0.5
#: Motion energy (mean over-threshold change x 100) at which the hand counts as having started to move.
START_ENERGY = 0.2
#: Velocities are differences of tracked positions over this many frames.
VEL_LAG = 4
#: Scene change: colour change from the first frame above this (of 255), where nothing moved recently.
CHANGE_GREY = 30.0
#: A pixel has moved recently when it moved in the last RECENT frames.
RECENT = 30
#: The table's extent: these percentiles of its pixels' coordinates (robust to stray table-coloured pixels).
TABLE_PERCENTILES = (2.0, 98.0)
#: Flows and velocities are reported in hundredths of a table width per frame.
VELOCITY_UNIT = 100.0
#: Regularises the affine flow fit (pixels^2 at half FLOW_WIDTH) when the moving region is a line or a point.
FIT_EPS = 1.0

WHERE_CHANNELS = (
    "hand_x", "hand_y", "from_start_x", "from_start_y", "from_start_dist", "centroid_x", "centroid_y",
    "spread_x", "spread_y", "reach", "change_area", "change_to_hand_x", "change_to_hand_y",
    "change_to_hand_dist", "change_from_start_x", "change_from_start_y",
)  # fmt: skip
MOTION_CHANNELS = (
    "energy", "area", "flow_x", "flow_y", "speed", "coherence", "divergence", "curl", "shear_a", "shear_b",
    "hand_vx", "hand_vy", "hand_speed", "centroid_vx", "centroid_vy", "reach_rate",
)  # fmt: skip
STREAM_DIM = len(WHERE_CHANNELS)
assert len(MOTION_CHANNELS) == STREAM_DIM


def table_box(frame: np.ndarray) -> tuple[float, float, float, float]:
    """(x0, y0, x1, y1) in pixels of the table's image extent in one RGB frame (the whole frame if not found):
    percentiles of :func:`robosubtask_vision.table_surface`'s pixels."""
    h, w = frame.shape[:2]
    surface = table_surface(frame)
    if surface is None:
        return 0.0, 0.0, float(w), float(h)  # no table-sized region at any tolerance: the image is the frame
    ys, xs = np.nonzero(surface)
    lo, hi = TABLE_PERCENTILES
    x0, x1 = np.percentile(xs, [lo, hi])
    y0, y1 = np.percentile(ys, [lo, hi])
    return float(x0), float(y0), float(max(x1, x0 + 1)), float(max(y1, y0 + 1))


def _check_frame(frame: np.ndarray) -> None:
    """A frame the hand extractor reads: (H, W, 3) uint8 RGB of at least 4 x 4 pixels, else ValueError."""
    if frame.ndim != 3 or frame.shape[-1] != 3:
        raise ValueError(f"frames must be (H, W, 3) RGB, got a frame of shape {frame.shape}")
    if frame.dtype != np.uint8:
        raise ValueError(f"frames must be uint8 RGB, got {frame.dtype}")
    if frame.shape[0] < 4 or frame.shape[1] < 4:
        raise ValueError(f"frames must be at least 4 x 4 pixels, got {frame.shape[1]} x {frame.shape[0]}")


def colour_change(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(T, h, w) largest per-channel absolute difference of two (T, h, w, 3) uint8 stacks (OpenCV: fast)."""
    d = cv2.absdiff(
        np.ascontiguousarray(a).reshape(-1, a.shape[2] * 3),
        np.ascontiguousarray(b).reshape(-1, b.shape[2] * 3),
    )
    d = d.reshape(a.shape)
    return np.maximum(np.maximum(d[..., 0], d[..., 1]), d[..., 2]).astype(np.float32)


class HandExtractor:
    """Hand-, motion- and scene-change features, one column per frame (see the module docstring).

    Args:
        flow_method: see :class:`~segmenter.extract.flow.FlowEstimator`.
    """

    name = "hand"
    native_stride = 1

    def __init__(self, flow_method: str = "dis") -> None:
        self.flow = FlowEstimator(flow_method)

    @property
    def dims(self) -> tuple[int, int]:
        """Channels of the (where, motion) streams."""
        return STREAM_DIM, STREAM_DIM

    def __call__(self, frames: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(STREAM_DIM, T) "where" and (STREAM_DIM, T) "motion" float32 features of (T, H, W, 3) uint8 frames.

        Raises:
            ValueError: for a malformed or empty frame array, or frames that are not uint8.
        """
        frames = np.asarray(frames)
        if frames.ndim != 4 or frames.shape[-1] != 3 or len(frames) == 0:
            raise ValueError(f"frames must be a non-empty (T, H, W, 3) array, got {frames.shape}")
        return self.stream(frames)

    def stream(self, frames: Iterable[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
        """The same features of (H, W, 3) uint8 RGB frames taken one at a time (e.g. as a video is decoded):
        only each frame's reduced copy and flow are kept, so a long video is never held whole.

        Raises:
            ValueError: for no frame, or frames that are not uint8 RGB of at least 4 x 4 pixels, all one size.
        """
        self.flow.reset()  # a new clip: its flow must not depend on the clip before
        first, small, flow = self._reduce(frames)
        t, h, w = small.shape[:3]
        x0, y0, x1, y1 = (v * w / first.shape[1] for v in table_box(first))
        sx, sy = x1 - x0, y1 - y0
        flow /= sx  # table widths per frame

        change = np.zeros((t, h, w), dtype=np.float32)
        if t > LAG:  # shorter clips have no LAG-earlier frame at all: no motion
            change[LAG:] = colour_change(small[LAG:], small[:-LAG])
            change[1:LAG] = change[LAG]  # the first frames have no LAG-earlier frame: the hand is at rest
        noise = np.median(change.reshape(t, -1), axis=1)[:, None, None]
        motion = np.maximum(change - (MOTION_GREY + NOISE_GAIN * noise), 0.0).reshape(t, h * w)
        mass = motion.sum(axis=1)
        total = np.maximum(mass, 1e-6)[:, None]
        energy = VELOCITY_UNIT * mass / (h * w * 255.0)

        ys, xs = (a.reshape(-1).astype(np.float32) for a in np.mgrid[0:h, 0:w])
        basis = np.stack([np.ones_like(xs), xs, ys, xs * xs, ys * ys, xs * ys], axis=1)  # (h w, 6)
        _, cx, cy, mxx, myy, mxy = (motion @ basis / total).T
        vxx, vyy, vxy = mxx - cx * cx, myy - cy * cy, mxy - cx * cy
        u, v = flow[..., 0].reshape(t, -1), flow[..., 1].reshape(t, -1)
        mu, mux, muy = ((motion * u) @ basis[:, :3] / total).T
        mv, mvx, mvy = ((motion * v) @ basis[:, :3] / total).T
        speed = (motion * np.hypot(u, v)).sum(axis=1) / total[:, 0]
        # affine fit u ~ a0 + a1 dx + a2 dy, v ~ b0 + b1 dx + b2 dy, by the weighted normal equations
        cu = (mux - mu * cx, muy - mu * cy)
        cv = (mvx - mv * cx, mvy - mv * cy)
        det = (vxx + FIT_EPS) * (vyy + FIT_EPS) - vxy**2
        a1 = ((vyy + FIT_EPS) * cu[0] - vxy * cu[1]) / det
        a2 = ((vxx + FIT_EPS) * cu[1] - vxy * cu[0]) / det
        b1 = ((vyy + FIT_EPS) * cv[0] - vxy * cv[1]) / det
        b2 = ((vxx + FIT_EPS) * cv[1] - vxy * cv[0]) / det
        fit_scale = VELOCITY_UNIT * sx  # a1.. are (table widths / frame) per pixel: per table width instead
        vxx, vyy = np.maximum(vxx, 0.0), np.maximum(vyy, 0.0)

        front_x, front_y = self._front(motion.reshape(t, h, w), basis, cx, cy, mass)
        hand = self._track(np.stack([front_x, front_y], 1), energy)
        body = self._track(np.stack([cx, cy], 1), energy)
        moved = np.nonzero(energy > START_ENERGY)[0]
        start = hand[moved[0]] if len(moved) else hand[0]
        change_x, change_y, change_area = self._scene_change(small, motion, basis)
        has_change = change_area > 0
        change_xy = np.where(has_change[:, None], np.stack([change_x, change_y], 1), hand)

        scale = np.array([sx, sy], dtype=np.float32)
        hand_n = (hand - (x0, y0)) / scale
        body_n = (body - (x0, y0)) / scale
        start_n = (start - (x0, y0)) / scale
        change_n = (change_xy - (x0, y0)) / scale
        reach = np.linalg.norm(hand_n - body_n, axis=1)
        where = [
            *hand_n.T, *(hand_n - start_n).T, np.linalg.norm(hand_n - start_n, axis=1), *body_n.T,
            np.sqrt(vxx) / sx, np.sqrt(vyy) / sy, reach, np.sqrt(change_area),
            *(change_n - hand_n).T, np.linalg.norm(change_n - hand_n, axis=1), *(change_n - start_n).T,
        ]  # fmt: skip
        hand_v, body_v = self._velocity(hand_n), self._velocity(body_n)
        coherence = np.hypot(mu, mv) / np.maximum(speed, 1e-9)
        motion_feats = [
            np.log1p(energy), np.sqrt((motion > 0).mean(axis=1)), VELOCITY_UNIT * mu, VELOCITY_UNIT * mv,
            VELOCITY_UNIT * speed, coherence, fit_scale * (a1 + b2), fit_scale * (b1 - a2),
            fit_scale * (a1 - b2), fit_scale * (a2 + b1), *(VELOCITY_UNIT * hand_v).T,
            VELOCITY_UNIT * np.linalg.norm(hand_v, axis=1), *(VELOCITY_UNIT * body_v).T,
            VELOCITY_UNIT * self._velocity(reach[:, None])[:, 0],
        ]  # fmt: skip
        return (
            np.ascontiguousarray(np.stack(where), dtype=np.float32),
            np.ascontiguousarray(np.stack(motion_feats), dtype=np.float32),
        )

    def _reduce(self, frames: Iterable[np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The first frame at FLOW_WIDTH, all frames at half that (T, h, w, 3) uint8, their flow (T, h, w, 2) in
        pixels at that half size."""
        first = None
        smalls: list[np.ndarray] = []
        flows: list[np.ndarray] = []
        prev = None
        for frame in frames:
            if first is None:
                _check_frame(frame)
                shape = frame.shape
                height, width = shape[:2]
                big = (
                    (FLOW_WIDTH, max(4, round(height * FLOW_WIDTH / width)))
                    if width > FLOW_WIDTH
                    else (width, height)
                )
                half = (max(2, big[0] // 2), max(2, big[1] // 2))
                scale = half[0] / big[0]
                first = cv2.resize(frame, big, interpolation=cv2.INTER_LINEAR)
            elif frame.shape != shape:
                raise ValueError(f"frames change size: {frame.shape} after {shape}")
            # linear to FLOW_WIDTH (4x cheaper than area averaging at a non-integer factor), the blur and the
            # exact 2x area step below take out what it aliases
            reduced = cv2.resize(frame, big, interpolation=cv2.INTER_LINEAR)
            smalls.append(cv2.resize(reduced, half, interpolation=cv2.INTER_AREA))
            grey = cv2.GaussianBlur(cv2.cvtColor(reduced, cv2.COLOR_RGB2GRAY), (0, 0), FLOW_BLUR)
            if prev is not None:
                flows.append(
                    cv2.resize(self.flow.pair(prev, grey), half, interpolation=cv2.INTER_AREA) * scale
                )
            prev = grey
        if first is None:
            raise ValueError("frames must be a non-empty sequence of (H, W, 3) frames, got none")
        small = np.stack(smalls)
        del smalls
        flow = np.zeros((len(small), half[1], half[0], 2), dtype=np.float32)
        for k, f in enumerate(flows, start=1):
            flow[k] = f
        if len(small) > 1:
            flow[0] = flow[1]
        return first, small, flow

    @staticmethod
    def _front(motion, basis, cx, cy, mass) -> tuple[np.ndarray, np.ndarray]:
        """Centroid of the lowest FRONT_SHARE of each frame's (T, h, w) motion (the hand, not the arm behind)."""
        t, h, w = motion.shape
        rows = motion.sum(axis=2)  # (T, h) motion per image row
        from_bottom = np.cumsum(rows[:, ::-1], axis=1)[:, ::-1]  # motion at or below each row
        keep = from_bottom - rows < FRONT_SHARE * mass[:, None]  # rows with under the share below them
        weights = (motion * keep[:, :, None]).reshape(t, h * w)
        sums = weights @ basis[:, :3]
        still = sums[:, 0] <= 0  # no motion at all: the whole-region centroid (the image origin then)
        safe = np.where(still, 1.0, sums[:, 0])
        return np.where(still, cx, sums[:, 1] / safe), np.where(still, cy, sums[:, 2] / safe)

    @staticmethod
    def _track(points: np.ndarray, energy: np.ndarray) -> np.ndarray:
        """(T, 2) positions that follow ``points`` in proportion to the motion energy and hold while still."""
        out = np.empty_like(points)
        moved = np.nonzero(energy > START_ENERGY)[0]
        pos = points[moved[0]] if len(moved) else points[0]  # before the first motion: where it first moves
        for k in range(len(points)):
            gain = energy[k] / (energy[k] + TRACK_ENERGY)
            pos = pos + gain * (points[k] - pos)
            out[k] = pos
        return out

    @staticmethod
    def _velocity(track: np.ndarray) -> np.ndarray:
        """(T, D) difference of a track over VEL_LAG frames (centred where the clip allows), per frame."""
        n = len(track)
        ahead = np.minimum(np.arange(n) + VEL_LAG // 2, n - 1)
        behind = np.maximum(np.arange(n) - (VEL_LAG - VEL_LAG // 2), 0)
        span = np.maximum(ahead - behind, 1)[:, None]
        return (track[ahead] - track[behind]) / span

    @staticmethod
    def _scene_change(small, motion, basis) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per frame: centroid x, y and area share of pixels changed since frame 0 and not moving recently."""
        t = len(small)
        moving = np.cumsum(motion > 0, axis=0, dtype=np.int32)  # (T, h w) frames moved so far
        behind = np.concatenate([np.zeros((RECENT, moving.shape[1]), np.int32), moving])[:t]
        static = moving == behind  # no motion in the last RECENT frames
        first = np.broadcast_to(small[0], small.shape)
        changed = ((colour_change(small, first).reshape(t, -1) > CHANGE_GREY) & static).astype(np.float32)
        sums = changed @ basis[:, :3]
        total = np.maximum(sums[:, 0], 1e-6)
        return sums[:, 1] / total, sums[:, 2] / total, sums[:, 0] / changed.shape[1]


class GridHandExtractor:
    """The grid extractor's streams with the hand extractor's appended: (768 + 16, 768 + 16) channels.

    Args:
        grid: cells per side of the grid thumbnails.
    """

    name = "grid+hand"
    native_stride = 1

    def __init__(self, grid: int = 16) -> None:
        self.grid = GridExtractor(grid)
        self.hand = HandExtractor()

    @property
    def dims(self) -> tuple[int, int]:
        """Channels of the (rgb + where, flow + motion) streams."""
        return self.grid.dims[0] + STREAM_DIM, self.grid.dims[1] + STREAM_DIM

    def __call__(self, frames: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(D_rgb + 16, T) and (D_flow + 16, T) float32 features of (T, H, W, 3) uint8 RGB frames.

        Raises:
            ValueError: for a malformed or empty frame array.
        """
        where, motion = self.hand(frames)  # validates the frames
        rgb, flow = self.grid(frames)
        return np.concatenate([rgb, where]), np.concatenate([flow, motion])
