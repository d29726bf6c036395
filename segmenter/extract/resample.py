"""Resampling a stream of timestamped frames to a constant frame rate, by the frames' own timestamps.

The segmenter was trained on videos at one rate (:data:`TRAINING_FPS`); a phone gives 24, 25, 50, 60 fps or a
variable rate. Output frame ``k`` is the frame on screen at ``k / fps`` seconds after the first one (the
latest frame whose timestamp is not after that instant: "sample and hold"), so a 60 fps recording loses every
other frame, a 15 fps one shows each frame twice, and a variable-rate one is read by its timestamps, not its
frame numbers. The number of output frames is the recording's length (last timestamp plus that frame's
duration) times ``fps``. A stream already at ``fps`` comes out frame for frame.

Frames are taken from an iterator and handed on one by one, so nothing but the frame on screen is kept.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator
from typing import Generic, TypeVar

#: The rate the segmenter's training videos have (the simulated demonstrator records at 30 fps:
#: ``robosubtask_env.demonstrator.FPS``, not imported here because the segmenter never imports MuJoCo).
TRAINING_FPS = 30.0
#: A frame whose timestamp is at most this share of an output interval after an output instant still shows
#: at it: container timestamps are rounded to their time base (60 fps at 1/90000 s is 1500.0 ticks, at 1/1000 s
#: 16 or 17 ms), and without the slack a frame due a hair late would be taken one output frame later.
TIME_SLACK = 0.25

#: Frame intervals kept to guess the last frame's duration when the container does not give it.
GAP_SAMPLES = 64

Frame = TypeVar("Frame")
Out = TypeVar("Out")


class Resampler(Generic[Frame, Out]):
    """Turns ``(seconds, frame)`` pairs in presentation order into frames at ``fps`` (see the module docstring).

    Args:
        fps: the output rate.
        convert: applied once to each source frame that is output (e.g. decoding to a small RGB array), so
            frames that are dropped are never converted.

    After the iteration, :attr:`source_frames` is the number of frames read and :attr:`end` the recording's
    length in seconds from its first frame.
    """

    def __init__(self, fps: float, convert: Callable[[Frame], Out]) -> None:
        if fps <= 0:
            raise ValueError(f"fps must be > 0, got {fps}")
        self.fps = float(fps)
        self.convert = convert
        self.source_frames = 0
        self.end = 0.0
        self.emitted = 0

    def run(self, frames: Iterable[tuple[float, float | None, Frame]]) -> Iterator[Out]:
        """Output frames of ``(seconds, duration or None, frame)`` triples (seconds in any origin)."""
        slack = TIME_SLACK / self.fps
        t0: float | None = None
        held: Frame | None = None
        held_out: Out | None = None
        held_t = 0.0
        held_dur: float | None = None
        gaps: list[float] = []
        for seconds, duration, frame in frames:
            if t0 is None:
                t0 = seconds
            rel = seconds - t0
            if held is not None:
                if len(gaps) < GAP_SAMPLES:
                    gaps.append(rel - held_t)
                while (self.emitted / self.fps) + slack < rel:  # output instants before this frame's time
                    if held_out is None:
                        held_out = self.convert(held)
                    yield held_out
                    self.emitted += 1
            if held is None or rel >= held_t:  # a timestamp going backwards does not move time back
                held, held_out, held_t, held_dur = frame, None, rel, duration
            self.source_frames += 1
        if held is None:
            return
        step = held_dur if held_dur and held_dur > 0 else _typical_gap(gaps, self.fps)
        self.end = held_t + step
        total = max(self.emitted, round(self.end * self.fps), 1)  # a one-frame video still gives a frame
        while self.emitted < total:
            if held_out is None:
                held_out = self.convert(held)
            yield held_out
            self.emitted += 1


def _typical_gap(gaps: list[float], fps: float) -> float:
    """The median of the first frame intervals (one output interval if the stream had a single frame)."""
    positive = sorted(g for g in gaps if g > 0)
    return positive[len(positive) // 2] if positive else 1.0 / fps
