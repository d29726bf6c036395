"""Inference with a checkpoint: z-score, forward pass, up-sampling to the frame rate, median filter."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from .batching import standardise
from .checkpoint import load_checkpoint
from .data import Video
from .models import MultiStageModel, build_model
from .postprocess import collapse_repetitions, median_filter_labels


@dataclass
class Segmentation:
    """Frame labels (names) after post-processing and their collapsed sub-task sequence."""

    frame_labels: list[str]
    sequence: list[str]


class Segmenter:
    """A loaded model with its label names, feature statistics and transition mask."""

    def __init__(self, payload: dict, device: str | torch.device = "cpu", source: str = "checkpoint") -> None:
        self.source = source
        self.classes: list[str] = list(payload["classes"])
        self.mean = np.asarray(payload["mean"], dtype=np.float32)
        self.std = np.asarray(payload["std"], dtype=np.float32)
        self.sample_rate = int(payload["sample_rate"])
        self.transition_mask = np.asarray(payload["transition_mask"], dtype=np.float32)
        #: The feature extractor the model was trained on (checkpoints before this field: ``grid``).
        self.extractor: str = str(payload.get("extractor", "grid"))
        self.recipe: dict | None = payload.get("recipe")
        self.device = torch.device(device)
        self.model: MultiStageModel = build_model(dict(payload["model_config"]))
        self.model.load_state_dict(payload["state_dict"])
        self.model.to(self.device).eval()

    @classmethod
    def from_checkpoint(
        cls, path: str | Path | None = None, device: str | torch.device = "cpu", extractor: str | None = None
    ) -> Segmenter:
        """Load a checkpoint file (see :func:`segmenter.checkpoint.load_checkpoint`); ``None``: the shipped one.

        Raises:
            ValueError: if ``extractor`` is given and is not the one the checkpoint was trained on.
        """
        if path is None:
            from .shipped import default_checkpoint

            path = default_checkpoint()
        seg = cls(load_checkpoint(path), device, source=str(path))
        if extractor is not None and extractor != seg.extractor:
            raise ValueError(
                f"checkpoint {path} expects features of the {seg.extractor!r} extractor, not {extractor!r}"
            )
        return seg

    @property
    def input_dim(self) -> int:
        """Number of feature channels the model expects."""
        return int(self.mean.shape[0])

    def check_classes(self, classes: list[str], where: str) -> None:
        """Raise ValueError if a dataset's label list differs from the checkpoint's."""
        if list(classes) != self.classes:
            raise ValueError(
                f"{where}: labels {list(classes)} differ from checkpoint {self.source}'s {self.classes}"
            )

    @torch.no_grad()
    def predict_indices(
        self, features: np.ndarray, median_window: int = 3, name: str = "input"
    ) -> np.ndarray:
        """Frame-level class indices (T,) of one (D, T) feature array at its full frame rate.

        Raises:
            ValueError: if the feature size does not match the checkpoint or the features are not finite.
        """
        if features.ndim != 2 or features.shape[0] != self.input_dim:
            raise ValueError(
                f"{name}: features of shape {features.shape} do not fit checkpoint {self.source} "
                f"({self.input_dim} channels)"
            )
        if not np.isfinite(features).all():
            raise ValueError(f"{name}: features contain NaN or infinite values")
        length = features.shape[1]
        x = standardise(features[:, :: self.sample_rate], self.mean, self.std)
        xt = torch.from_numpy(np.ascontiguousarray(x, dtype=np.float32))[None].to(self.device)
        mask = torch.ones(1, 1, xt.shape[2], device=self.device)
        pred = self.model(xt, mask)[-1, 0].argmax(dim=0).cpu().numpy()
        pred = np.repeat(pred, self.sample_rate)[:length]
        return median_filter_labels(pred, median_window) if median_window > 1 else pred

    def segment(self, features: np.ndarray, median_window: int = 3, name: str = "input") -> Segmentation:
        """Post-processed frame labels and collapsed sub-task sequence of one video."""
        idx = self.predict_indices(features, median_window, name)
        names = [self.classes[i] for i in idx]
        return Segmentation(names, [str(x) for x in collapse_repetitions(names)])

    def predict_videos(self, videos: list[Video], median_window: int = 3) -> list[np.ndarray]:
        """Predicted index sequences of several videos."""
        return [self.predict_indices(v.features, median_window, v.name) for v in videos]
