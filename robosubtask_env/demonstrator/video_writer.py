"""Writing rendered frames as H.264 mp4 files, atomically (temporary name, then rename)."""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

import numpy as np

from robosubtask_io import atomic_path


def write_video(
    path: str | Path,
    frames: np.ndarray | Iterable[np.ndarray],
    fps: float = 30.0,
    quality: int = 7,
    preset: str | None = None,
) -> None:
    """Write uint8 RGB frames as an H.264 mp4 (even width and height required).

    ``frames`` is a (T, H, W, 3) array or any iterable of (H, W, 3) frames of one size (a generator is
    consumed as it goes, so a long composed video is never held in memory whole). The file is written under
    a temporary name in the same folder and renamed at the end, so an interrupted or failed write never
    leaves a truncated video behind. ``preset``: libx264's speed/size trade-off (``None``: its default).

    Raises:
        ValueError: for no frame, a malformed frame, an odd size or frames of different sizes.
    """
    import imageio.v2 as imageio

    if isinstance(frames, np.ndarray) and (frames.ndim != 4 or frames.shape[0] == 0):
        raise ValueError(
            f"frames must be a non-empty (T, H, W, 3) uint8 array, got {frames.shape} {frames.dtype}"
        )
    path = Path(path)
    with atomic_path(path) as tmp:  # unique to this write: two writers never share a temporary file
        writer = None
        try:
            for frame in frames:
                frame = np.asarray(frame)
                if writer is None:
                    _check_first(frame)
                    writer = imageio.get_writer(
                        str(tmp),
                        fps=fps,
                        codec="libx264",
                        quality=quality,
                        macro_block_size=1,
                        pixelformat="yuv420p",
                        ffmpeg_params=["-preset", preset] if preset else None,
                    )
                    size = frame.shape
                elif frame.shape != size or frame.dtype != np.uint8:
                    raise ValueError(f"frame of {frame.shape} {frame.dtype} among frames of {size} uint8")
                writer.append_data(frame)
        finally:
            if writer is not None:
                writer.close()
        if writer is None:
            raise ValueError("frames must hold at least one (H, W, 3) uint8 frame, got none")


def _check_first(frame: np.ndarray) -> None:
    """The first frame sets the video's size: (H, W, 3) uint8 with H and W even."""
    if frame.ndim != 3 or frame.shape[-1] != 3 or frame.dtype != np.uint8:
        raise ValueError(f"frames must be (H, W, 3) uint8, got {frame.shape} {frame.dtype}")
    if frame.shape[0] % 2 or frame.shape[1] % 2:
        raise ValueError(f"H.264 needs even frame sizes, got {frame.shape[1]}x{frame.shape[0]}")
