"""Grounding's frames of a user's video at another rate: label k (the segmenter's 30 fps) is the frame on screen
at k / 30 s, so a 60 fps recording's frame 2k and a 15 fps one's frame k // 2 (160 x 120 frames, a recorded
chain demonstration's background with a moving marker)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from robosubtask.label_frames import LabelRateFrames
from robosubtask_env.demonstrator.video_writer import write_video

BACKGROUND = Path(__file__).parent / "fixtures" / "grounding" / "chain3_0001_heldout.npz"
STEP = 3  # the marker moves this many pixels per source frame


def _video(path: Path, fps: float, n: int) -> Path:
    base = np.load(BACKGROUND)["frames"][0]
    frames = []
    for i in range(n):
        f = base.copy()
        f[10:20, STEP * i : STEP * i + 4] = 255
        frames.append(f)
    write_video(path, np.stack(frames), fps)
    return path


def _marker(frame: np.ndarray) -> int:
    return int(np.argmax(frame[10:20].astype(int).sum(axis=(0, 2)) > 10 * 3 * 250))


@pytest.mark.parametrize("fps, per_label", [(60.0, 2.0), (15.0, 0.5), (30.0, 1.0)])
def test_labels_map_to_source_frames_by_time(tmp_path, fps, per_label):
    n = 48
    path = _video(tmp_path / "v.mp4", fps, n)
    count = int(n * 30.0 / fps)
    frames = LabelRateFrames(path, count)
    assert len(frames) == count
    wanted = [0, 1, 5, count // 2, count - 1]
    frames.prefetch(wanted)
    for k in wanted:
        f = frames[k]
        assert f.shape == (120, 160, 3) and f.dtype == np.uint8
        assert abs(_marker(f) - STEP * int(k * per_label)) <= 1, (k, _marker(f))


def test_bad_indices_and_files(tmp_path):
    path = _video(tmp_path / "v.mp4", 30.0, 10)
    frames = LabelRateFrames(path, 10)
    with pytest.raises(IndexError, match="frame 10"):
        frames[10]
    with pytest.raises(IndexError, match="stops before"):
        LabelRateFrames(path, 20)[15]
    with pytest.raises(ValueError, match="count"):
        LabelRateFrames(path, 0)
    with pytest.raises(FileNotFoundError):
        LabelRateFrames(tmp_path / "none.mp4", 5)
