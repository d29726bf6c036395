"""Action-segmentation metrics with the semantics of the MS-TCN reference evaluation (``eval.py``).

* Segments are maximal runs of one label; their ends are exclusive frame indices. Runs whose label is a
  background class are dropped (default background: ``"background"``).
* Edit score: Levenshtein distance between the predicted and true segment-label sequences, normalised by
  the longer of the two and reported as ``(1 - d / max) * 100``; the overall figure is the mean over videos.
* F1@k: each predicted segment (in temporal order) is matched to the same-label true segment of highest
  IoU; it is a true positive if that IoU is at least ``k`` and the true segment is not yet matched, else a
  false positive. Unmatched true segments are false negatives. Counts are summed over videos before
  precision, recall and F1 are computed.
* Accuracy: correct frames over all frames, pooled over videos (background frames count).

Two edge cases where the reference fails with an exception or a NaN are defined here: two empty segment
sequences have an edit score of 100, and predicted segments against no true segment are all false positives.
"""

from __future__ import annotations

from collections.abc import Hashable, Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np

#: F1 overlap thresholds reported by MS-TCN.
OVERLAPS: tuple[float, ...] = (0.10, 0.25, 0.50)
#: Default background classes (MS-TCN's eval.py).
DEFAULT_BACKGROUND: tuple[str, ...] = ("background",)


@dataclass(frozen=True)
class Segments:
    """Run-length view of a frame-wise label sequence (background runs removed)."""

    labels: list[Hashable]
    starts: list[int]
    ends: list[int]  # exclusive


def get_segments(
    frame_labels: Sequence[Hashable], background: Iterable[Hashable] = DEFAULT_BACKGROUND
) -> Segments:
    """Split ``frame_labels`` into runs and drop those whose label is in ``background``."""
    bg = set(background)
    labels: list[Hashable] = []
    starts: list[int] = []
    ends: list[int] = []
    n = len(frame_labels)
    i = 0
    while i < n:
        j = i + 1
        while j < n and frame_labels[j] == frame_labels[i]:
            j += 1
        if frame_labels[i] not in bg:
            labels.append(frame_labels[i])
            starts.append(i)
            ends.append(j)
        i = j
    return Segments(labels, starts, ends)


def levenshtein(pred: Sequence[Hashable], true: Sequence[Hashable]) -> int:
    """Plain Levenshtein distance between two label sequences (unit costs)."""
    m, n = len(pred), len(true)
    prev = list(range(n + 1))
    for i in range(1, m + 1):
        cur = [i] + [0] * n
        for j in range(1, n + 1):
            if pred[i - 1] == true[j - 1]:
                cur[j] = prev[j - 1]
            else:
                cur[j] = 1 + min(prev[j], cur[j - 1], prev[j - 1])
        prev = cur
    return prev[n]


def edit_score(
    pred_frames: Sequence[Hashable],
    true_frames: Sequence[Hashable],
    background: Iterable[Hashable] = DEFAULT_BACKGROUND,
) -> float:
    """Segmental edit score in percent for one video (100 = same segment order)."""
    bg = tuple(background)
    p = get_segments(pred_frames, bg).labels
    y = get_segments(true_frames, bg).labels
    longest = max(len(p), len(y))
    if longest == 0:
        return 100.0
    return (1.0 - levenshtein(p, y) / longest) * 100.0


@dataclass
class F1Counts:
    """True/false positive and false negative segment counts, overall and per class."""

    tp: float = 0.0
    fp: float = 0.0
    fn: float = 0.0
    per_class: dict[Hashable, list[float]] = field(default_factory=dict)  # label -> [tp, fp, fn]

    def add(self, other: F1Counts) -> None:
        """Accumulate ``other`` into ``self`` (pooling over videos)."""
        self.tp += other.tp
        self.fp += other.fp
        self.fn += other.fn
        for label, counts in other.per_class.items():
            mine = self.per_class.setdefault(label, [0.0, 0.0, 0.0])
            for k in range(3):
                mine[k] += counts[k]

    def f1(self) -> float:
        """F1 in percent from the pooled counts (0 where undefined, as ``np.nan_to_num`` in the reference)."""
        return _f1(self.tp, self.fp, self.fn)

    def class_f1(self, label: Hashable) -> float:
        """F1 in percent of one class."""
        tp, fp, fn = self.per_class.get(label, [0.0, 0.0, 0.0])
        return _f1(tp, fp, fn)


def _f1(tp: float, fp: float, fn: float) -> float:
    precision = tp / (tp + fp) if tp + fp > 0 else 0.0
    recall = tp / (tp + fn) if tp + fn > 0 else 0.0
    if precision + recall == 0:
        return 0.0
    return 2.0 * precision * recall / (precision + recall) * 100.0


def f_score(
    pred_frames: Sequence[Hashable],
    true_frames: Sequence[Hashable],
    overlap: float,
    background: Iterable[Hashable] = DEFAULT_BACKGROUND,
) -> F1Counts:
    """Segment tp/fp/fn counts of one video at IoU threshold ``overlap`` (a fraction, e.g. 0.5)."""
    if not 0.0 <= overlap <= 1.0:
        raise ValueError(f"overlap must be a fraction in [0, 1], got {overlap}")
    bg = tuple(background)
    p = get_segments(pred_frames, bg)
    y = get_segments(true_frames, bg)
    y_start = np.asarray(y.starts, dtype=float)
    y_end = np.asarray(y.ends, dtype=float)
    hits = np.zeros(len(y.labels), dtype=bool)
    counts = F1Counts()
    for label in set(p.labels) | set(y.labels):
        counts.per_class[label] = [0.0, 0.0, 0.0]
    for label, start, end in zip(p.labels, p.starts, p.ends, strict=True):
        matched = False
        if len(y.labels):
            inter = np.minimum(end, y_end) - np.maximum(start, y_start)
            union = np.maximum(end, y_end) - np.minimum(start, y_start)
            same = np.array([lab == label for lab in y.labels], dtype=float)
            iou = inter / union * same
            best = int(iou.argmax())
            if iou[best] >= overlap and not hits[best]:
                hits[best] = True
                matched = True
        if matched:
            counts.tp += 1
            counts.per_class[label][0] += 1
        else:
            counts.fp += 1
            counts.per_class[label][1] += 1
    for label, hit in zip(y.labels, hits, strict=True):
        if not hit:
            counts.fn += 1
            counts.per_class[label][2] += 1
    return counts


def frame_correct(pred_frames: Sequence[Hashable], true_frames: Sequence[Hashable]) -> tuple[int, int]:
    """Return (correct frames, total frames) of one video.

    Raises:
        ValueError: if the two sequences differ in length.
    """
    if len(pred_frames) != len(true_frames):
        raise ValueError(f"prediction has {len(pred_frames)} frames but ground truth has {len(true_frames)}")
    correct = sum(1 for a, b in zip(pred_frames, true_frames, strict=True) if a == b)
    return correct, len(true_frames)


@dataclass
class SegmentationScores:
    """Pooled metrics over a set of videos; call :meth:`add` per video, then :meth:`summary`."""

    overlaps: tuple[float, ...] = OVERLAPS
    background: tuple[Hashable, ...] = DEFAULT_BACKGROUND
    correct: int = 0
    total: int = 0
    edit_sum: float = 0.0
    videos: int = 0
    counts: dict[float, F1Counts] = field(default_factory=dict)
    class_correct: dict[Hashable, int] = field(default_factory=dict)
    class_total: dict[Hashable, int] = field(default_factory=dict)

    def add(self, pred_frames: Sequence[Hashable], true_frames: Sequence[Hashable]) -> None:
        """Score one video and pool it with the others."""
        c, t = frame_correct(pred_frames, true_frames)
        self.correct += c
        self.total += t
        for a, b in zip(pred_frames, true_frames, strict=True):
            self.class_total[b] = self.class_total.get(b, 0) + 1
            if a == b:
                self.class_correct[b] = self.class_correct.get(b, 0) + 1
        self.edit_sum += edit_score(pred_frames, true_frames, self.background)
        self.videos += 1
        for k in self.overlaps:
            self.counts.setdefault(k, F1Counts()).add(f_score(pred_frames, true_frames, k, self.background))

    def summary(self) -> dict[str, float]:
        """Overall figures in percent under the keys ``F1@10``, ``F1@25``, ``F1@50``, ``Edit``, ``Acc``.

        Raises:
            ValueError: if no video was added.
        """
        if self.videos == 0:
            raise ValueError("no video was scored")
        out = {f"F1@{round(k * 100)}": self.counts[k].f1() for k in self.overlaps}
        out["Edit"] = self.edit_sum / self.videos
        out["Acc"] = 100.0 * self.correct / self.total if self.total else 0.0
        return out

    def per_class(self) -> dict[Hashable, dict[str, float]]:
        """Per-class F1@k (segments of that class) and frame recall ``Acc`` in percent."""
        labels = set(self.class_total)
        for c in self.counts.values():
            labels |= set(c.per_class)
        table: dict[Hashable, dict[str, float]] = {}
        for label in sorted(labels, key=str):
            row = {f"F1@{round(k * 100)}": self.counts[k].class_f1(label) for k in self.overlaps}
            tot = self.class_total.get(label, 0)
            row["Acc"] = 100.0 * self.class_correct.get(label, 0) / tot if tot else 0.0
            table[label] = row
        return table


def evaluate(
    predictions: Iterable[Sequence[Hashable]],
    ground_truths: Iterable[Sequence[Hashable]],
    background: Iterable[Hashable] = DEFAULT_BACKGROUND,
) -> dict[str, float]:
    """Overall F1@{10,25,50}, Edit and Acc (percent) of paired per-video frame label sequences."""
    scores = SegmentationScores(background=tuple(background))
    for p, y in zip(predictions, ground_truths, strict=True):
        scores.add(p, y)
    return scores.summary()
