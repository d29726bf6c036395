"""Reading whole videos into memory as RGB frames, with clear errors for missing, unreadable or empty files."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

#: File endings treated as videos (decoded with OpenCV's FFmpeg backend).
VIDEO_SUFFIXES = (".mp4", ".avi", ".mov", ".mkv", ".webm")


def read_video(path: str | Path, max_width: int | None = None) -> np.ndarray:
    """All frames of a video as a (T, H, W, 3) uint8 RGB array.

    Args:
        path: the video file (anything OpenCV's FFmpeg backend decodes, e.g. mp4/H.264).
        max_width: if given, frames wider than this are downscaled (area interpolation, aspect kept).

    Raises:
        FileNotFoundError: if ``path`` does not exist.
        ValueError: if it cannot be decoded or holds no frame.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"video not found: {path}")
    cap = cv2.VideoCapture(str(path))
    if not cap.isOpened():
        raise ValueError(f"cannot open video {path} (not a video file, or an unsupported codec)")
    frames = []
    try:
        while True:
            ok, frame = cap.read()
            if not ok:
                break
            if max_width is not None and frame.shape[1] > max_width:
                height = max(2, round(frame.shape[0] * max_width / frame.shape[1]))
                frame = cv2.resize(frame, (max_width, height), interpolation=cv2.INTER_AREA)
            frames.append(cv2.cvtColor(frame, cv2.COLOR_BGR2RGB))
    finally:
        cap.release()
    if not frames:
        raise ValueError(f"video {path} has no decodable frame (empty or corrupt)")
    return np.stack(frames)
