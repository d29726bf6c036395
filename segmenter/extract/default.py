"""The offline default extractor: spatial grids of colour and of optical flow, no learned weights.

Each frame is reduced to a ``grid x grid`` thumbnail (area averaging) in two streams:

* RGB: the thumbnail's three colour channels in [0, 1] (``3 * grid**2`` values): where the hand, the held
  object and the targets are.
* flow: per cell, the mean flow (dx, dy) and mean flow magnitude, in pixels per frame scaled by the frame
  width / 160 so that the numbers do not depend on the rendering resolution (``3 * grid**2`` values): what moves,
  where and which way (lifting, tilting, wiping strokes, withdrawing).

With the default grid of 16 both streams have 768 channels. The segmenter z-scores every channel on the
training split and its temporal convolutions add the context a single frame lacks. The cost is dominated by
the flow (DIS ultrafast at up to 160 px width), a few tenths of a millisecond a frame.
"""

from __future__ import annotations

import cv2
import numpy as np

from segmenter.extract.flow import FlowEstimator

#: Frames wider than this are downscaled before the flow is computed.
FLOW_WIDTH = 160


class GridExtractor:
    """Colour-grid and flow-grid features, one column per frame.

    Args:
        grid: cells per side of the thumbnail.
        flow_method: see :class:`~segmenter.extract.flow.FlowEstimator`.
    """

    name = "grid"
    native_stride = 1

    def __init__(self, grid: int = 16, flow_method: str = "dis") -> None:
        if grid < 1:
            raise ValueError(f"grid must be >= 1, got {grid}")
        self.grid = grid
        self.flow = FlowEstimator(flow_method)

    @property
    def dims(self) -> tuple[int, int]:
        """Channels of the (rgb, flow) streams."""
        return 3 * self.grid**2, 3 * self.grid**2

    def __call__(self, frames: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(D_rgb, T) and (D_flow, T) float32 features of (T, H, W, 3) uint8 RGB frames.

        Raises:
            ValueError: for a malformed or empty frame array.
        """
        frames = np.asarray(frames)
        if frames.ndim != 4 or frames.shape[-1] != 3 or len(frames) == 0:
            raise ValueError(f"frames must be a non-empty (T, H, W, 3) array, got {frames.shape}")
        self.flow.reset()  # a new clip: its flow must not depend on the clip before
        g = self.grid
        n = len(frames)
        rgb_feat = np.empty((n, g, g, 3), dtype=np.float32)
        flow_feat = np.zeros((n, g, g, 3), dtype=np.float32)
        scale = 1.0
        prev = None
        for t, frame in enumerate(frames):
            rgb_feat[t] = cv2.resize(frame, (g, g), interpolation=cv2.INTER_AREA)
            small = frame
            if frame.shape[1] > FLOW_WIDTH:
                height = max(2, round(frame.shape[0] * FLOW_WIDTH / frame.shape[1]))
                small = cv2.resize(frame, (FLOW_WIDTH, height), interpolation=cv2.INTER_AREA)
            scale = 160.0 / small.shape[1]
            grey = cv2.cvtColor(np.ascontiguousarray(small), cv2.COLOR_RGB2GRAY)
            if prev is not None:
                flow = self.flow.pair(prev, grey)
                mag = cv2.magnitude(flow[..., 0], flow[..., 1])
                flow_feat[t, ..., :2] = cv2.resize(flow, (g, g), interpolation=cv2.INTER_AREA)
                flow_feat[t, ..., 2] = cv2.resize(mag, (g, g), interpolation=cv2.INTER_AREA)
            prev = grey
        if n > 1:
            flow_feat[0] = flow_feat[1]
        rgb_out = rgb_feat.reshape(n, -1).T / 255.0
        flow_out = flow_feat.reshape(n, -1).T * scale
        return np.ascontiguousarray(rgb_out, dtype=np.float32), np.ascontiguousarray(
            flow_out, dtype=np.float32
        )
