"""Detection recall and precision of a detector's boxes against the oracle's labels (auto-labelled frames).

A ground-truth object is a role with at least ``min_pixels`` labelled pixels in the frame; its box is the
bounding box of those pixels and its class the detector's class of the role. A detection matches the unmatched
ground-truth box of its class with the highest intersection over union, if that is at least ``iou``
(greedy, largest detections first).
"""

from __future__ import annotations

from collections import Counter
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

__all__ = ["DetectionCounts", "box_iou", "ground_truth_boxes", "match_frame"]

#: Matching threshold and the smallest visible ground-truth object (pixels), dirt spots being small.
IOU_MATCH = 0.5
GT_MIN_PIXELS = 12
GT_MIN_PIXELS_DIRT = 5


def box_iou(a: tuple[int, int, int, int], b: tuple[int, int, int, int]) -> float:
    """Intersection over union of two inclusive pixel boxes (u0, v0, u1, v1)."""
    iw = min(a[2], b[2]) - max(a[0], b[0]) + 1
    ih = min(a[3], b[3]) - max(a[1], b[1]) + 1
    if iw <= 0 or ih <= 0:
        return 0.0
    inter = iw * ih
    area = (a[2] - a[0] + 1) * (a[3] - a[1] + 1) + (b[2] - b[0] + 1) * (b[3] - b[1] + 1) - inter
    return inter / area


def ground_truth_boxes(
    labels: NDArray[np.int32], roles: tuple[str, ...], class_of
) -> list[tuple[str, tuple[int, int, int, int]]]:
    """(class, box) of every role visible in an oracle label image."""
    out = []
    for i, role in enumerate(roles):
        vs, us = np.nonzero(labels == i)
        cls = class_of(role)
        if us.size >= (GT_MIN_PIXELS_DIRT if cls == "dirt" else GT_MIN_PIXELS):
            out.append((cls, (int(us.min()), int(vs.min()), int(us.max()), int(vs.max()))))
    return out


@dataclass
class DetectionCounts:
    """True positives, false positives and false negatives per class."""

    tp: Counter = field(default_factory=Counter)
    fp: Counter = field(default_factory=Counter)
    fn: Counter = field(default_factory=Counter)

    def add(self, other: DetectionCounts) -> None:
        for mine, theirs in ((self.tp, other.tp), (self.fp, other.fp), (self.fn, other.fn)):
            mine.update(theirs)

    def table(self) -> dict[str, dict[str, float]]:
        """Per class (and ``all``): recall, precision and the counts."""
        out = {}
        classes = sorted(set(self.tp) | set(self.fp) | set(self.fn))
        for cls in [*classes, "all"]:
            tp = sum(self.tp.values()) if cls == "all" else self.tp[cls]
            fp = sum(self.fp.values()) if cls == "all" else self.fp[cls]
            fn = sum(self.fn.values()) if cls == "all" else self.fn[cls]
            out[cls] = {
                "ground_truth": tp + fn,
                "detections": tp + fp,
                "recall": tp / (tp + fn) if tp + fn else float("nan"),
                "precision": tp / (tp + fp) if tp + fp else float("nan"),
            }
        return out


def match_frame(
    detections: list[tuple[str, tuple[int, int, int, int]]],
    truths: list[tuple[str, tuple[int, int, int, int]]],
    iou: float = IOU_MATCH,
) -> DetectionCounts:
    """Greedy matching of one frame's (class, box) detections to its ground truth."""
    counts = DetectionCounts()
    free = list(range(len(truths)))
    for cls, box in detections:
        scores = [(box_iou(box, truths[j][1]), j) for j in free if truths[j][0] == cls]
        best = max(scores, default=(0.0, -1))
        if best[0] >= iou:
            counts.tp[cls] += 1
            free.remove(best[1])
        else:
            counts.fp[cls] += 1
    for j in free:
        counts.fn[truths[j][0]] += 1
    return counts
