"""A chain video's reading at its full frame rate: the chain decoder's result (:mod:`segmenter.chain_decode`),
made at the model's rate, repeated back to every frame, with the model's own agreement and the input check."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .chain_decode import ChainDecoding
from .postprocess import collapse_repetitions
from .typicality import InputCheck


@dataclass(frozen=True)
class ChainSegmentation:
    """Frame labels (names, one per video frame), their collapsed sequence and the decoded chain.

    ``spans`` are each task's ``[start, end)`` in video frames (they tile the video); ``runner_up``,
    ``margin``, ``margin_per_frame`` (per decoded frame, at the model's rate) and ``low_confidence`` are the
    decoder's (:class:`segmenter.chain_decode.ChainDecoding`); ``agreement`` is the share of frames whose
    label is the model's own (median-filtered argmax) label, low when the grammar had to force a chain onto
    the video; ``input_check`` says how much the features look like a demonstration at all.
    """

    frame_labels: list[str]
    sequence: list[str]
    tasks: tuple[str, ...]
    spans: tuple[tuple[int, int], ...]
    runner_up: tuple[str, ...] | None
    margin: float
    margin_per_frame: float
    low_confidence: bool
    agreement: float
    input_check: InputCheck | None = None


def chain_segmentation(
    found: ChainDecoding,
    classes: list[str],
    sample_rate: int,
    n_frames: int,
    own: np.ndarray,
    input_check: InputCheck | None = None,
) -> ChainSegmentation:
    """Scale a decoding at the model's rate (every ``sample_rate``-th frame) to ``n_frames`` video frames.

    ``own`` is the model's own label per video frame, for the agreement.

    Raises:
        ValueError: if the decoding does not cover ``n_frames`` frames at that rate, or ``own`` has another
            length.
    """
    steps = found.labels.size
    if sample_rate < 1 or steps != -(-n_frames // sample_rate) or np.shape(own) != (n_frames,):
        raise ValueError(
            f"a decoding of {steps} frames at rate {sample_rate} and {np.shape(own)} own labels do not fit "
            f"{n_frames} video frames"
        )
    idx = np.repeat(found.labels, sample_rate)[:n_frames]
    names = [classes[i] for i in idx]
    spans = tuple((start * sample_rate, min(end * sample_rate, n_frames)) for start, end in found.spans)
    return ChainSegmentation(
        frame_labels=names,
        sequence=[str(x) for x in collapse_repetitions(names)],
        tasks=found.tasks,
        spans=spans,
        runner_up=found.runner_up,
        margin=found.margin,
        margin_per_frame=found.margin_per_frame,
        low_confidence=found.low_confidence,
        agreement=float(np.mean(idx == np.asarray(own))),
        input_check=input_check,
    )
