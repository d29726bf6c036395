"""A demonstration video's frames at the segmenter's label rate, the frame source grounding reads.

The segmenter labels a video resampled by its timestamps to :data:`~segmenter.extract.resample.TRAINING_FPS`
(a phone's 24, 60 or variable-rate recording included), so label ``k`` belongs to the frame on screen at
``k / fps`` s, not to the file's ``k``-th frame. :class:`LabelRateFrames` gives grounding exactly those frames
(the segmenter's own reader: same resampling, same downscaling to its width), decoding the video once and
keeping only the indices grounding asks for up front (``prefetch``).
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from segmenter.extract.resample import TRAINING_FPS
from segmenter.extract.video import VIDEO_WIDTH, VideoReader

__all__ = ["LabelRateFrames"]


class LabelRateFrames:
    """Frames ``0 .. count - 1`` of ``path`` at ``fps`` (by timestamps), each an (H, W, 3) uint8 RGB array at most
    ``max_width`` wide; ``count`` is the number of labels (the segmenter's frame count, so no decoding is needed
    to know it).

    Raises:
        FileNotFoundError / segmenter.extract.video.VideoError: as :class:`VideoReader` (no such file, not a
        video). IndexError: an index outside ``0 .. count - 1``, or one the video does not reach.
    """

    def __init__(
        self, path: str | Path, count: int, fps: float = TRAINING_FPS, max_width: int | None = VIDEO_WIDTH
    ) -> None:
        if count < 1:
            raise ValueError(f"count must be >= 1, got {count}")
        self.path, self.count, self.fps, self.max_width = Path(path), int(count), float(fps), max_width
        VideoReader(
            self.path, max_width=max_width, fps=fps, max_seconds=None
        ).close()  # refuse a bad file now
        self._wanted: set[int] = set()
        self._kept: dict[int, NDArray[np.uint8]] = {}

    def prefetch(self, indices: Iterable[int]) -> None:
        """Keep these frames when the video is decoded."""
        self._wanted.update(int(i) for i in indices)

    def __len__(self) -> int:
        return self.count

    def __getitem__(self, index: int) -> NDArray[np.uint8]:
        index = int(index)
        if not 0 <= index < self.count:
            raise IndexError(f"frame {index} of {self.path}: {self.count} frames at {self.fps:g} fps")
        if index not in self._kept:
            self._decode(self._wanted | {index})
        if index not in self._kept:
            raise IndexError(f"frame {index} of {self.path}: the video stops before it")
        return self._kept[index]

    def _decode(self, wanted: set[int]) -> None:
        last = max(wanted)
        with VideoReader(
            self.path, max_width=self.max_width, fps=self.fps, max_seconds=None, allow_partial=True
        ) as reader:
            for k, frame in enumerate(reader.frames()):
                if k in wanted:
                    self._kept[k] = frame
                if k >= last:
                    break
