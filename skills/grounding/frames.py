"""Frame sources: what grounding reads frames from, by index, so it decodes only the few it looks at.

Anything with ``len()`` and ``[index] -> (H, W, 3) uint8 RGB`` is a source (a list of arrays, a (T, H, W, 3)
array). :class:`VideoFrames` reads a video file (PyAV), keeping only the frames asked for; a source with a
``prefetch(indices)`` method is told every index up front, so one pass over the video decodes them all.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

__all__ = ["FrameSource", "VideoFrames", "check_frame"]


class FrameSource(Protocol):
    def __len__(self) -> int: ...

    def __getitem__(self, index: int) -> NDArray[np.uint8]: ...


def check_frame(frame: object, index: int) -> NDArray[np.uint8]:
    """``frame`` as an (H, W, 3) uint8 array, else ValueError naming the frame."""
    arr = np.asarray(frame)
    if arr.ndim != 3 or arr.shape[-1] != 3 or arr.dtype != np.uint8 or min(arr.shape[:2]) < 8:
        raise ValueError(
            f"frame {index}: expected an (H, W, 3) uint8 RGB image of at least 8 x 8, got {arr.dtype} {arr.shape}"
        )
    return arr


class VideoFrames:
    """The frames of a video file, decoded once in order; only the indices asked for (or prefetched) are kept.

    Raises:
        FileNotFoundError: no such file. ValueError: PyAV cannot open it or it has no video stream.
    """

    def __init__(self, path: str | Path) -> None:
        import av

        self.path = Path(path)
        if not self.path.is_file():
            raise FileNotFoundError(f"video not found: {self.path}")
        try:
            with av.open(str(self.path)) as container:
                if not container.streams.video:
                    raise ValueError(f"{self.path} has no video stream")
                stream = container.streams.video[0]
                self._count = int(stream.frames or 0)
        except av.FFmpegError as exc:
            raise ValueError(f"cannot open video {self.path}: {exc}") from None
        self._wanted: set[int] = set()
        self._kept: dict[int, NDArray[np.uint8]] = {}
        self._decoded_all = False

    def prefetch(self, indices: Iterable[int]) -> None:
        """Keep these frames when the video is decoded."""
        self._wanted.update(int(i) for i in indices)

    def __len__(self) -> int:
        if not self._count:
            self._decode(set())
        return self._count

    def __getitem__(self, index: int) -> NDArray[np.uint8]:
        index = int(index)
        if index not in self._kept:
            self._decode(self._wanted | {index})
        if index not in self._kept:
            raise IndexError(f"frame {index} of {self.path}: the video has {self._count} frames")
        return self._kept[index]

    def _decode(self, wanted: set[int]) -> None:
        import av

        if self._decoded_all and not (wanted - set(self._kept)):
            return
        last = max(wanted, default=-1)
        count = 0
        with av.open(str(self.path)) as container:
            stream = container.streams.video[0]
            stream.thread_type = "AUTO"
            for k, frame in enumerate(container.decode(stream)):
                count = k + 1
                if k in wanted and k not in self._kept:
                    self._kept[k] = frame.to_ndarray(format="rgb24")
                if k >= last and self._count:
                    break
        if not self._count or count > self._count:
            self._count = count
        self._decoded_all = True
