"""Prediction files in the MS-TCN format, readable by the reference evaluator."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

from robosubtask_io import write_text

HEADER = "### Frame level recognition: ###"


def write_prediction(path: str | Path, labels: Sequence[str]) -> Path:
    """Write ``HEADER`` and the space-separated frame labels to ``path`` (atomically)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    return write_text(path, HEADER + "\n" + " ".join(labels) + "\n")


def read_prediction(path: str | Path) -> list[str]:
    """Frame labels of a prediction file.

    Raises:
        FileNotFoundError: if missing. ValueError: if the header is wrong.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"prediction file not found: {path}")
    lines = path.read_text().split("\n")
    if not lines or lines[0].strip() != HEADER or len(lines) < 2:
        raise ValueError(f"{path}: not an MS-TCN prediction file (first line must be {HEADER!r})")
    return lines[1].split()
