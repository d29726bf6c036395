"""The side-by-side episode video on synthetic frames (fast): alignment, size, labels, and the writer's stream."""

from __future__ import annotations

import math

import numpy as np
import pytest

from robosubtask.side_by_side import BAND_HEIGHT, compose_side_by_side, write_side_by_side
from robosubtask_env.demonstrator.video_writer import write_video
from segmenter.extract.video import read_video

ROBOT_H, ROBOT_W = 240, 320  # half the real render: room for the labels
DEMO_W = 320  # a 160x120 demonstration scaled to the robot's height


def _frames(n: int, h: int, w: int, start: int = 0) -> list[np.ndarray]:
    """Flat frames whose grey level is start + index: each frame says which it is."""
    return [np.full((h, w, 3), start + i, dtype=np.uint8) for i in range(n)]


def _compose(demo_n=30, demo_fps=30.0, robot_n=40, robot_fps=20.0, demo_labels=None, robot_labels=None):
    demo_labels = ["reach"] * 15 + ["pick"] * 15 if demo_labels is None else demo_labels
    robot_labels = ["reach"] * 20 + ["move"] * 20 if robot_labels is None else robot_labels
    return list(
        compose_side_by_side(
            _frames(demo_n, 120, 160),  # half the robot's height: scaled up to it
            demo_fps,
            demo_labels,
            demo_fps,
            _frames(robot_n, ROBOT_H, ROBOT_W, start=10),
            robot_fps,
            robot_labels,
            out_fps=30.0,
        )
    )


def test_each_panel_runs_at_its_own_time_and_the_shorter_holds_its_last_frame():
    out = _compose()  # demo 1 s at 30 fps, robot 2 s at 20 fps
    assert len(out) == 60  # the longer timeline, 2 s at 30 fps
    for k, (frame, _, _) in enumerate(out):
        assert frame.shape == (BAND_HEIGHT + ROBOT_H, DEMO_W + ROBOT_W, 3)
        demo_panel, robot_panel = frame[BAND_HEIGHT:, :DEMO_W], frame[BAND_HEIGHT:, DEMO_W:]
        assert (demo_panel == min(k, 29)).all(), k  # demo frame k, then its last one held
        assert (robot_panel == 10 + math.floor(k * 20 / 30)).all(), k


def test_labels_follow_each_timeline_and_are_drawn_in_the_band():
    out = _compose()
    demo = [d for _, d, _ in out]
    robot = [r for _, _, r in out]
    assert demo == ["reach"] * 15 + ["pick"] * 45  # the last label is held with the last frame
    assert robot == ["reach"] * 30 + ["move"] * 30  # the robot's 20 frames of reach last 1 s
    band = [f[:BAND_HEIGHT] for f, _, _ in out]
    assert (band[0] == band[14]).all()  # same labels, same band
    left, right = slice(0, DEMO_W), slice(DEMO_W, None)
    assert (band[14][:, left] != band[15][:, left]).any() and (band[14][:, right] == band[15][:, right]).all()
    assert (band[29][:, right] != band[30][:, right]).any() and (band[29][:, left] == band[30][:, left]).all()
    text = band[0] > 128  # white text on the dark band
    assert 0.01 < text.mean() < 0.5


def test_a_longer_demonstration_sets_the_length_and_rates_resample():
    out = _compose(demo_n=90, demo_labels=["reach"] * 90, robot_n=10, robot_labels=["reach"] * 10)
    assert len(out) == 90  # 3 s of demonstration; the robot's 0.5 s held on its last frame
    assert (out[-1][0][BAND_HEIGHT:, DEMO_W:] == 19).all()
    fast = _compose(demo_n=120, demo_fps=60.0, demo_labels=["reach"] * 120)  # 2 s at 60 fps
    assert len(fast) == 60 and (fast[10][0][BAND_HEIGHT:, :DEMO_W] == 20).all()  # every 2nd frame shown


def test_a_portrait_video_gets_a_narrow_panel_and_a_label_that_fits():
    portrait = [np.full((64, 36, 3), 200, dtype=np.uint8)] * 3  # a phone held upright
    (frame, label, _), *_ = compose_side_by_side(
        portrait, 30.0, ["retract"] * 3, 30.0, _frames(2, ROBOT_H, ROBOT_W), 20.0, ["retract"] * 2
    )
    assert frame.shape == (BAND_HEIGHT + ROBOT_H, 136 + ROBOT_W, 3)  # 36 * 240 / 64 = 135 -> 136 (even)
    text = frame[:BAND_HEIGHT, :136] > 128
    assert text.any() and not text[:, -4:].any()  # drawn smaller, not cut at the panel's edge


def test_bad_input_is_named():
    with pytest.raises(ValueError, match="robot frame"):
        _compose(robot_n=0, robot_labels=[])
    with pytest.raises(ValueError, match="3 robot labels for 40"):
        _compose(robot_labels=["reach"] * 3)
    with pytest.raises(ValueError, match="demonstration has no frame"):
        _compose(demo_n=0)


def test_written_through_the_video_writer_with_its_label_list(tmp_path):
    demo = tmp_path / "demo.mp4"
    write_video(demo, np.stack(_frames(30, 120, 160)), 30.0)
    path = tmp_path / "side_by_side.mp4"
    labels = write_side_by_side(
        path, demo, ["reach"] * 30, _frames(40, ROBOT_H, ROBOT_W), 20.0, ["reach"] * 20 + ["move"] * 20
    )
    video = read_video(path)
    assert video.shape == (60, BAND_HEIGHT + ROBOT_H, DEMO_W + ROBOT_W, 3) and len(labels) == 60
    assert labels[0] == ("reach", "reach") and labels[-1] == ("reach", "move")


def test_the_writer_takes_a_stream_and_leaves_nothing_on_bad_frames(tmp_path):
    path = tmp_path / "v.mp4"
    write_video(path, (f for f in _frames(5, 24, 32)), 10.0)
    assert read_video(path).shape == (5, 24, 32, 3)
    for bad, match in [
        (iter([]), "at least one"),
        (_frames(2, 24, 32) + _frames(1, 26, 32), "among frames"),
        (_frames(1, 25, 32), "even"),
    ]:
        with pytest.raises(ValueError, match=match):
            write_video(tmp_path / "bad.mp4", bad)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["v.mp4"]
