"""The grounding stage of a chain episode: each task's instances read from the demonstration's frames, checked
against the decoder's runner-up chain.

The segmenter ranks chains by how well their sub-task labels fit the frames; the grounding then asks the frames
what each task did (which instance left its place, which coaster was covered, which patch lost its spots). When
the video speaks against the best chain (it shows nothing of an argument: the reading says "pick & place"
where no object left its place, :attr:`skills.grounding.TaskGrounding.contradicted`), the runner-up chain is
read as given (:meth:`segmenter.inference.Segmenter.segment_given_chain`) and grounded too; if the video settles
every one of its arguments, it is taken instead, and the report says so (``reading_revised``: both chains and
why). Otherwise the best chain's unsettled arguments are the failure, as before. Nothing is guessed: a revision
is only ever to a chain the video fully settles, and a choice the video leaves open (two candidates of one
colour, several that moved) is no reason to revise (measured on 43 chain videos: docs/benchmarks.md, "The
runner-up check").
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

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
    other argument open) and the decoder has a runner-up chain, ground that one as given and take it when the
    video settles all of its arguments.

    Raises:
        ValueError: the video's instances cannot be read at all (from ``skills.grounding.ground_chain``).
    """
    from skills.grounding import ground_chain

    grounding = ground_chain(frames, list(seg.tasks), seg.spans, seg.frame_labels)
    why = unsettled_reason(grounding)
    open_choice = any(t.unsettled and not t.contradicted for t in grounding.tasks)
    if not why or open_choice or seg.runner_up is None:
        return GroundedReading(seg, grounding)
    try:
        other = segmenter.segment_given_chain(features, tuple(seg.runner_up), median_window, name)
    except ValueError:  # the runner-up does not fit the video as given: keep the best reading's failure
        return GroundedReading(seg, grounding)
    second = ground_chain(frames, list(other.tasks), other.spans, other.frame_labels)
    if unsettled_reason(second):
        return GroundedReading(seg, grounding)
    revised = {
        "best": list(seg.tasks),
        "taken": list(other.tasks),
        "why": f"the video does not settle the best chain ({why}); it settles every argument of the runner-up",
        "best_margin_per_frame": float(seg.margin_per_frame),
    }
    return GroundedReading(other, second, revised)
