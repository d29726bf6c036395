"""Checkpoints: model weights plus everything inference needs (label names, z-score statistics, model
config, transition mask, sample rate), written atomically and validated on load."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import torch

from robosubtask_io import atomic_path

FORMAT = "robosubtask-segmenter/1"
REQUIRED = (
    "format",
    "model_config",
    "state_dict",
    "classes",
    "mean",
    "std",
    "transition_mask",
    "sample_rate",
)


def save_checkpoint(path: str | Path, payload: dict[str, Any]) -> Path:
    """Write ``payload`` (with ``format`` set) to ``path`` through a temporary file and an atomic rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    payload = {**payload, "format": FORMAT}
    missing = [k for k in REQUIRED if k not in payload]
    if missing:
        raise ValueError(f"checkpoint payload lacks {missing}")
    with atomic_path(path) as tmp, open(tmp, "xb") as fh:
        torch.save(payload, fh)
    return path


def _unreadable_reason(exc: Exception, path: Path) -> str:
    """One line saying why ``torch.load`` could not read ``path`` as a checkpoint."""
    if path.stat().st_size == 0:
        return "the file is empty"
    with path.open("rb") as fh:
        if fh.read(6) == b"\x93NUMPY":
            return "a NumPy .npy array, e.g. a feature file"
    if isinstance(exc, RuntimeError) and "zip archive" in str(exc):
        return "a cut-off or corrupt PyTorch file"
    if "Weights only load failed" in str(exc):
        return "a pickle of other objects than a checkpoint's tensors and plain values"
    return f"not a PyTorch file: {type(exc).__name__}"


def load_checkpoint(path: str | Path) -> dict[str, Any]:
    """Load and check a checkpoint written by :func:`save_checkpoint`.

    Raises:
        FileNotFoundError: if ``path`` does not exist.
        ValueError: if it is not a segmenter checkpoint or lacks a field.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"checkpoint not found: {path}")
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # noqa: BLE001 - any unpickling failure means "not a checkpoint"
        # torch's own message is many lines and advises weights_only=False, i.e. running untrusted code.
        raise ValueError(f"{path} is not a segmenter checkpoint ({_unreadable_reason(exc, path)})") from None
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        raise ValueError(f"{path} is not a segmenter checkpoint (format {FORMAT})")
    missing = [k for k in REQUIRED if k not in payload]
    if missing:
        raise ValueError(f"checkpoint {path} lacks {missing}")
    return payload
