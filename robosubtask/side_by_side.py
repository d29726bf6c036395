"""The episode as one video: the demonstration and the robot's execution side by side, each labelled.

``side_by_side.mp4`` (written by ``run`` and ``imitate --video``) shows on the left the demonstration with
the sub-task the segmenter decoded for the frame on screen, and on the right the robot with the plan step it
is executing, so one file shows what was read and what was done.

Alignment: both panels run at their own real time from t = 0 (the demonstration at its video's frame rate,
resampled by the segmenter's reader to its 30 fps, one label per frame;
the robot at its control rate, one rendered frame per control step), sampled at :data:`OUTPUT_FPS`; the
video lasts as long as the longer of the two, and the shorter holds its last frame (with its last label)
until the end. The two clocks are not matched step by step: a robot's pick takes as long as it takes.

Panels: the robot's frames keep their rendered size; the demonstration is scaled (aspect kept) to the same
height. A dark band above both carries the labels (``cv2.putText``). The demonstration is read as a stream,
one frame at a time, so a long video of a user's own is never held in memory whole.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable, Iterator, Sequence
from pathlib import Path

import cv2
import numpy as np

__all__ = ["BAND_HEIGHT", "OUTPUT_FPS", "compose_side_by_side", "video_frames", "write_side_by_side"]

#: Output frame rate: the demonstrations' (and the segmenter's training) rate, so no demonstration frame
#: is dropped; the robot's 20 Hz frames are shown for 1.5 output frames on average.
OUTPUT_FPS = 30.0
#: Height of the label band above the panels (px): one line of text at :data:`FONT_SCALE`, and a multiple
#: of H.264's 16-px macroblocks, so the panels' motion does not smear into the text.
BAND_HEIGHT = 32
#: Text size and stroke: legible at the robot render's 480 px panel width.
FONT, FONT_SCALE, FONT_THICKNESS = cv2.FONT_HERSHEY_SIMPLEX, 0.7, 2
BAND_COLOUR, TEXT_COLOUR, TEXT_MARGIN = (24, 24, 24), (255, 255, 255), 8
#: x264's veryfast preset: 40 % less encoding time than its default (medium) at about the same file size
#: on these frames (960x396, measured on a 35 s episode), which matters at 2 to 3 times execution.mp4's pixels.
X264_PRESET = "veryfast"
#: Label prefixes of the two panels.
DEMO_TITLE, ROBOT_TITLE = "demonstration", "robot"
#: Tolerance of the frame-index arithmetic (t * fps lands exactly on integers for equal rates).
_EPS = 1e-9


def video_frames(path: str | Path) -> tuple[Iterator[np.ndarray], float]:
    """A video's RGB frames as a stream at the segmenter's frame rate (the rate its labels are at), full
    size, rotated upright: the segmenter's own reader (:class:`segmenter.extract.video.VideoReader`), so the
    panel shows the frames the labels were read from, whatever the recording's rate.

    Raises:
        FileNotFoundError, ValueError: a missing or unreadable video.
    """
    from segmenter.extract.video import TRAINING_FPS, VideoReader

    # The run has checked the video already (its length, a cut-off file): show what there is.
    reader = VideoReader(path, max_width=None, fps=TRAINING_FPS, max_seconds=None, allow_partial=True)

    def stream() -> Iterator[np.ndarray]:
        with reader:
            yield from reader.frames()

    return stream(), float(TRAINING_FPS)


def _label_band(widths: tuple[int, int], labels: tuple[str, str]) -> np.ndarray:
    """The dark band above the panels, each panel's label drawn over its own width only (smaller text
    where it would not fit, e.g. over a portrait video's narrow panel)."""
    pieces = []
    for width, title, label in zip(widths, (DEMO_TITLE, ROBOT_TITLE), labels, strict=True):
        piece = np.empty((BAND_HEIGHT, width, 3), dtype=np.uint8)
        piece[:] = BAND_COLOUR
        text = f"{title}: {label}"
        (text_w, _), _ = cv2.getTextSize(text, FONT, FONT_SCALE, FONT_THICKNESS)
        scale = FONT_SCALE * min(1.0, (width - 2 * TEXT_MARGIN) / max(text_w, 1))
        baseline = (BAND_HEIGHT + int(22 * scale)) // 2  # Hershey simplex capitals: 22 px at scale 1
        cv2.putText(
            piece, text, (TEXT_MARGIN, baseline), FONT, scale, TEXT_COLOUR, FONT_THICKNESS, cv2.LINE_AA
        )
        pieces.append(piece)
    return np.concatenate(pieces, axis=1)


def _fit_height(frame: np.ndarray, height: int) -> np.ndarray:
    """``frame`` scaled to ``height`` rows, aspect kept, width rounded to even (H.264)."""
    width = max(2, 2 * round(frame.shape[1] * height / frame.shape[0] / 2))
    if frame.shape[:2] == (height, width):
        return frame
    shrink = height < frame.shape[0]
    return cv2.resize(frame, (width, height), interpolation=cv2.INTER_AREA if shrink else cv2.INTER_LINEAR)


def compose_side_by_side(
    demo_frames: Iterable[np.ndarray],
    demo_fps: float,
    demo_labels: Sequence[str],
    demo_label_fps: float,
    robot_frames: Sequence[np.ndarray],
    robot_fps: float,
    robot_labels: Sequence[str],
    out_fps: float = OUTPUT_FPS,
) -> Iterator[tuple[np.ndarray, str, str]]:
    """The side-by-side frames at ``out_fps``, each with the two labels drawn on it: (frame, demo, robot).

    Args:
        demo_frames: the demonstration's RGB frames (any size; read once, in order).
        demo_fps: their frame rate.
        demo_labels: the segmenter's label per frame of the rate ``demo_label_fps`` (label k covers the
            demonstration's time [k, k + 1) / ``demo_label_fps``); empty: no label shown.
        robot_frames: the robot's RGB frames, one per control step, all of one size.
        robot_fps: the control rate.
        robot_labels: the executing plan step of each robot frame (as many as frames).

    Raises:
        ValueError: no robot frame, a label count that is not the robot frames', a rate that is not positive.
    """
    if not robot_frames:
        raise ValueError("no robot frame to show")
    if len(robot_labels) != len(robot_frames):
        raise ValueError(f"{len(robot_labels)} robot labels for {len(robot_frames)} robot frames")
    if min(demo_fps, demo_label_fps, robot_fps, out_fps) <= 0:
        raise ValueError("frame rates must be positive")
    height = robot_frames[0].shape[0]
    robot_end = len(robot_frames) / robot_fps
    demo_iter = iter(demo_frames)
    raw, demo, demo_index, demo_done, shown = None, None, -1, False, -1
    bands: dict[tuple[str, str], np.ndarray] = {}  # a band per label pair: the pairs are few
    for k in itertools.count():
        t = k / out_fps
        wanted = math.floor(t * demo_fps + _EPS)
        while not demo_done and demo_index < wanted:
            nxt = next(demo_iter, None)
            if nxt is None:
                demo_done = True  # the demonstration ended before t: it holds its last frame
            else:
                raw, demo_index = nxt, demo_index + 1
        if raw is None:
            raise ValueError("the demonstration has no frame")
        if demo is None or demo_index != shown:  # scale only the frames that are shown, each once
            demo, shown = _fit_height(raw, height), demo_index
        if demo_done and t >= robot_end - _EPS:
            return
        r = min(math.floor(t * robot_fps + _EPS), len(robot_frames) - 1)
        labels = (_demo_label(demo_labels, demo_index / demo_fps, demo_label_fps), robot_labels[r])
        if labels not in bands:
            bands[labels] = _label_band((demo.shape[1], robot_frames[r].shape[1]), labels)
        yield np.concatenate([bands[labels], np.concatenate([demo, robot_frames[r]], axis=1)]), *labels


def _demo_label(labels: Sequence[str], t: float, label_fps: float) -> str:
    """The label covering time ``t`` of the demonstration (``-`` when there are none)."""
    if not labels:
        return "-"
    return labels[min(math.floor(t * label_fps + _EPS), len(labels) - 1)]


def write_side_by_side(
    path: str | Path,
    demo_video: str | Path,
    demo_labels: Sequence[str],
    robot_frames: Sequence[np.ndarray],
    robot_fps: float,
    robot_labels: Sequence[str],
) -> list[tuple[str, str]]:
    """Write ``path`` (H.264, through the project's one video writer) and return its (demo, robot) labels.

    The demonstration is streamed from ``demo_video`` at the segmenter's frame rate, one label per frame.
    """
    from robosubtask_env.demonstrator import write_video

    frames, demo_fps = video_frames(demo_video)
    labels: list[tuple[str, str]] = []

    def drawn() -> Iterator[np.ndarray]:
        for frame, demo_label, robot_label in compose_side_by_side(
            frames, demo_fps, demo_labels, demo_fps, robot_frames, robot_fps, robot_labels
        ):
            labels.append((demo_label, robot_label))
            yield frame

    write_video(path, drawn(), OUTPUT_FPS, preset=X264_PRESET)
    return labels
