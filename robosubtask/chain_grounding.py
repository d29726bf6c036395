"""The grounding stage of a chain episode: each task's instances read from the demonstration's frames, checked
against the decoder's runner-up chain.

The segmenter ranks chains by how well their sub-task labels fit the frames; the grounding then asks the frames
what each task did (which instance left its place, which coaster was covered, which patch lost its spots). When
the video speaks against the best chain (it shows nothing of an argument: the reading says "pick & place"
where no object left its place, :attr:`skills.grounding.TaskGrounding.contradicted`), the runner-up chain is
read as given (:meth:`segmenter.inference.Segmenter.segment_given_chain`) and grounded too; if the video settles
every one of its arguments, it is taken instead, and the report says so (``reading_revised``: both chains and
why). Else, where one task alone is contradicted (every other task settled), the chain is read again with each
other task in its place; if the video settles exactly one of those chains, it is taken (the runner-up ranks
whole chains, and the right one can be further down: a second wipe read as a pour where nothing left its place,
whose runner-up reads it as a pick & place; only the wipe settles). Several settling (a pour's frames settle a
pick & place and a give as well) is a choice the video leaves open: no revision. Otherwise the best chain's
unsettled arguments are the failure, as before. Nothing is guessed: a revision
is only ever to a chain the video fully settles, and a choice the video leaves open (two candidates of one
colour, several that moved) is no reason to revise (measured on 43 chain videos: docs/benchmarks.md, "The
runner-up check").
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from robosubtask_env.subtasks import TASK_NAMES

__all__ = ["GroundedReading", "ground_reading", "unsettled_reason"]


@dataclass(frozen=True)
class GroundedReading:
    """The chain reading the episode goes on with (``segmentation``: a ``ChainSegmentation``), its grounding
    (``skills.grounding.ChainGrounding``), and, when the runner-up replaced the best chain, what was revised."""

    segmentation: Any
    grounding: Any
    revised: dict[str, Any] | None = None


def unsettled_reason(grounding: Any) -> str:
    """Every unsettled argument of a chain grounding as one line ("" when the video settles them all)."""
    why = [
        f"task {i} ({t.task}): {arg} not settled: {reason}"
        for i, t in enumerate(grounding.tasks)
        for arg, reason in t.unsettled.items()
    ]
    if not why and not grounding.settled:
        return "the video does not settle the chain"
    return "; ".join(why)


def ground_reading(
    frames: Any, features: np.ndarray, seg: Any, segmenter: Any, median_window: int, name: str
) -> GroundedReading:
    """Ground ``seg``'s chain on ``frames``; if the video shows nothing of an argument of it (and leaves no
    other argument open), ground the decoder's runner-up chain as given and take it when the video settles all of
    its arguments; else, with one task contradicted, the one chain with another task in its place that the video
    settles (see the module docstring).

    Raises:
        ValueError: the video's instances cannot be read at all (from ``skills.grounding.ground_chain``).
    """
    from skills.grounding import ground_chain

    grounding = ground_chain(frames, list(seg.tasks), seg.spans, seg.frame_labels)
    why = unsettled_reason(grounding)
    open_choice = any(t.unsettled and not t.contradicted for t in grounding.tasks)
    if not why or open_choice:
        return GroundedReading(seg, grounding)
    if seg.runner_up is not None:
        got = _settled_reading(frames, features, tuple(seg.runner_up), segmenter, median_window, name)
        if got is not None:
            return GroundedReading(*got, _revision(seg, got[0], why, "the runner-up"))
    bad = [i for i, t in enumerate(grounding.tasks) if t.unsettled]
    if len(bad) != 1:
        return GroundedReading(seg, grounding)
    i = bad[0]
    settling = []
    for task in TASK_NAMES:
        chain = (*seg.tasks[:i], task, *seg.tasks[i + 1 :])
        if task == seg.tasks[i] or (seg.runner_up is not None and chain == tuple(seg.runner_up)):
            continue
        got = _settled_reading(frames, features, chain, segmenter, median_window, name)
        if got is not None:
            settling.append(got)
    if len(settling) != 1:
        return GroundedReading(seg, grounding)
    ((other, second),) = settling
    return GroundedReading(other, second, _revision(seg, other, why, f"the one chain with task {i} re-read"))


def _settled_reading(
    frames: Any, features: np.ndarray, chain: tuple[str, ...], segmenter: Any, median_window: int, name: str
) -> tuple[Any, Any] | None:
    """``chain`` read as given and grounded, if it fits the video and the video settles all its arguments."""
    from skills.grounding import ground_chain

    try:
        other = segmenter.segment_given_chain(features, chain, median_window, name)
    except ValueError:  # the chain does not fit the video as given
        return None
    second = ground_chain(frames, list(other.tasks), other.spans, other.frame_labels)
    return None if unsettled_reason(second) else (other, second)


def _revision(seg: Any, other: Any, why: str, which: str) -> dict[str, Any]:
    return {
        "best": list(seg.tasks),
        "taken": list(other.tasks),
        "why": f"the video does not settle the best chain ({why}); it settles every argument of {which}",
        "best_margin_per_frame": float(seg.margin_per_frame),
    }
