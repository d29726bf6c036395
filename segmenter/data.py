"""Reading action-segmentation datasets in the MS-TCN layout.

A dataset folder holds ``mapping.txt`` (``index name`` per line), ``groundTruth/<video>.txt`` (one label
name per frame), ``splits/<split>.split<k>.bundle`` (one ``<video>.txt`` per line) and the features, either
``features/<video>.npy`` of shape (2048, T) or the two-stream layout ``features_rgb/<video>.npy`` and
``features_flow/<video>.npy`` of shape (1024, T) each, which are stacked as [rgb; flow].
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np


@dataclass
class Video:
    """One video: features (D, T) float32 and integer frame labels (T,)."""

    name: str
    features: np.ndarray
    labels: np.ndarray


def read_mapping(path: str | Path) -> list[str]:
    """Class names in index order from a ``mapping.txt`` (``index name`` lines).

    Raises:
        FileNotFoundError: if the file is missing.
        ValueError: if a line is malformed, indices are not 0..C-1, or names repeat.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"mapping file not found: {path}")
    entries: dict[int, str] = {}
    for n, line in enumerate(path.read_text().splitlines(), start=1):
        if not line.strip():
            continue
        parts = line.split()
        if len(parts) != 2 or not parts[0].lstrip("-").isdigit():
            raise ValueError(f"{path}:{n}: expected 'index name', got {line!r}")
        entries[int(parts[0])] = parts[1]
    if sorted(entries) != list(range(len(entries))) or not entries:
        raise ValueError(f"{path}: class indices must be 0..C-1, got {sorted(entries)}")
    names = [entries[i] for i in range(len(entries))]
    if len(set(names)) != len(names):
        raise ValueError(f"{path}: duplicate class names")
    return names


def read_bundle(path: str | Path) -> list[str]:
    """Video file names (``<video>.txt``) listed in a split bundle.

    Raises:
        FileNotFoundError: if the bundle is missing.
        ValueError: if it lists no video.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"split bundle not found: {path}")
    names = [line.strip() for line in path.read_text().splitlines() if line.strip()]
    if not names:
        raise ValueError(f"split bundle {path} is empty")
    return names


def read_ground_truth(path: str | Path) -> list[str]:
    """Frame label names of one video.

    Raises:
        FileNotFoundError: if the file is missing.
        ValueError: if it is empty.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"ground-truth file not found: {path}")
    labels = [line.strip() for line in path.read_text().splitlines() if line.strip()]
    if not labels:
        raise ValueError(f"ground-truth file {path} is empty")
    return labels


def video_stem(name: str) -> str:
    """``rgb-01-1.txt`` -> ``rgb-01-1`` (the reference evaluator's naming of prediction files)."""
    return name.split("/")[-1].split(".")[0]


def feature_layout(root: str | Path) -> str:
    """``"single"`` for ``features/``, ``"two_stream"`` for ``features_rgb/`` + ``features_flow/``.

    Raises:
        FileNotFoundError: if neither layout is present.
    """
    root = Path(root)
    if (root / "features").is_dir():
        return "single"
    if (root / "features_rgb").is_dir() and (root / "features_flow").is_dir():
        return "two_stream"
    raise FileNotFoundError(f"{root}: no features/ folder and no features_rgb/ + features_flow/ pair")


def load_feature_file(path: str | Path) -> np.ndarray:
    """Load one (D, T) feature array as float32, checking shape and finiteness.

    Raises:
        FileNotFoundError: if the file is missing.
        ValueError: if the array is not 2-D, is empty, or holds NaN/inf.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"feature file not found: {path}")
    try:
        arr = np.load(path, allow_pickle=False)
    except (ValueError, EOFError, OSError) as exc:  # numpy's messages do not name the file
        if path.stat().st_size == 0:
            what = "is empty"
        elif "pickle" in str(exc):  # numpy would advise allow_pickle, i.e. running the file's code
            what = "is not a .npy array"
        else:
            what = f"is cut off or not a .npy array ({exc})"
        raise ValueError(f"feature file {path} {what}; re-run `robosubtask features` for it") from None
    if not isinstance(arr, np.ndarray):
        raise ValueError(f"feature file {path} is not one .npy array (an .npz archive?)")
    if arr.ndim != 2 or arr.shape[1] == 0:
        raise ValueError(f"{path}: features must have shape (D, T) with T > 0, got {arr.shape}")
    arr = arr.astype(np.float32, copy=False)
    if not np.isfinite(arr).all():
        raise ValueError(f"{path}: features contain NaN or infinite values")
    return arr


def load_feature_pair(rgb_path: str | Path, flow_path: str | Path) -> np.ndarray:
    """Stack an RGB and a flow feature file into one (D_rgb + D_flow, T) array.

    Raises:
        ValueError: if the two streams differ in length.
    """
    rgb = load_feature_file(rgb_path)
    flow = load_feature_file(flow_path)
    if rgb.shape[1] != flow.shape[1]:
        raise ValueError(f"{rgb_path} has {rgb.shape[1]} frames but {flow_path} has {flow.shape[1]}")
    return np.concatenate([rgb, flow], axis=0)


def load_video_features(root: str | Path, stem: str) -> np.ndarray:
    """Features of video ``stem`` in whichever layout ``root`` uses."""
    root = Path(root)
    if feature_layout(root) == "single":
        return load_feature_file(root / "features" / f"{stem}.npy")
    return load_feature_pair(root / "features_rgb" / f"{stem}.npy", root / "features_flow" / f"{stem}.npy")


def split_path(root: str | Path, split: str, split_id: int = 1) -> Path:
    """``root/splits/<split>.split<k>.bundle``."""
    return Path(root) / "splits" / f"{split}.split{split_id}.bundle"


def has_split(root: str | Path, split: str, split_id: int = 1) -> bool:
    """Whether the bundle of ``split`` exists and lists a video (a tiny dataset may have an empty one)."""
    path = split_path(root, split, split_id)
    return path.is_file() and bool(path.read_text().strip())


def load_split(root: str | Path, split: str, classes: list[str], split_id: int = 1) -> list[Video]:
    """Load every video of a split with its labels mapped to indices of ``classes``.

    Raises:
        FileNotFoundError: for a missing bundle, ground-truth or feature file.
        ValueError: for an empty split, unknown labels, NaN features, or features whose length does not
            match the labels (each message names the file).
    """
    root = Path(root)
    index = {name: i for i, name in enumerate(classes)}
    videos = []
    for entry in read_bundle(split_path(root, split, split_id)):
        stem = video_stem(entry)
        gt_path = root / "groundTruth" / f"{stem}.txt"
        names = read_ground_truth(gt_path)
        unknown = sorted(set(names) - set(index))
        if unknown:
            raise ValueError(f"{gt_path}: labels {unknown} are not in mapping.txt")
        feats = load_video_features(root, stem)
        if feats.shape[1] != len(names):
            raise ValueError(
                f"video {stem}: features have {feats.shape[1]} frames but {gt_path} has {len(names)} labels"
            )
        videos.append(Video(stem, feats, np.array([index[x] for x in names], dtype=np.int64)))
    return videos


def feature_stats(videos: list[Video], eps: float = 1e-6) -> tuple[np.ndarray, np.ndarray]:
    """Per-channel mean and standard deviation over all frames of ``videos`` (float32, std >= eps)."""
    if not videos:
        raise ValueError("feature_stats needs at least one video")
    dim = videos[0].features.shape[0]
    total = np.zeros(dim, dtype=np.float64)
    sq = np.zeros(dim, dtype=np.float64)
    count = 0
    for v in videos:
        total += v.features.sum(axis=1, dtype=np.float64)
        sq += np.square(v.features, dtype=np.float64).sum(axis=1)
        count += v.features.shape[1]
    mean = total / count
    std = np.sqrt(np.maximum(sq / count - mean**2, 0.0))
    return mean.astype(np.float32), np.maximum(std, eps).astype(np.float32)


def class_weights(videos: list[Video], num_classes: int) -> np.ndarray:
    """Inverse-frequency class weights ``N / (C * n_c)`` over the frames of ``videos`` (0 if absent)."""
    counts = np.zeros(num_classes, dtype=np.float64)
    for v in videos:
        counts += np.bincount(v.labels, minlength=num_classes)[:num_classes]
    present = counts > 0
    weights = np.zeros(num_classes, dtype=np.float64)
    weights[present] = counts.sum() / (present.sum() * counts[present])
    return weights.astype(np.float32)
