"""Chain grammar decoding: one Viterbi over any concatenation of 1-4 task sequences, with minimum durations.

A chain video shows several tasks in a row (pick & place, then cleaning, ...). The states of
:func:`segmenter.decode.decode_grammar` (each task's steps, each step ``d_j`` chained states) are laid out
once per task slot ``k = 1..max_tasks``; the last state of any task in slot ``k`` may hand over to the first
state of any task in slot ``k + 1``, and a path may end in the last state of any task in a slot
``>= min_tasks``. A path is then exactly a chain of tasks, each spelled by its steps at their minimum lengths,
and its score is the sum of its frames' log-probabilities (no transition costs).

Runner-up chain, exactly: every state keeps its two best partial paths whose chains so far (the task prefix,
encoded as one integer) differ. That is enough: if the best path with a chain other than the winner's went
through a state with a prefix outside that state's two best, swapping its past for either of the two kept
ones (the future is the same, and appends the same tasks to either) scores at least as high and spells two
different chains, one of which is not the winner's. At a hand-over the candidates are the two kept paths of
every task's last state in the slot before, all of them with different prefixes (different last task, or the
two kept of one state), so their two best are the two largest. The winner's path is the ordinary Viterbi
path, traced back from rank-0 pointers; the runner-up only needs its score and prefix code.

Pure NumPy: the grammar enters as data (``{task: [class index, ...]}``).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from .decode import check_grammar_inputs, decode_grammar, task_states

#: The most tasks in a chain (the chain scene's longest chain).
MAX_CHAIN_TASKS = 4
#: Fields of a partial-path hypothesis: its score and its chain prefix code (exact in float64 below 2**53).
SCORE, CODE = 0, 1
#: A chain reading whose margin over the runner-up chain is below this (log-likelihood per decoded frame) is
#: low-confidence. Chosen on the shipped checkpoint's (then ``chain.pt``) readings of 44 chain videos, default and
#: heldout: every right one lies above (lowest 0.122), 6 of the 12 wrong ones below; 0.3, chosen before on the
#: single-task checkpoint, flagged 7 right ones (docs/benchmarks.md, "The runner-up check"). Synthetic
#: probabilities, less peaked than a model's, separate near 0.03 instead.
LOW_CHAIN_MARGIN_PER_FRAME = 0.1


@dataclass(frozen=True)
class ChainDecoding:
    """The decoded chain, its frame labels and how sure the reading is.

    Attributes:
        labels: (T,) class indices, one per input frame.
        tasks: the decoded chain's tasks in order (1..max_tasks of them).
        spans: each task's ``[start, end)`` in input frames; they tile ``[0, T)``.
        log_likelihood: the best path's score (sum of its frames' log-probabilities).
        runner_up: the best chain with a different task sequence (``None`` if none is feasible).
        margin: best minus runner-up log-likelihood (``inf`` without a runner-up).
        margin_per_frame: ``margin / T``.
        low_confidence: ``margin_per_frame`` below :data:`LOW_CHAIN_MARGIN_PER_FRAME`.
    """

    labels: np.ndarray
    tasks: tuple[str, ...]
    spans: tuple[tuple[int, int], ...]
    log_likelihood: float
    runner_up: tuple[str, ...] | None
    margin: float
    margin_per_frame: float
    low_confidence: bool


@dataclass(frozen=True)
class _Layout:
    """The states of one slot (every task's chained states in a row), repeated once per slot."""

    cls: np.ndarray  # (B,) class of each state
    stay: np.ndarray  # (B,) may repeat
    first: np.ndarray  # (n,) each task's first state
    last: np.ndarray  # (n,) each task's last state
    task_of: np.ndarray  # (B,) task index of each state


def _layout(tasks: Mapping[str, Sequence[int]], dur: np.ndarray) -> _Layout:
    cls_parts, stay_parts, task_parts, first, last = [], [], [], [], []
    offset = 0
    for i, seq in enumerate(tasks.values()):
        seq = np.asarray(seq, dtype=np.int64)
        cls, stay = task_states(seq, dur[seq])
        cls_parts.append(cls)
        stay_parts.append(stay)
        task_parts.append(np.full(cls.size, i))
        first.append(offset)
        offset += cls.size
        last.append(offset - 1)
    return _Layout(
        np.concatenate(cls_parts),
        np.concatenate(stay_parts),
        np.asarray(first),
        np.asarray(last),
        np.concatenate(task_parts),
    )


def _check_counts(max_tasks: int, min_tasks: int) -> None:
    if not 1 <= max_tasks <= MAX_CHAIN_TASKS:
        raise ValueError(f"max_tasks must be in 1..{MAX_CHAIN_TASKS}, got {max_tasks}")
    if not 1 <= min_tasks <= max_tasks:
        raise ValueError(f"min_tasks must be in 1..max_tasks ({max_tasks}), got {min_tasks}")


def _chain_of(code: int, names: list[str]) -> tuple[str, ...]:
    """The task names a prefix code spells (code = sum of (task index + 1) x (n + 1)^position)."""
    base = len(names) + 1
    out: list[str] = []
    while code > 0:
        out.append(names[code % base - 1])
        code //= base
    return tuple(reversed(out))


def _merge(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The two best, with different codes, of two ranked hypothesis pairs ``(rank, SCORE/CODE, ...)`` whose
    own two differ already. Returns them ranked like the inputs, and whether the best came from ``a``."""
    win_a = a[0, SCORE] >= b[0, SCORE]
    top = np.where(win_a, a[0], b[0])
    own = np.where(win_a, a[1], b[1])  # the winner's second ...
    other = np.where(win_a, b[0], a[0])  # ... or the loser's best, unless it spells the winner's chain
    other = np.where(other[CODE] == top[CODE], np.where(win_a, b[1], a[1]), other)
    return np.stack([top, np.where(own[SCORE] >= other[SCORE], own, other)]), win_a


def decode_chain(
    log_probs: np.ndarray,
    tasks: Mapping[str, Sequence[int]],
    min_durations: np.ndarray | None = None,
    max_tasks: int = MAX_CHAIN_TASKS,
    min_tasks: int = 1,
) -> ChainDecoding:
    """Decode (T, C) frame log-probabilities as a chain of ``min_tasks..max_tasks`` tasks (module docstring).

    Args:
        log_probs: per-frame class log-probabilities (e.g. a log-softmax), ``-inf`` allowed.
        tasks: task name -> its sequence of class indices; a chain may repeat a task.
        min_durations: per-class minimum segment length in frames (default 1), never shrunk: a chain
            whose steps do not fit in T frames is infeasible.
        max_tasks, min_tasks: the longest and shortest chain considered (1 <= min <= max <= 4).

    Raises:
        ValueError: on a wrong shape, NaN or +inf, an empty or out-of-range task sequence, bad minimum
            durations or task counts, a video too short for the shortest chain, or when no chain has a
            path of finite log-likelihood.
    """
    _check_counts(max_tasks, min_tasks)
    lp, dur = check_grammar_inputs(
        log_probs, tasks, None if min_durations is None else np.asarray(min_durations)
    )
    n_frames, names = lp.shape[0], list(tasks)
    lay = _layout(tasks, dur)
    fewest = min_tasks * int(min(dur[np.asarray(s)].sum() for s in tasks.values()))
    if n_frames < fewest:
        raise ValueError(
            f"{n_frames} frames are too few for a chain of {min_tasks} task(s): the shortest needs {fewest} "
            "(minimum durations at the probabilities' rate)"
        )
    n_slots, width, base = max_tasks, lay.cls.size, len(names) + 1
    entry = np.zeros(width, dtype=bool)
    entry[lay.first] = True
    repeats = np.flatnonzero(lay.stay)  # only a step's last state repeats: only there do two paths meet
    emit = lp[:, lay.cls]  # (T, B): every slot emits alike
    task_code = np.arange(1, base, dtype=np.float64)  # a task's digit in the prefix code
    # hyp[rank, SCORE/CODE, slot, position]: the two best partial paths of every (slot, state). Frame t's
    # window starts T - 1 - t along the last axis, so that moving one state on costs nothing.
    hyp = np.zeros((2, 2, n_slots, width + n_frames - 1))
    hyp[:, SCORE] = -np.inf
    at = n_frames - 1
    hyp[0, SCORE, 0, at + lay.first] = emit[0, lay.first]
    hyp[:, CODE, 0, at + lay.first] = task_code
    stayed = np.zeros((n_frames, n_slots, repeats.size), dtype=bool)  # rank 0 repeated (at ``repeats``)
    handed = np.zeros((n_frames, n_slots), dtype=np.int64)  # task whose end fed slot k's entries (rank 0)
    rows = np.arange(n_slots - 1)
    for t in range(1, n_frames):
        before = hyp[..., at : at + width]
        at -= 1
        now = hyp[..., at : at + width]  # now[..., b] is before[..., b - 1]: every state moved on
        scores = now[:, SCORE]
        kept = before[..., repeats]  # read before the writes below overwrite it
        if n_slots > 1:  # the two best ends of each slot but the last enter the next slot's tasks
            ends = before[:, :, :-1, lay.last].transpose(1, 2, 0, 3).reshape(2, n_slots - 1, -1)
            j1 = ends[SCORE].argmax(axis=1)  # a rank-0 end (rank 0 >= rank 1, argmax takes the first)
            best_end = ends[:, rows, j1]
            ends[SCORE, rows, j1] = -np.inf
            second_end = ends[:, rows, ends[SCORE].argmax(axis=1)]
            handed[t, 1:] = j1
            pool = np.stack([best_end, second_end])[..., None]  # (rank, field, K-1, 1)
            scores[:, 1:, lay.first] = pool[:, SCORE]
            now[:, CODE][:, 1:, lay.first] = pool[:, CODE] * base + task_code
        scores[:, 0, lay.first] = -np.inf  # the first slot is entered at frame 0 only
        now[..., repeats], stayed[t] = _merge(kept, now[..., repeats])
        scores += emit[t]
    final = hyp[..., :width]
    finals = np.arange(min_tasks - 1, n_slots)
    ends = final[:, :, finals][..., lay.last]  # (rank, field, slot, task)
    cand, cand_code = ends[:, SCORE].ravel(), ends[:, CODE].ravel().astype(np.int64)
    best = int(cand.argmax())
    if cand[best] == -np.inf:
        raise ValueError(
            "no chain of task sequences has a path of finite log-likelihood through these frames"
        )
    other = np.where(cand_code != cand_code[best], cand, -np.inf)
    second = int(other.argmax())
    runner_up = _chain_of(int(cand_code[second]), names) if other[second] > -np.inf else None
    margin = float(cand[best] - other[second]) if runner_up is not None else float("inf")
    # Trace the winner back (best < K' * n: a rank-0 end, as argmax takes the first of equal scores).
    slot, state = int(finals[best // len(names)]), int(lay.last[best % len(names)])
    slots, path = np.empty(n_frames, dtype=np.int64), np.empty(n_frames, dtype=np.int64)
    repeat_at = np.full(width, -1)
    repeat_at[repeats] = np.arange(repeats.size)
    for t in range(n_frames - 1, 0, -1):
        slots[t], path[t] = slot, state
        if repeat_at[state] >= 0 and stayed[t, slot, repeat_at[state]]:
            continue
        if entry[state]:
            slot, state = slot - 1, int(lay.last[handed[t, slot]])
        else:
            state -= 1
    slots[0], path[0] = slot, state
    cuts = np.flatnonzero(np.diff(slots)) + 1
    bounds = [0, *cuts.tolist(), n_frames]
    chain = tuple(names[int(lay.task_of[path[b]])] for b in bounds[:-1])
    per_frame = margin / n_frames
    return ChainDecoding(
        labels=lay.cls[path],
        tasks=chain,
        spans=tuple(zip(bounds[:-1], bounds[1:])),
        log_likelihood=float(cand[best]),
        runner_up=runner_up,
        margin=margin,
        margin_per_frame=per_frame,
        low_confidence=bool(per_frame < LOW_CHAIN_MARGIN_PER_FRAME),
    )


def decode_given_chain(
    log_probs: np.ndarray,
    tasks: Mapping[str, Sequence[int]],
    chain: Sequence[str],
    min_durations: np.ndarray | None = None,
) -> ChainDecoding:
    """The best path that spells exactly ``chain`` (its tasks in that order), e.g. to read a video as its
    runner-up chain when other evidence contradicts the best one. The chain's steps in a row are one task of
    :func:`segmenter.decode.decode_grammar`; a task's span starts where its first step does. There is no
    runner-up: ``margin`` and ``margin_per_frame`` are NaN and ``low_confidence`` is False.

    Raises:
        ValueError: as :func:`decode_chain`, or for an empty or too long chain, a task not in ``tasks``, or
            two equal classes in a row in the chain's steps (their boundary would not be seen in the labels).
    """
    if not 1 <= len(chain) <= MAX_CHAIN_TASKS:
        raise ValueError(f"a chain has 1..{MAX_CHAIN_TASKS} tasks, got {len(chain)}")
    unknown = [t for t in chain if t not in tasks]
    if unknown:
        raise ValueError(f"chain names unknown task(s) {unknown}; known: {sorted(tasks)}")
    steps = [int(c) for t in chain for c in tasks[t]]
    if any(a == b for a, b in zip(steps, steps[1:])):
        raise ValueError(f"the chain {list(chain)} has two equal classes in a row: {steps}")
    lp, dur = check_grammar_inputs(
        log_probs, tasks, None if min_durations is None else np.asarray(min_durations)
    )
    if lp.shape[0] < int(dur[steps].sum()):  # never shrunk, as in decode_chain
        raise ValueError(
            f"{lp.shape[0]} frames are too few for the chain {list(chain)}: it needs {int(dur[steps].sum())}"
        )
    found = decode_grammar(lp, {"chain": steps}, dur)
    step_starts = [
        0,
        *(np.flatnonzero(np.diff(found.labels)) + 1).tolist(),
    ]  # one run per step (checked above)
    first_step = np.cumsum([0, *(len(tasks[t]) for t in chain)])[:-1]
    bounds = [*(step_starts[i] for i in first_step), lp.shape[0]]
    return ChainDecoding(
        labels=found.labels,
        tasks=tuple(chain),
        spans=tuple(zip(bounds[:-1], bounds[1:])),
        log_likelihood=found.log_likelihoods["chain"],
        runner_up=None,
        margin=float("nan"),
        margin_per_frame=float("nan"),
        low_confidence=False,
    )
