"""Reading videos as a stream of small RGB frames at the segmenter's frame rate, with clear errors.

Decoding is PyAV's (FFmpeg). Every frame is downscaled as it is decoded (FFmpeg's area scaler, straight from
the decoder's YUV) and the full-size frame dropped, so memory depends on the small frames' size, not on the
recording's resolution. Frames are resampled by their timestamps to :data:`TRAINING_FPS`
(:mod:`segmenter.extract.resample`), and a stream's display rotation (portrait phone videos) is applied.

Refused with a clear message (:class:`VideoError`, a ``ValueError``; a missing file is a ``FileNotFoundError``):
a file FFmpeg cannot open, one with no video stream or no decodable frame, one longer than ``max_seconds``
(checked on the container's header, before anything is decoded), and one cut off: fewer decodable frames than
its container declares (an interrupted copy or upload), unless ``allow_partial``. FFmpeg's own log lines never
reach the terminal: they are captured and quoted in the message.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import av
import av.logging
import numpy as np

from segmenter.extract.resample import TRAINING_FPS, Resampler

#: File endings treated as videos.
VIDEO_SUFFIXES = (".mp4", ".avi", ".mov", ".mkv", ".webm")
#: Frames are downscaled to at most this width for the extractors: the training videos' width (the simulated
#: demonstrator renders 160 x 120); grid and cnn compute their flow at 160, hand at 96, the encoder at 64.
VIDEO_WIDTH = 160
#: Videos longer than this are refused unless the caller allows more (10 minutes: 20 x the longest training
#: demonstration, and still a small-frame array of about 1 GB).
DEFAULT_MAX_SECONDS = 600.0
#: A video is cut off when it decodes fewer frames than its container declares, by more than this share (and
#: at least CUT_MIN_FRAMES): declared counts are exact for mp4/mov, estimated from the duration otherwise.
CUT_SHARE = 0.02
CUT_MIN_FRAMES = 2
#: FFmpeg log lines quoted in an error message (the first ones; a damaged file repeats the same complaint).
LOG_LINES = 4


class VideoError(ValueError):
    """A video that cannot be read as a demonstration: unreadable, empty, too long or cut off."""


@dataclass
class VideoInfo:
    """What a read video was: the source's rate and length, and what was decoded of it."""

    path: str
    #: Source frame size as displayed (after the rotation), before downscaling.
    width: int
    height: int
    #: Display rotation applied, degrees counter-clockwise (0, 90, 180, 270).
    rotation: int
    #: The container's average frame rate (None: not given) and duration in seconds (None: not given).
    source_fps: float | None
    duration_s: float | None
    #: Frames the container declares (None: it does not say) and frames decoded.
    declared_frames: int | None
    decoded_frames: int = 0
    #: Frames handed on after resampling, at ``fps``.
    frames: int = 0
    fps: float = TRAINING_FPS
    #: Read although cut off (``allow_partial``); ``stops_at_s`` is where the decodable part ends.
    partial: bool = False
    stops_at_s: float | None = None
    decoder_log: list[str] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def _log_text(logs: list[tuple[int, str, str]]) -> list[str]:
    """FFmpeg's captured (level, source, message) lines as ``[source] message``, repeats dropped."""
    out: list[str] = []
    for _, source, message in logs:
        line = f"[{source}] {message.strip()}" if source else message.strip()
        if line and line not in out:
            out.append(line)
    return out


def _quote(lines: list[str]) -> str:
    return f" (FFmpeg: {'; '.join(lines[:LOG_LINES])})" if lines else ""


class _Captured:
    """Within the block, FFmpeg's log lines (warnings and worse) are collected in :attr:`lines`, not printed."""

    def __enter__(self) -> _Captured:
        #: Set to the decoder's error when a packet could not be decoded (the stream stops there).
        self.broken: str | None = None
        self._level = av.logging.get_level()
        av.logging.set_level(av.logging.WARNING)
        self._capture = av.logging.Capture(local=False)  # the decoder's own threads log too
        self._logs = self._capture.__enter__()
        return self

    def __exit__(self, *exc: object) -> None:
        self._capture.__exit__(*exc)
        av.logging.set_level(self._level)

    @property
    def lines(self) -> list[str]:
        return _log_text(list(self._logs))


def _scaled_size(width: int, height: int, max_width: int | None) -> tuple[int, int]:
    """(width, height) after downscaling to ``max_width`` (aspect kept, at least 2 rows), else unchanged."""
    if max_width is None or width <= max_width:
        return width, height
    return max_width, max(2, round(height * max_width / width))


def _rotation(frame: Any) -> int:
    """A decoded frame's display rotation (its display matrix side data), degrees counter-clockwise, rounded to
    a multiple of 90 in [0, 360)."""
    degrees = getattr(frame, "rotation", 0)
    return int(round(float(degrees or 0) / 90.0)) % 4 * 90


class VideoReader:
    """One video opened for reading; :meth:`frames` streams it (see the module docstring).

    Args:
        path: the video file.
        max_width: frames wider than this (as displayed) are downscaled to it; ``None``: full size.
        fps: output rate (``None``: the source's frames as decoded, no resampling).
        max_seconds: refuse a longer video before decoding (``None``: no limit).
        allow_partial: read a cut-off video up to where it stops instead of refusing it.

    Raises:
        FileNotFoundError: if ``path`` does not exist. VideoError: if FFmpeg cannot open it, it has no video
            stream, or its header says it is longer than ``max_seconds``.
    """

    def __init__(
        self,
        path: str | Path,
        max_width: int | None = VIDEO_WIDTH,
        fps: float | None = TRAINING_FPS,
        max_seconds: float | None = DEFAULT_MAX_SECONDS,
        allow_partial: bool = False,
    ) -> None:
        self.path = Path(path)
        if not self.path.is_file():
            raise FileNotFoundError(f"video not found: {self.path}")
        self.max_width, self.fps = max_width, fps
        self.max_seconds, self.allow_partial = max_seconds, allow_partial
        with _Captured() as log:
            try:
                self._container = av.open(str(self.path))
            except (av.FFmpegError, UnicodeDecodeError) as exc:
                reason = "cut off or damaged: its index is missing" if "moov atom" in str(exc) else ""
                raise VideoError(
                    f"cannot open video {self.path}: {reason or 'not a video file, or an unsupported codec'}"
                    f"{_quote(log.lines or [str(exc)])}"
                ) from None
        if not self._container.streams.video:
            self._container.close()
            raise VideoError(f"{self.path} has no video stream")
        stream = self._container.streams.video[0]
        stream.thread_type = "AUTO"
        self._stream = stream
        rate = stream.average_rate or stream.guessed_rate
        duration = None
        if stream.duration is not None and stream.time_base is not None:
            duration = float(stream.duration * stream.time_base)
        elif self._container.duration is not None:
            duration = self._container.duration / av.time_base
        declared = stream.frames or (round(duration * float(rate)) if duration and rate else None)
        self.info = VideoInfo(
            path=str(self.path),
            width=stream.codec_context.width,
            height=stream.codec_context.height,
            rotation=0,
            source_fps=round(float(rate), 3) if rate else None,
            duration_s=round(duration, 3) if duration is not None else None,
            declared_frames=declared,
            fps=float(fps) if fps else (float(rate) if rate else TRAINING_FPS),
        )
        if max_seconds is not None and duration is not None and duration > max_seconds:
            self.close()
            raise VideoError(self._too_long(duration))

    def _too_long(self, seconds: float) -> str:
        return (
            f"{self.path} is {seconds:.0f} s long, over the limit of {self.max_seconds:.0f} s "
            f"({self.max_seconds / 60:g} min): cut it to the demonstration, or raise the limit (--max-minutes)"
        )

    def close(self) -> None:
        self._container.close()

    def __enter__(self) -> VideoReader:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _packets_decoded(self, log: _Captured) -> Iterator[Any]:
        """Every frame the decoder gives; a packet it cannot decode (damaged, or cut short) is skipped and
        noted in ``log.broken``, and the decoder is drained at the end (frames it still holds come out)."""
        for packet in self._container.demux(self._stream):
            try:
                yield from packet.decode()
            except av.FFmpegError as exc:
                log.broken = log.broken or str(exc)
        if log.broken is not None:  # demux's own flush packet may have been lost with the error
            try:
                yield from self._stream.decode(None)
            except av.FFmpegError:
                pass

    def _decoded(self, log: _Captured) -> Iterator[tuple[float, float | None, Any]]:
        """(seconds, duration, av frame) of every decodable frame, in presentation order."""
        base = self._stream.time_base
        for frame in self._packets_decoded(log):
            if self.info.decoded_frames == 0:
                self.info.rotation = _rotation(frame)
                if self.info.rotation % 180:
                    self.info.width, self.info.height = self.info.height, self.info.width
            if frame.pts is not None:
                seconds = float(frame.pts * base)
            else:  # no timestamp: one nominal frame after the last
                seconds = self.info.decoded_frames / (self.info.source_fps or TRAINING_FPS)
            if self.max_seconds is not None and seconds > self.max_seconds:
                raise VideoError(self._too_long(seconds))  # a header without a duration
            self.info.decoded_frames += 1
            self.info.stops_at_s = seconds
            yield seconds, (float(frame.duration * base) if frame.duration else None), frame

    def _small(self, frame: Any) -> np.ndarray:
        """One decoded frame as (h, w, 3) uint8 RGB, downscaled and rotated for display."""
        turned = self.info.rotation % 180 != 0
        shown = (frame.height, frame.width) if turned else (frame.width, frame.height)
        width, height = _scaled_size(*shown, self.max_width)
        if (width, height) == shown:
            rgb = frame.to_ndarray(format="rgb24")
        else:
            size = (height, width) if turned else (width, height)
            rgb = frame.reformat(width=size[0], height=size[1], format="rgb24", interpolation="AREA")
            rgb = rgb.to_ndarray()
        if self.info.rotation:
            rgb = np.ascontiguousarray(np.rot90(rgb, self.info.rotation // 90))
        return rgb

    def frames(self) -> Iterator[np.ndarray]:
        """The video's frames, one (h, w, 3) uint8 RGB array at a time (small, resampled, rotated).

        Raises:
            VideoError: no decodable frame, longer than the limit, or cut off (unless ``allow_partial``);
                raised when the stream ends, after the frames before it.
        """
        with _Captured() as log:
            if self.fps is None:
                self.info.frames = 0
                for _, _, frame in self._decoded(log):
                    self.info.frames += 1
                    yield self._small(frame)
            else:
                resampler = Resampler(self.fps, self._small)
                for small in resampler.run(self._decoded(log)):
                    self.info.frames = resampler.emitted + 1
                    yield small
                self.info.frames = resampler.emitted
            self._check_complete(log)

    def _check_complete(self, log: _Captured) -> None:
        info = self.info
        lines = log.lines or ([log.broken] if log.broken else [])
        info.decoder_log = lines[:LOG_LINES]
        if info.decoded_frames == 0:
            raise VideoError(f"video {self.path} has no decodable frame (empty or corrupt){_quote(lines)}")
        declared = info.declared_frames
        missing = declared - info.decoded_frames if declared is not None else 0
        if missing > max(CUT_MIN_FRAMES, CUT_SHARE * declared) or log.broken is not None:
            if not self.allow_partial:
                of = f" of {info.duration_s:.1f} s" if info.duration_s is not None else ""
                raise VideoError(
                    f"{self.path} is cut off: {info.decoded_frames} of the {declared} frames its container "
                    f"declares decode; it stops at {info.stops_at_s:.2f} s{of} (an interrupted copy or "
                    f"upload?). Give --allow-partial to read what there is{_quote(lines)}"
                )
            info.partial = True


def load_video(
    path: str | Path,
    max_width: int | None = VIDEO_WIDTH,
    fps: float | None = TRAINING_FPS,
    max_seconds: float | None = DEFAULT_MAX_SECONDS,
    allow_partial: bool = False,
) -> tuple[np.ndarray, VideoInfo]:
    """All frames of a video as one (T, h, w, 3) uint8 RGB array, streamed (see :class:`VideoReader` for the
    arguments and errors), and what the video was.

    The array is allocated for the length the header announces and grown if needed, so the peak memory is
    about the small frames' size: a 5-minute video at 160 x 90 is 390 MB.
    """
    with VideoReader(path, max_width, fps, max_seconds, allow_partial) as reader:
        expected = None
        if reader.info.duration_s is not None:
            expected = round(reader.info.duration_s * reader.info.fps) + 2
        out: np.ndarray | None = None
        n = 0
        for frame in reader.frames():
            if out is None:
                out = np.empty((max(1, expected or 256), *frame.shape), np.uint8)
            elif n == len(out):
                grown = np.empty((2 * len(out), *frame.shape), np.uint8)
                grown[:n] = out
                out = grown
            out[n] = frame
            n += 1
        assert out is not None  # frames() raises on a video without a frame
        return out[:n], reader.info


def read_video(path: str | Path, max_width: int | None = None, fps: float | None = None) -> np.ndarray:
    """All frames of a video as a (T, H, W, 3) uint8 RGB array: every decoded frame, or resampled to ``fps``
    (the features use :func:`load_video`, which resamples to :data:`TRAINING_FPS`).

    Args:
        path: the video file (anything FFmpeg decodes, e.g. mp4/H.264).
        max_width: if given, frames wider than this are downscaled (area interpolation, aspect kept).

    Raises:
        FileNotFoundError: if ``path`` does not exist.
        ValueError: if it cannot be decoded, holds no frame or is cut off (see :class:`VideoReader`).
    """
    return load_video(path, max_width, fps)[0]


def probe_video(path: str | Path, max_seconds: float | None = DEFAULT_MAX_SECONDS) -> VideoInfo:
    """What a video's header says, and that its first frame decodes: fails early, before any work, on a
    missing, unreadable, empty or too long file (see :class:`VideoReader`; a cut-off file is found only by
    reading it through)."""
    with VideoReader(path, VIDEO_WIDTH, None, max_seconds) as reader:
        frames = reader.frames()
        try:
            next(frames)  # no frame at all: frames() raises its "no decodable frame" error
        finally:
            frames.close()
        return reader.info
