"""Dense optical flow between consecutive frames with OpenCV: DIS (default), Farneback, or TV-L1.

TV-L1 (the flow I3D's public flow weights were trained on) needs opencv-contrib's ``cv2.optflow``; DIS is
about ten times faster than Farneback on small frames and is what the default extractor uses.
"""

from __future__ import annotations

import cv2
import numpy as np

METHODS = ("dis", "farneback", "tvl1")


def available_methods() -> tuple[str, ...]:
    """The flow methods this OpenCV build supports."""
    has_tvl1 = hasattr(cv2, "optflow") and hasattr(cv2.optflow, "DualTVL1OpticalFlow_create")
    return tuple(m for m in METHODS if m != "tvl1" or has_tvl1)


class FlowEstimator:
    """Computes the flow from frame t-1 to frame t for a whole clip.

    Args:
        method: ``dis``, ``farneback`` or ``tvl1``.
        dis_preset: DIS preset (0 ultrafast, 1 fast, 2 medium).

    Raises:
        ValueError: for an unknown or unavailable method.
    """

    def __init__(self, method: str = "dis", dis_preset: int = 0) -> None:
        if method not in METHODS:
            raise ValueError(f"unknown flow method {method!r}; expected one of {', '.join(METHODS)}")
        if method not in available_methods():
            raise ValueError(f"flow method {method!r} needs opencv-contrib-python (cv2.optflow is missing)")
        self.method = method
        self.dis_preset = dis_preset
        self._engine = self._new_engine()

    def reset(self) -> None:
        """Start a new clip: OpenCV's DIS carries state from one call into the next, so without a fresh engine
        the first pair of a clip would depend on the clip computed before it (in a worker, on whichever video
        came earlier)."""
        self._engine = self._new_engine()

    def _new_engine(self):
        """A fresh OpenCV flow engine (``None`` for Farneback, a plain function)."""
        if self.method == "dis":
            return cv2.DISOpticalFlow_create(self.dis_preset)
        if self.method == "tvl1":
            return cv2.optflow.DualTVL1OpticalFlow_create()
        return None

    def pair(self, prev: np.ndarray, nxt: np.ndarray) -> np.ndarray:
        """(H, W, 2) float32 flow (dx, dy in pixels) from grey image ``prev`` to ``nxt``."""
        if self.method == "farneback":
            return cv2.calcOpticalFlowFarneback(prev, nxt, None, 0.5, 3, 9, 3, 5, 1.1, 0)
        return self._engine.calc(prev, nxt, None)

    def clip(self, frames: np.ndarray) -> np.ndarray:
        """(T, H, W, 2) float32 flow of (T, H, W, 3) uint8 RGB frames; frame 0 gets the flow of frame 1.

        Raises:
            ValueError: for a malformed or empty frame array.
        """
        frames = np.asarray(frames)
        if frames.ndim != 4 or frames.shape[-1] != 3 or len(frames) == 0:
            raise ValueError(f"frames must be a non-empty (T, H, W, 3) array, got {frames.shape}")
        grey = [cv2.cvtColor(np.ascontiguousarray(f), cv2.COLOR_RGB2GRAY) for f in frames]
        self.reset()
        out = np.zeros((len(frames), *grey[0].shape, 2), dtype=np.float32)
        for t in range(1, len(grey)):
            out[t] = self.pair(grey[t - 1], grey[t])
        if len(grey) > 1:
            out[0] = out[1]
        return out
