"""Feature extraction over a whole dataset folder (MS-TCN layout), resumable and atomic.

For every ``videos/<id>.mp4`` with its ``groundTruth/<id>.txt`` this writes ``features_rgb/<id>.npy`` and
``features_flow/<id>.npy`` (each (D, T'), the authors' two-stream layout) and ``features/<id>.npy`` (the two
stacked, (2D, T'), the MS-TCN layout). With a temporal stride K > 1 the features are averaged over windows
of K frames and the labels reduced by a majority vote per window; the result then goes to a separate,
self-contained dataset folder (default ``<data>/stride<K>``) with its own ``groundTruth/``, ``mapping.txt``
and ``splits/``, so the segmenter reads features and labels of equal length from either folder.
"""

from __future__ import annotations

import os
import shutil
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from segmenter.data import read_ground_truth
from segmenter.extract.default import GridExtractor
from segmenter.extract.video import read_video

EXTRACTORS = ("grid", "i3d")


def get_extractor(name: str, **options):
    """Build the extractor ``name`` (``grid`` = the offline default, ``i3d``) with its keyword options.

    Raises:
        ValueError: for an unknown name.
    """
    if name == "grid":
        return GridExtractor(**options)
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


def _save_npy(path: Path, array: np.ndarray) -> None:
    tmp = path.with_name(f".{path.name}.partial")
    with open(tmp, "wb") as fh:
        np.save(fh, np.ascontiguousarray(array, dtype=np.float32))
    os.replace(tmp, path)


def _save_text(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.partial")
    tmp.write_text(text)
    os.replace(tmp, path)


@dataclass
class FeatureReport:
    """What a run did: videos written and skipped, seconds per video, output folder."""

    out: Path
    written: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    seconds: dict[str, float] = field(default_factory=dict)


def extract_video(extractor, video: Path, labels: list[str] | None, stride: int):
    """Features (rgb, flow) of one video pooled by ``stride``, and its labels at the feature rate.

    Raises:
        ValueError: if the video is unreadable or empty, or its frame count differs from the label count.
    """
    frames = read_video(video)
    if labels is not None and len(labels) != len(frames):
        raise ValueError(f"{video}: {len(frames)} frames but its ground truth has {len(labels)} labels")
    rgb, flow = extractor(frames)
    pooled = pool_windows(rgb, stride), pool_windows(flow, stride)
    return pooled, (window_labels(labels, stride) if labels is not None else None)


def extract_dataset(
    data: str | Path,
    extractor: str = "grid",
    stride: int = 1,
    out: str | Path | None = None,
    overwrite: bool = False,
    progress: bool = True,
    **options,
) -> FeatureReport:
    """Extract features for every video of the dataset folder ``data`` (see the module docstring).

    Raises:
        FileNotFoundError: if ``data`` has no ``videos/`` folder or a video lacks its ground truth.
        ValueError: for a bad stride, an empty/unreadable video or a label count that does not match.
    """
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
    if out != data:
        for name in ("mapping.txt",):
            if (data / name).is_file():
                shutil.copyfile(data / name, out / name)
        if (data / "splits").is_dir():
            shutil.copytree(data / "splits", out / "splits", dirs_exist_ok=True)
    model = get_extractor(extractor, **options)
    report = FeatureReport(out=out)
    iterator = videos
    if progress:
        from tqdm import tqdm

        iterator = tqdm(videos, desc=f"features ({extractor}, stride {stride})", unit="video")
    for video in iterator:
        stem = video.stem
        targets = [dirs[n] / f"{stem}.npy" for n in ("features_rgb", "features_flow", "features")]
        if out != data:
            targets.append(dirs["groundTruth"] / f"{stem}.txt")
        if not overwrite and all(t.is_file() for t in targets):
            report.skipped.append(stem)
            continue
        labels = read_ground_truth(data / "groundTruth" / f"{stem}.txt")
        start = time.perf_counter()
        (rgb, flow), strided = extract_video(model, video, labels, stride)
        report.seconds[stem] = time.perf_counter() - start
        _save_npy(targets[0], rgb)
        _save_npy(targets[1], flow)
        _save_npy(targets[2], np.concatenate([rgb, flow], axis=0))
        if out != data:
            _save_text(targets[3], "\n".join(strided) + "\n")
        report.written.append(stem)
    return report
