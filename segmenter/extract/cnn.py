"""The ``cnn`` extractor: a trained frame encoder's embedding as the appearance stream, grid flow as motion.

The colour thumbnails of the ``grid`` extractor record the training camera's pixel layout: move the camera
a few centimetres, change the light or the sleeve colour, and every channel moves. This extractor replaces
that stream with the 768-d embedding of :class:`~segmenter.extract.encoder.FrameEncoder`, trained on the
training split's frames under strong view / light / colour augmentation to tell the sub-tasks apart
(``robosubtask train-encoder``), and keeps the grid extractor's flow stream unchanged (same numbers). The
encoder that ships is ``segmenter/weights/encoder.pt`` (package data, loaded offline).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from segmenter.extract.default import GridExtractor
from segmenter.extract.encoder import load_encoder, normalise, resize_frames
from segmenter.shipped import default_encoder

#: Frames per encoder forward pass (bounds memory on long videos).
BATCH = 256


class CnnExtractor:
    """Encoder-embedding and flow-grid features, one column per frame.

    Args:
        weights: encoder file (default: the shipped one).
        threads: torch CPU threads for the encoder, set around each call and restored after (``None``: torch's
            setting). One by default: 64 x 48 frames in batches of 256 are too small to share, and on the
            2-core VM two threads took 1.02 s for a 750-frame video against 0.44 s for one.

    Raises:
        FileNotFoundError / ValueError: for a missing or malformed weights file.
    """

    name = "cnn"
    native_stride = 1

    def __init__(self, weights: str | Path | None = None, threads: int | None = 1) -> None:
        path = Path(weights) if weights is not None else default_encoder()
        self.encoder, self.info = load_encoder(path)
        self.weights = path
        self.threads = threads
        self.flow = GridExtractor()

    @property
    def dims(self) -> tuple[int, int]:
        """Channels of the (appearance, flow) streams."""
        return self.encoder.embed_dim, self.flow.dims[1]

    def embed(self, frames: np.ndarray) -> np.ndarray:
        """(D, T) float32 encoder embeddings of (T, H, W, 3) uint8 RGB frames."""
        inputs = resize_frames(frames)
        previous = torch.get_num_threads()
        if self.threads is not None:
            torch.set_num_threads(self.threads)
        out = np.empty((self.encoder.embed_dim, len(inputs)), dtype=np.float32)
        try:
            with torch.inference_mode():
                for i in range(0, len(inputs), BATCH):
                    batch = torch.from_numpy(inputs[i : i + BATCH])
                    out[:, i : i + BATCH] = self.encoder.embed(normalise(batch)).numpy().T
        finally:
            torch.set_num_threads(previous)
        return out

    def __call__(self, frames: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(D_app, T) and (D_flow, T) float32 features of (T, H, W, 3) uint8 RGB frames.

        Raises:
            ValueError: for a malformed or empty frame array.
        """
        appearance = self.embed(frames)  # validates the frames (resize_frames)
        _, flow = self.flow(frames)
        return appearance, flow
