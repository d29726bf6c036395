"""Inference with a checkpoint: z-score, forward pass, then either grammar decoding (Viterbi over the task
sequences, :mod:`segmenter.decode`) or up-sampling + median filter, and the collapsed sub-task sequence."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from .batching import standardise
from .chain_decode import MAX_CHAIN_TASKS, ChainDecoding, decode_chain, decode_given_chain
from .chain_segmentation import ChainSegmentation, chain_segmentation
from .checkpoint import load_checkpoint
from .data import Video
from .decode import DEFAULT_MIN_FRAMES, GrammarDecoding, decode_grammar
from .models import MultiStageModel, build_model
from .postprocess import collapse_repetitions, median_filter_labels
from .typicality import InputCheck, check_input

#: Decoding used when a segmenter knows the task sequences (else ``median``): chosen by measurement,
#: docs/benchmarks.md ("Grammar-aware decoding").
DEFAULT_DECODING = "grammar"
DECODINGS = ("grammar", "median")
#: A grammar reading whose margin over the runner-up task is below this (log-likelihood per decoded frame) is
#: flagged as low-confidence: chosen on the validation splits (docs/benchmarks.md, "Grammar-aware decoding").
LOW_MARGIN_PER_FRAME = 0.5


@dataclass
class Segmentation:
    """Frame labels (names) after post-processing and their collapsed sub-task sequence.

    Grammar-decoded (``decoding == "grammar"``), it also names the best ``task``, its log-likelihood
    ``margin`` over the runner-up task (and per decoded frame, at the model's rate), every task's
    ``log_likelihoods`` and the ``agreement``: the share of frames where the grammar's label is the model's
    own (median-filtered argmax) label, low when the grammar had to force a task onto the video;
    median-filtered, those are ``None``. ``input_check`` says how much the features look like a
    demonstration at all (:mod:`segmenter.typicality`), for either decoding.
    """

    frame_labels: list[str]
    sequence: list[str]
    decoding: str = "median"
    task: str | None = None
    margin: float | None = None
    margin_per_frame: float | None = None
    log_likelihoods: dict[str, float] | None = None
    agreement: float | None = None
    input_check: InputCheck | None = None

    @property
    def low_confidence(self) -> bool:
        """Grammar-decoded with a margin per frame below :data:`LOW_MARGIN_PER_FRAME` (never for median)."""
        return self.margin_per_frame is not None and self.margin_per_frame < LOW_MARGIN_PER_FRAME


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
        #: The training videos' largest typicality and activity (None: trained before they were stored).
        self.input_bounds: dict[str, float] | None = payload.get("input_bounds")
        self.device = torch.device(device)
        self.model: MultiStageModel = build_model(dict(payload["model_config"]))
        self.model.load_state_dict(payload["state_dict"])
        self.model.to(self.device).eval()
        #: Task -> class indices of its sub-task sequence, for grammar decoding (``None``: not known).
        self.task_sequences: dict[str, list[int]] | None = None
        #: Minimum segment length per class, in frames at the full frame rate.
        self.min_durations = np.asarray(
            payload.get("min_durations", [DEFAULT_MIN_FRAMES] * len(self.classes))
        )
        if payload.get("task_sequences") is not None:
            self.set_task_sequences(payload["task_sequences"])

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

    def set_task_sequences(
        self, tasks: Mapping[str, Sequence[int]], min_durations: Sequence[int] | np.ndarray | None = None
    ) -> None:
        """Give the task grammars (task -> class indices) and optionally per-class minimum durations (frames).

        Raises:
            ValueError: on an empty grammar, a class index outside the checkpoint's labels, or minimum
                durations that are not one integer >= 1 per class.
        """
        seqs = {str(t): [int(i) for i in seq] for t, seq in tasks.items()}
        bad = {t: s for t, s in seqs.items() if not s or min(s) < 0 or max(s) >= len(self.classes)}
        if not seqs or bad:
            raise ValueError(
                f"task sequences must index the {len(self.classes)} labels {self.classes}: {bad or seqs}"
            )
        if min_durations is not None:
            dur = np.asarray(min_durations)
            if (
                dur.shape != (len(self.classes),)
                or not np.issubdtype(dur.dtype, np.integer)
                or (dur < 1).any()
            ):
                raise ValueError(
                    f"min_durations must be {len(self.classes)} integers >= 1, got {min_durations!r}"
                )
            self.min_durations = dur
        self.task_sequences = seqs

    @property
    def default_decoding(self) -> str:
        """:data:`DEFAULT_DECODING` when the task sequences are known, else ``median``."""
        return DEFAULT_DECODING if self.task_sequences is not None else "median"

    @torch.no_grad()
    def log_probs(self, features: np.ndarray, name: str = "input") -> np.ndarray:
        """(T', C) log-softmax of the last stage at the model's rate (T' = ceil(T / sample_rate)).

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
        x = standardise(features[:, :: self.sample_rate], self.mean, self.std)
        xt = torch.from_numpy(np.ascontiguousarray(x, dtype=np.float32))[None].to(self.device)
        mask = torch.ones(1, 1, xt.shape[2], device=self.device)
        return torch.log_softmax(self.model(xt, mask)[-1, 0].float(), dim=0).T.cpu().numpy()

    def decode(
        self, features: np.ndarray, median_window: int = 3, name: str = "input", decoding: str | None = None
    ) -> tuple[np.ndarray, GrammarDecoding | None]:
        """Frame-level class indices (T,) at the full frame rate and, grammar-decoded, the decoding's report.

        ``decoding``: ``grammar`` (Viterbi over the task sequences at the model's rate, minimum durations
        divided by the sample rate; the path is then repeated to the frame rate), ``median`` (argmax,
        repeated, median filter of ``median_window``), or ``None`` for :attr:`default_decoding`.

        Raises:
            ValueError: bad features (see :meth:`log_probs`), an unknown decoding, or ``grammar`` without
                task sequences.
        """
        decoding = self._resolve(decoding)
        lp = self.log_probs(features, name)
        if decoding == "median":
            return self._median(lp, features.shape[1], median_window), None
        return self._grammar(lp, features.shape[1])

    def _resolve(self, decoding: str | None) -> str:
        """The decoding to use (``None``: :attr:`default_decoding`); ValueError for an unusable one."""
        decoding = self.default_decoding if decoding is None else decoding
        if decoding not in DECODINGS:
            raise ValueError(f"unknown decoding {decoding!r}; choose from {', '.join(DECODINGS)}")
        if decoding == "grammar" and self.task_sequences is None:
            raise ValueError(
                f"checkpoint {self.source} stores no task sequences for grammar decoding: give them with "
                "set_task_sequences (the CLI does) or decode with 'median'"
            )
        return decoding

    def _median(self, lp: np.ndarray, length: int, median_window: int) -> np.ndarray:
        pred = np.repeat(lp.argmax(axis=1), self.sample_rate)[:length]
        return median_filter_labels(pred, median_window) if median_window > 1 else pred

    def _min_steps(self) -> np.ndarray:
        """Minimum durations at the model's rate (frames divided by the sample rate, at least 1)."""
        return np.maximum(1, self.min_durations // self.sample_rate)

    def _grammar(self, lp: np.ndarray, length: int) -> tuple[np.ndarray, GrammarDecoding]:
        found = decode_grammar(lp, self.task_sequences, self._min_steps())
        return np.repeat(found.labels, self.sample_rate)[:length], found

    def predict_indices(
        self, features: np.ndarray, median_window: int = 3, name: str = "input", decoding: str | None = None
    ) -> np.ndarray:
        """Frame-level class indices (T,) of one (D, T) feature array at its full frame rate (see :meth:`decode`)."""
        return self.decode(features, median_window, name, decoding)[0]

    def segment(
        self, features: np.ndarray, median_window: int = 3, name: str = "input", decoding: str | None = None
    ) -> Segmentation:
        """Post-processed frame labels and collapsed sub-task sequence of one video (see :meth:`decode`)."""
        decoding = self._resolve(decoding)
        lp = self.log_probs(features, name)
        own = self._median(lp, features.shape[1], median_window)
        checked = check_input(features, self.mean, self.std, self.input_bounds, self.extractor)
        if decoding == "median":
            names = [self.classes[i] for i in own]
            return Segmentation(names, [str(x) for x in collapse_repetitions(names)], input_check=checked)
        idx, found = self._grammar(lp, features.shape[1])  # the same forward pass as the model's own labels
        names = [self.classes[i] for i in idx]
        return Segmentation(
            names,
            [str(x) for x in collapse_repetitions(names)],
            decoding="grammar",
            task=found.task,
            margin=found.margin,
            margin_per_frame=found.margin_per_frame,
            log_likelihoods=found.log_likelihoods,
            agreement=float(np.mean(idx == own)),
            input_check=checked,
        )

    def segment_chain(
        self,
        features: np.ndarray,
        median_window: int = 3,
        name: str = "input",
        max_tasks: int = MAX_CHAIN_TASKS,
    ) -> ChainSegmentation:
        """Read a video of 1..``max_tasks`` tasks in a row: the chain grammar's Viterbi over the task sequences
        at the model's rate (:func:`segmenter.chain_decode.decode_chain`), labels and spans at the frame rate.

        Raises:
            ValueError: bad features (see :meth:`log_probs`), no task sequences, a bad ``max_tasks``, or a
                video too short for one task at its minimum durations.
        """
        return self._chain_reading(
            features,
            name,
            median_window,
            lambda lp: decode_chain(lp, self.task_sequences, self._min_steps(), max_tasks=max_tasks),
        )

    def segment_given_chain(
        self, features: np.ndarray, chain: Sequence[str], median_window: int = 3, name: str = "input"
    ) -> ChainSegmentation:
        """Read a video as exactly ``chain`` (:func:`segmenter.chain_decode.decode_given_chain`), e.g. its
        runner-up chain; labels and spans at the frame rate, as :meth:`segment_chain`.

        Raises:
            ValueError: bad features, a task the checkpoint does not know, or a video too short for the chain.
        """
        return self._chain_reading(
            features,
            name,
            median_window,
            lambda lp: decode_given_chain(lp, self.task_sequences, chain, self._min_steps()),
        )

    def _chain_reading(
        self,
        features: np.ndarray,
        name: str,
        median_window: int,
        decode: Callable[[np.ndarray], ChainDecoding],
    ) -> ChainSegmentation:
        """A chain decoder's result on the model's log-probabilities, at the frame rate, with the agreement and
        the input check."""
        self._resolve("grammar")
        lp = self.log_probs(features, name)
        length = features.shape[1]
        try:
            found = decode(lp)
        except ValueError as exc:
            raise ValueError(
                f"{name}: {exc} (at the model's rate, 1 in {self.sample_rate} video frames)"
            ) from exc
        own = self._median(lp, length, median_window)
        checked = check_input(features, self.mean, self.std, self.input_bounds, self.extractor)
        return chain_segmentation(found, self.classes, self.sample_rate, length, own, checked)

    def predict_videos(
        self, videos: list[Video], median_window: int = 3, decoding: str | None = None
    ) -> list[np.ndarray]:
        """Predicted index sequences of several videos."""
        return [self.predict_indices(v.features, median_window, v.name, decoding) for v in videos]
