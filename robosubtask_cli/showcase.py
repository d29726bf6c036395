"""Writing a rendered episode: the task's start frame (PNG) and the whole motion (MP4), atomically."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import imageio.v2 as imageio
import numpy as np

from robosubtask_env.demonstrator.video_writer import write_video
from robosubtask_io import atomic_path


def write_start_and_motion(frames: Sequence[np.ndarray], out: Path, task: str, fps: int) -> tuple[Path, Path]:
    """Write ``<task>_start.png`` (the first frame) and ``<task>_motion.mp4`` into ``out``.

    Files are written under a temporary name and renamed, so an interrupted run leaves nothing half-written.

    Raises:
        ValueError: if there are no frames.
    """
    if not frames:
        raise ValueError(f"no frames to write for task {task}")
    out.mkdir(parents=True, exist_ok=True)
    png, mp4 = out / f"{task}_start.png", out / f"{task}_motion.mp4"
    with atomic_path(png) as tmp_png:
        imageio.imwrite(tmp_png, frames[0])
    write_video(mp4, np.stack([np.asarray(f) for f in frames]), fps)  # the project's one mp4 writer (atomic)
    return png, mp4
