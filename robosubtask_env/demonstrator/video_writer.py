"""Writing rendered frames as H.264 mp4 files, atomically (temporary name, then rename)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from robosubtask_io import atomic_path


def write_video(path: str | Path, frames: np.ndarray, fps: float = 30.0, quality: int = 7) -> None:
    """Write (T, H, W, 3) uint8 RGB frames as an H.264 mp4 (even width and height required).

    The file is written under a temporary name in the same folder and renamed at the end, so an interrupted
    write never leaves a truncated video behind.

    Raises:
        ValueError: for an empty or malformed frame array.
    """
    import imageio.v2 as imageio

    frames = np.asarray(frames)
    if frames.ndim != 4 or frames.shape[-1] != 3 or frames.shape[0] == 0 or frames.dtype != np.uint8:
        raise ValueError(
            f"frames must be a non-empty (T, H, W, 3) uint8 array, got {frames.shape} {frames.dtype}"
        )
    if frames.shape[1] % 2 or frames.shape[2] % 2:
        raise ValueError(f"H.264 needs even frame sizes, got {frames.shape[2]}x{frames.shape[1]}")
    path = Path(path)
    with atomic_path(path) as tmp:  # unique to this write: two writers never share a temporary file
        writer = imageio.get_writer(
            str(tmp), fps=fps, codec="libx264", quality=quality, macro_block_size=1, pixelformat="yuv420p"
        )
        try:
            for frame in frames:
                writer.append_data(frame)
        finally:
            writer.close()
