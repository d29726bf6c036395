"""Feature extraction over a whole dataset folder (MS-TCN layout), resumable and atomic.

For every ``videos/<id>.mp4`` with its ``groundTruth/<id>.txt`` this writes ``features_rgb/<id>.npy`` and
``features_flow/<id>.npy`` (each (D, T'), the authors' two-stream layout) and ``features/<id>.npy`` (the two
stacked, (2D, T'), the MS-TCN layout). With a temporal stride K > 1 the features are averaged over windows
of K frames and the labels reduced by a majority vote per window; the result then goes to a separate,
self-contained dataset folder (default ``<data>/stride<K>``) with its own ``groundTruth/``, ``mapping.txt``
and ``splits/``, so the segmenter reads features and labels of equal length from either folder. Every file is
written under a unique temporary name and renamed; one run at a time writes a folder (``DIR/.lock``, as for
``generate``), and it removes the temporary files a killed run left (:mod:`robosubtask_io.output_folder`). The
videos are processed by ``map_jobs`` (the CLI passes its local process pool or Ray), else one by one here.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from robosubtask_io import folder_lock, remove_partials, save_npy, write_bytes, write_text
from segmenter.data import read_ground_truth
from segmenter.extract.default import GridExtractor
from segmenter.extract.video import DEFAULT_MAX_SECONDS, VIDEO_WIDTH, VideoInfo, VideoReader, load_video

EXTRACTORS = ("grid", "cnn", "i3d", "hand", "grid+hand")
#: What ``features`` and ``make-checkpoint`` use unless told otherwise: measured best on the validation splits
#: (docs/segmenter.md, "Hand features"; ``grid`` was the default before).
DEFAULT_EXTRACTOR = "hand"
#: Written beside the features: which extractor (and stride) made them; training copies it into the checkpoint.
FEATURES_INFO = "features.json"


def get_extractor(name: str, **options):
    """Build the extractor ``name`` (``grid``, ``cnn`` = the shipped frame encoder + grid flow, ``i3d``, ``hand`` =
    hand- and scene-change features, ``grid+hand`` = both concatenated per stream).

    Raises:
        ValueError: for an unknown name.
    """
    if name == "grid":
        return GridExtractor(**options)
    if name == "cnn":
        from segmenter.extract.cnn import CnnExtractor  # torch only when asked for

        return CnnExtractor(**options)
    if name in ("hand", "grid+hand"):
        from segmenter.extract.hand import GridHandExtractor, HandExtractor

        return HandExtractor(**options) if name == "hand" else GridHandExtractor(**options)
    if name == "i3d":
        from segmenter.extract.i3d import I3DExtractor

        return I3DExtractor(**options)
    raise ValueError(f"unknown feature extractor {name!r}; known: {', '.join(EXTRACTORS)}")


def pool_windows(features: np.ndarray, stride: int) -> np.ndarray:
    """Average (D, T) features over consecutive windows of ``stride`` frames -> (D, ceil(T / stride))."""
    if stride < 1:
        raise ValueError(f"stride must be >= 1, got {stride}")
    if stride == 1:
        return features
    d, t = features.shape
    n = -(-t // stride)
    out = np.empty((d, n), dtype=np.float32)
    for i in range(n):
        out[:, i] = features[:, i * stride : (i + 1) * stride].mean(axis=1)
    return out


def window_labels(labels: list[str], stride: int) -> list[str]:
    """Majority label of each window of ``stride`` frames (ties go to the label seen first in the window)."""
    if stride < 1:
        raise ValueError(f"stride must be >= 1, got {stride}")
    out = []
    for i in range(0, len(labels), stride):
        window = labels[i : i + stride]
        counts: dict[str, int] = {}
        for name in window:
            counts[name] = counts.get(name, 0) + 1
        out.append(max(counts, key=lambda k: (counts[k], -window.index(k))))
    return out


@dataclass
class FeatureReport:
    """What a run did: videos written and skipped, seconds per video, output folder."""

    out: Path
    written: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    seconds: dict[str, float] = field(default_factory=dict)


def frame_width(extractor) -> int:
    """The width frames are downscaled to for ``extractor`` as they are decoded (its ``frame_width``, else the
    training videos' :data:`~segmenter.extract.video.VIDEO_WIDTH`)."""
    return int(getattr(extractor, "frame_width", VIDEO_WIDTH))


def extract_video(
    extractor,
    video: Path,
    labels: list[str] | None,
    stride: int,
    max_seconds: float | None = DEFAULT_MAX_SECONDS,
    allow_partial: bool = False,
    source: list[VideoInfo] | None = None,
):
    """Features (rgb, flow) of one video pooled by ``stride``, and its labels at the feature rate.

    The video is streamed, downscaled to the extractor's :func:`frame_width` and resampled to the training rate
    (:class:`~segmenter.extract.video.VideoReader`, which ``max_seconds`` and ``allow_partial`` go to); an
    extractor with a ``stream`` method (``hand``) takes the frames one by one as they are decoded, the others
    the small frames as one array. What the video was is appended to ``source`` when given.

    Raises:
        ValueError: if the video is unreadable, empty, too long or cut off, or its frame count differs from
            the label count.
    """
    width = frame_width(extractor)
    if hasattr(extractor, "stream"):  # it takes the frames one by one as they are decoded (hand)
        with VideoReader(video, width, max_seconds=max_seconds, allow_partial=allow_partial) as reader:
            rgb, flow = extractor.stream(reader.frames())
        info = reader.info
    else:
        frames, info = load_video(video, width, max_seconds=max_seconds, allow_partial=allow_partial)
        rgb, flow = extractor(frames)
        del frames
    if source is not None:
        source.append(info)
    if labels is not None and len(labels) != rgb.shape[1]:
        raise ValueError(f"{video}: {rgb.shape[1]} frames but its ground truth has {len(labels)} labels")
    pooled = pool_windows(rgb, stride), pool_windows(flow, stride)
    return pooled, (window_labels(labels, stride) if labels is not None else None)


#: Extractors built in this process, by name and options: a worker builds each once, not once per video.
_MODELS: dict[str, Any] = {}


def _model(name: str, options: dict[str, Any]):
    key = f"{name} {sorted(options.items())!r}"
    if key not in _MODELS:
        _MODELS[key] = get_extractor(name, **options)
    return _MODELS[key]


def video_features(
    video: str | Path,
    extractor: str = DEFAULT_EXTRACTOR,
    max_seconds: float | None = DEFAULT_MAX_SECONDS,
    allow_partial: bool = False,
) -> np.ndarray:
    """The (2D, T) features of one video file, RGB stacked over flow (the layout the models read).

    Raises:
        ValueError: for an unknown extractor or an unreadable, empty, too long or cut-off video (see
            :func:`~segmenter.extract.video.load_video`). FileNotFoundError: no such file.
    """
    return video_features_and_source(video, extractor, max_seconds, allow_partial)[0]


def video_features_and_source(
    video: str | Path,
    extractor: str = DEFAULT_EXTRACTOR,
    max_seconds: float | None = DEFAULT_MAX_SECONDS,
    allow_partial: bool = False,
) -> tuple[np.ndarray, VideoInfo]:
    """:func:`video_features` and what the video was (source rate, duration, rotation, partial)."""
    source: list[VideoInfo] = []
    (rgb, flow), _ = extract_video(
        _model(extractor, {}), Path(video), None, 1, max_seconds, allow_partial, source
    )
    return np.concatenate([rgb, flow], axis=0), source[0]


def _extract_job(job: tuple) -> tuple[str, float]:
    """Worker: extract and write one video's features (and strided labels); returns its stem and seconds."""
    name, options, video, ground_truth, targets, stride = job
    labels = read_ground_truth(ground_truth)
    start = time.perf_counter()
    (rgb, flow), strided = extract_video(_model(name, options), video, labels, stride)
    seconds = time.perf_counter() - start
    for target, array in zip(targets[:3], (rgb, flow, np.concatenate([rgb, flow], axis=0)), strict=True):
        save_npy(target, np.ascontiguousarray(array, dtype=np.float32))
    if len(targets) > 3:
        write_text(targets[3], "\n".join(strided) + "\n")
    return video.stem, seconds


def extract_dataset(
    data: str | Path,
    extractor: str = DEFAULT_EXTRACTOR,
    stride: int = 1,
    out: str | Path | None = None,
    overwrite: bool = False,
    progress: bool = True,
    workers: int = 1,
    map_jobs: Callable[..., Iterable[tuple[int, Any]]] | None = None,
    **options,
) -> FeatureReport:
    """Extract features for every video of the dataset folder ``data`` (see the module docstring).

    ``map_jobs(fn, jobs, workers=workers)`` yields ``(index, fn(jobs[index]))`` pairs in any order
    (``robosubtask_cli.parallel.run_jobs``); without it the videos are processed one by one here.

    Raises:
        FileNotFoundError: if ``data`` has no ``videos/`` folder or a video lacks its ground truth.
        ValueError: for a bad stride, an empty/unreadable video or a label count that does not match, or
            ``workers > 1`` without a ``map_jobs``.
        FolderInUseError: (a ValueError) if another run is writing the output folder.
    """
    if workers < 1 or (workers > 1 and map_jobs is None):
        raise ValueError(f"workers={workers}: need at least 1, and a map_jobs to run more than 1")
    data = Path(data)
    videos_dir = data / "videos"
    if not videos_dir.is_dir():
        raise FileNotFoundError(f"{data}: no videos/ folder (run `robosubtask generate` first)")
    if stride < 1:
        raise ValueError(f"stride must be >= 1, got {stride}")
    videos = sorted(p for p in videos_dir.glob("*.mp4") if not p.name.startswith("."))
    if not videos:
        raise ValueError(f"{videos_dir}: no .mp4 video")
    out = Path(out) if out is not None else (data if stride == 1 else data / f"stride{stride}")
    dirs = {name: out / name for name in ("features_rgb", "features_flow", "features")}
    if out != data:
        dirs["groundTruth"] = out / "groundTruth"
    for d in dirs.values():
        d.mkdir(parents=True, exist_ok=True)
    with folder_lock(out):  # one run at a time writes a folder (the same lock as `robosubtask generate`)
        folders = [out, *dirs.values(), out / "splits"]
        remove_partials(folders)  # left by a killed run: nobody else writes here while we hold the lock
        report = _extract(
            data, out, dirs, videos, extractor, stride, overwrite, progress, workers, map_jobs, options
        )
        remove_partials(folders)  # left by a worker that died and was rerun
    return report


def _extract(
    data: Path,
    out: Path,
    dirs: dict[str, Path],
    videos: list[Path],
    extractor: str,
    stride: int,
    overwrite: bool,
    progress: bool,
    workers: int,
    map_jobs: Callable[..., Iterable[tuple[int, Any]]] | None,
    options: dict[str, Any],
) -> FeatureReport:
    if out != data:
        if (data / "mapping.txt").is_file():
            write_bytes(out / "mapping.txt", (data / "mapping.txt").read_bytes())
        for split in sorted((data / "splits").glob("*")) if (data / "splits").is_dir() else []:
            if split.is_file() and not split.name.startswith("."):
                (out / "splits").mkdir(exist_ok=True)
                write_bytes(out / "splits" / split.name, split.read_bytes())
    _model(extractor, options)  # a bad name or option fails here, before any video
    if not overwrite and (out / FEATURES_INFO).is_file() and dataset_extractor(out) != extractor:
        # resuming would keep the other extractor's files as if they were these (same names, same sizes)
        raise ValueError(
            f"{out} holds {dataset_extractor(out)!r} features, not {extractor!r}: give another --out "
            "(or --overwrite)"
        )
    write_text(out / FEATURES_INFO, json.dumps({"extractor": extractor, "stride": stride}) + "\n")
    report = FeatureReport(out=out)
    jobs = []
    for video in videos:
        stem = video.stem
        targets = [dirs[n] / f"{stem}.npy" for n in ("features_rgb", "features_flow", "features")]
        if out != data:
            targets.append(dirs["groundTruth"] / f"{stem}.txt")
        if not overwrite and all(t.is_file() for t in targets):
            report.skipped.append(stem)
            continue
        ground_truth = (data / "groundTruth" / f"{stem}.txt").resolve()  # absolute: workers may run elsewhere
        outputs = [t.resolve() for t in targets]
        jobs.append((extractor, options, video.resolve(), ground_truth, outputs, stride))
    if map_jobs is None:
        results = enumerate(map(_extract_job, jobs))
    else:
        results = map_jobs(_extract_job, jobs, workers=workers)
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(jobs), desc=f"features ({extractor}, stride {stride})", unit="video")
    done: dict[int, str] = {}
    try:
        for i, (stem, seconds) in results:
            done[i] = stem
            report.seconds[stem] = seconds
            if bar is not None:
                bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    report.written = [done[i] for i in sorted(done)]
    return report


def dataset_extractor(data: str | Path) -> str:
    """The extractor named in ``data/features.json`` (``grid`` for folders written before that file existed)."""
    info = Path(data) / FEATURES_INFO
    if not info.is_file():
        return "grid"
    try:
        return str(json.loads(info.read_text())["extractor"])
    except (ValueError, KeyError, TypeError) as exc:
        raise ValueError(f"{info}: not a features description ({exc})") from exc
