"""A small CNN frame encoder: one RGB frame -> a 768-d embedding, trained to be robust to view and light.

The network sees the whole frame downscaled to ``INPUT_HEIGHT x INPUT_WIDTH`` (area averaging), so it is
cheap on CPU: four stride-2 3x3 convolutions with batch norm and ReLU, then the last map (192 channels,
3 x 4 cells) is average-pooled over 2 x 2 overlapping regions (left/right x top/bottom): 768 values, the
size of the grid extractor's flow stream, which RoboSubtaskNet's gate needs (equal streams), and a coarse
"where" that a small camera shift barely moves. During training a linear head over the embedding predicts the frame's sub-task
label (``segmenter.extract.encoder_train``); only the embedding is used as a feature. Weights are stored as
plain tensors and loaded with ``weights_only=True``: nothing is downloaded.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import cv2
import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from robosubtask_io import atomic_path

#: Frames are resized to this before the encoder (the rendered demonstrations are 4:3).
INPUT_WIDTH = 64
INPUT_HEIGHT = 48
#: Channels of the four convolution stages.
WIDTHS = (16, 32, 64, 192)
#: The last map is pooled to POOL x POOL regions: embedding size WIDTHS[-1] * POOL**2.
POOL = 2
#: Per-channel mean and std of the inputs in [0, 1] (fixed, not learned: any frame source is scaled alike).
PIXEL_MEAN = (0.5, 0.5, 0.5)
PIXEL_STD = (0.25, 0.25, 0.25)
#: Format tag of an encoder weights file.
FORMAT = "robosubtask-frame-encoder/1"


class FrameEncoder(nn.Module):
    """CNN over (B, 3, INPUT_HEIGHT, INPUT_WIDTH) normalised frames -> (B, embed_dim) embeddings.

    Args:
        num_classes: size of the training head's output (0: no head).
        dropout: dropout on the embedding before the head (training only).
    """

    def __init__(self, num_classes: int = 0, dropout: float = 0.3) -> None:
        super().__init__()
        layers: list[nn.Module] = []
        c_in = 3
        for c_out in WIDTHS:
            layers += [nn.Conv2d(c_in, c_out, 3, stride=2, padding=1, bias=False), nn.BatchNorm2d(c_out)]
            layers.append(nn.ReLU(inplace=True))
            c_in = c_out
        self.body = nn.Sequential(*layers)
        self.embed_dim = c_in * POOL**2
        self.num_classes = num_classes
        self.dropout = nn.Dropout(dropout)
        self.head = nn.Linear(self.embed_dim, num_classes) if num_classes > 0 else None

    def embed(self, x: torch.Tensor) -> torch.Tensor:
        """(B, embed_dim) region-pooled embeddings of normalised frames."""
        return F.adaptive_avg_pool2d(self.body(x), POOL).flatten(1)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """Class logits (B, num_classes) of normalised frames (needs a head)."""
        if self.head is None:
            raise RuntimeError("this encoder has no classification head (num_classes=0)")
        return self.head(self.dropout(self.embed(x)))


def resize_frames(frames: np.ndarray) -> np.ndarray:
    """(T, H, W, 3) uint8 RGB frames -> (T, 3, INPUT_HEIGHT, INPUT_WIDTH) uint8, area-averaged (OpenCV).

    Raises:
        ValueError: for a malformed or empty frame array.
    """
    frames = np.asarray(frames)
    if frames.ndim != 4 or frames.shape[-1] != 3 or len(frames) == 0 or frames.dtype != np.uint8:
        raise ValueError(
            f"frames must be a non-empty (T, H, W, 3) uint8 array, got {frames.shape} {frames.dtype}"
        )
    size = (INPUT_WIDTH, INPUT_HEIGHT)
    out = np.stack([cv2.resize(f, size, interpolation=cv2.INTER_AREA) for f in frames])
    return np.ascontiguousarray(out.transpose(0, 3, 1, 2))


def normalise(batch: torch.Tensor) -> torch.Tensor:
    """uint8 (B, 3, H, W) -> float32 inputs (scaled to [0, 1], then by PIXEL_MEAN / PIXEL_STD)."""
    mean = torch.tensor(PIXEL_MEAN).view(1, 3, 1, 1)
    std = torch.tensor(PIXEL_STD).view(1, 3, 1, 1)
    return (batch.float() / 255.0 - mean) / std


def save_encoder(path: str | Path, model: FrameEncoder, info: dict[str, Any]) -> Path:
    """Write the encoder's weights (head included) and ``info`` (training settings, scores) atomically."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    payload = {
        "format": FORMAT,
        "num_classes": model.num_classes,
        "input_size": [INPUT_HEIGHT, INPUT_WIDTH],
        "widths": list(WIDTHS),
        "pool": POOL,
        "state_dict": model.state_dict(),
        "info": info,
    }
    with atomic_path(path) as tmp, open(tmp, "xb") as fh:
        torch.save(payload, fh)
    return path


def load_encoder(path: str | Path) -> tuple[FrameEncoder, dict[str, Any]]:
    """The encoder stored at ``path`` in eval mode, and its ``info``.

    Raises:
        FileNotFoundError: if ``path`` does not exist.
        ValueError: if it is not an encoder file of this format and architecture.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"frame encoder weights not found: {path}")
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # noqa: BLE001 - any unreadable file gets the same clear error
        raise ValueError(f"{path}: not a frame encoder file ({type(exc).__name__}: {exc})") from exc
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        raise ValueError(f"{path}: not a frame encoder file (format {FORMAT!r} expected)")
    if payload.get("input_size") != [INPUT_HEIGHT, INPUT_WIDTH] or payload.get("widths") != list(WIDTHS):
        raise ValueError(
            f"{path}: encoder for input {payload['input_size']} / widths {payload['widths']}, this code "
            f"builds {[INPUT_HEIGHT, INPUT_WIDTH]} / {list(WIDTHS)}"
        )
    model = FrameEncoder(num_classes=int(payload["num_classes"]))
    model.load_state_dict(payload["state_dict"])
    return model.eval(), dict(payload.get("info", {}))
