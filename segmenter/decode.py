"""Grammar-aware decoding: Viterbi over the steps of each task's sub-task sequence, with minimum durations.

Every task's sequence (class indices, e.g. pick & pour = reach pick move pour move place retract) is a
left-to-right HMM. Step j of length at least ``d_j`` frames becomes ``d_j`` chained states: the first
``d_j - 1`` must move on after one frame, the last may repeat or hand over to the next step, so a path
through the states is exactly a segmentation into the task's steps, each at least ``d_j`` frames long. All
tasks' states sit in one vector and one recursion over frames decodes them together; a path's score is the
sum of its frames' log-probabilities (no transition costs). The best task's path gives the labels; its
margin over the runner-up task (difference of the two best log-likelihoods) says how sure the reading is.

Pure NumPy: the grammar enters as data (``{task: [class index, ...]}``).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

#: Minimum duration (frames at the labels' rate) of a class that the training labels say nothing about.
DEFAULT_MIN_FRAMES = 8
#: Minimum durations from training labels: this fraction of this percentile of each class's segment lengths
#: (the fraction leaves room for demonstrators faster than any in training; 0.75 measured best of 0-1 on the
#: validation splits, docs/benchmarks.md "Grammar-aware decoding").
MIN_DURATION_PERCENTILE = 5.0
MIN_DURATION_FRACTION = 0.75


@dataclass(frozen=True)
class GrammarDecoding:
    """The decoded frame labels and how each task's best path scored.

    Attributes:
        labels: (T,) class indices of the best task's path, one per input frame.
        task: the task whose path scored best.
        log_likelihoods: task -> log-likelihood of its best path (``-inf`` where the video is too short).
        runner_up: the second-best task (``None`` for a single task).
        margin: best minus runner-up log-likelihood (``inf`` without a feasible runner-up).
        margin_per_frame: ``margin / T``.
    """

    labels: np.ndarray
    task: str
    log_likelihoods: dict[str, float]
    runner_up: str | None
    margin: float
    margin_per_frame: float


def min_durations_from_labels(
    label_sequences: Iterable[Sequence[int] | np.ndarray],
    n_classes: int,
    percentile: float = MIN_DURATION_PERCENTILE,
    fraction: float = MIN_DURATION_FRACTION,
    default: int = DEFAULT_MIN_FRAMES,
) -> np.ndarray:
    """Per-class minimum durations (frames, >= 1): ``fraction`` x the ``percentile`` of segment lengths.

    Classes without a segment in ``label_sequences`` get ``default``.
    """
    lengths: list[list[int]] = [[] for _ in range(n_classes)]
    for seq in label_sequences:
        seq = np.asarray(seq)
        if seq.size == 0:
            continue
        cuts = np.flatnonzero(np.diff(seq)) + 1
        starts = np.concatenate([[0], cuts])
        ends = np.concatenate([cuts, [seq.size]])
        for s, e in zip(starts, ends):
            lengths[int(seq[s])].append(int(e - s))
    out = np.full(n_classes, max(1, int(default)), dtype=np.int64)
    for c, runs in enumerate(lengths):
        if runs:
            out[c] = max(1, int(np.floor(fraction * np.percentile(runs, percentile))))
    return out


def check_grammar_inputs(
    log_probs: np.ndarray, tasks: Mapping[str, Sequence[int]], min_durations: np.ndarray | None
) -> tuple[np.ndarray, np.ndarray]:
    """Validated (T, C) float64 log-probabilities and (C,) int64 minimum durations (default 1 per class).

    Raises:
        ValueError: on a wrong shape, NaN or +inf, an empty or out-of-range task sequence, or bad minimum
            durations.
    """
    lp = np.asarray(log_probs, dtype=np.float64)
    if lp.ndim != 2 or lp.shape[0] < 1 or lp.shape[1] < 1:
        raise ValueError(f"log_probs must have shape (T, C) with T, C >= 1, got {lp.shape}")
    if np.isnan(lp).any() or (lp == np.inf).any():
        raise ValueError("log_probs contain NaN or +inf")
    n_classes = lp.shape[1]
    if not tasks:
        raise ValueError("grammar decoding needs at least one task sequence")
    for name, seq in tasks.items():
        idx = np.asarray(seq)
        if idx.ndim != 1 or idx.size == 0 or not np.issubdtype(idx.dtype, np.integer):
            raise ValueError(
                f"task {name!r}: sequence must be a non-empty list of class indices, got {seq!r}"
            )
        if idx.min() < 0 or idx.max() >= n_classes:
            raise ValueError(f"task {name!r}: class index outside 0..{n_classes - 1} in {list(seq)}")
    if min_durations is None:
        dur = np.ones(n_classes, dtype=np.int64)
    else:
        dur = np.asarray(min_durations)
        if dur.shape != (n_classes,) or not np.issubdtype(dur.dtype, np.integer) or (dur < 1).any():
            raise ValueError(
                f"min_durations must be {n_classes} integers >= 1 (one per class), got {min_durations!r}"
            )
    return lp, dur.astype(np.int64)


def task_states(seq: np.ndarray, d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """One task's chained states: each state's class, and whether it may repeat (a step's last state only).

    Step j of minimum length ``d[j]`` becomes ``d[j]`` states in a row (module docstring).
    """
    stay = np.zeros(int(d.sum()), dtype=bool)
    stay[np.cumsum(d) - 1] = True
    return np.repeat(seq, d), stay


def _step_durations(seq: np.ndarray, dur: np.ndarray, n_frames: int) -> np.ndarray | None:
    """Each step's minimum length, shrunk in proportion when the video is shorter than their sum."""
    d = dur[seq]
    if d.sum() > n_frames:
        if seq.size > n_frames:
            return None  # not even one frame per step
        d = np.maximum(1, np.floor(d * n_frames / d.sum())).astype(np.int64)
    return d


def decode_grammar(
    log_probs: np.ndarray,
    tasks: Mapping[str, Sequence[int]],
    min_durations: Sequence[int] | np.ndarray | None = None,
) -> GrammarDecoding:
    """Decode (T, C) frame log-probabilities under the task grammars; see the module docstring.

    Args:
        log_probs: per-frame class log-probabilities (e.g. a log-softmax), ``-inf`` allowed.
        tasks: task name -> its sequence of class indices (repeats allowed: pick & pour moves twice).
        min_durations: per-class minimum segment length in frames (default 1). A task whose minimum
            lengths add up to more than T has them scaled down to fit; a task with more steps than T
            frames is infeasible (log-likelihood ``-inf``).

    Raises:
        ValueError: on a wrong shape, NaN or +inf, an empty or out-of-range task sequence, bad minimum
            durations, or when no task can be decoded.
    """
    lp, dur = check_grammar_inputs(
        log_probs, tasks, None if min_durations is None else np.asarray(min_durations)
    )
    n_frames = lp.shape[0]
    names = list(tasks)
    cls_parts, stay_parts, first, last = [], [], [], []
    offset = 0
    for name in names:
        seq = np.asarray(tasks[name], dtype=np.int64)
        d = _step_durations(seq, dur, n_frames)
        if d is None:
            first.append(-1)
            last.append(-1)
            continue
        cls, stay = task_states(seq, d)
        cls_parts.append(cls)
        stay_parts.append(stay)
        first.append(offset)
        offset += int(d.sum())
        last.append(offset - 1)
    if offset == 0:
        raise ValueError(f"{n_frames} frames are too few for every task sequence")
    cls = np.concatenate(cls_parts)
    stay = np.concatenate(stay_parts)
    entry = np.zeros(offset, dtype=bool)  # a task's first state has no predecessor in the chain
    entry[[f for f in first if f >= 0]] = True
    emit = lp[:, cls]  # (T, S)
    keep_cost = np.where(stay, 0.0, -np.inf)  # adding these masks is cheaper than indexing every frame
    move_cost = np.where(entry, -np.inf, 0.0)
    score = np.where(entry, emit[0], -np.inf)
    stayed = np.zeros((n_frames, offset), dtype=bool)
    kept, moved = np.empty(offset), np.full(offset, -np.inf)
    for t in range(1, n_frames):
        np.add(score, keep_cost, out=kept)
        moved[1:] = score[:-1]  # moved[0] stays -inf: state 0 is an entry
        moved += move_cost
        np.greater_equal(kept, moved, out=stayed[t])
        np.maximum(kept, moved, out=score)
        score += emit[t]
    totals = {name: (float(score[e]) if e >= 0 else -np.inf) for name, e in zip(names, last)}
    order = sorted(names, key=lambda n: -totals[n])  # stable: ties keep the given task order
    best = order[0]
    if totals[best] == -np.inf:
        raise ValueError("no task sequence has a path of finite log-likelihood through these frames")
    runner = order[1] if len(order) > 1 else None
    margin = totals[best] - totals[runner] if runner is not None else np.inf
    state = last[names.index(best)]
    path = np.empty(n_frames, dtype=np.int64)
    for t in range(n_frames - 1, 0, -1):
        path[t] = state
        state -= 0 if stayed[t, state] else 1
    path[0] = state
    return GrammarDecoding(
        labels=cls[path],
        task=best,
        log_likelihoods=totals,
        runner_up=runner,
        margin=float(margin),
        margin_per_frame=float(margin) / n_frames,
    )
