"""Sub-task plans: from frame-level (or step-level) labels to a validated task plan.

Pipeline of :func:`make_plan`:

1. each label is made canonical (case-insensitive, aliases such as withdraw -> retract, tilt -> pour);
2. an optional median filter of odd width ``k`` smooths the frame labels; for categorical labels it keeps,
   in each window (shrunk at the ends), the most frequent label; on a tie the centre frame's own label if
   it is among the most frequent, else the earliest of them (for ``k = 3`` this equals a median over any
   ordering of the labels whenever two of the three agree);
3. runs of the same label collapse into one step (a :class:`Segment` remembers its frames);
4. the steps are checked against the task grammars of :data:`robosubtask_env.subtasks.TASK_SEQUENCES`: the
   given task, or the one task whose sequence they spell out.

Any violation raises :class:`PlanError` naming the first offending label or transition and, for labels that
come from frames, its frame index; nothing downstream should run then.
"""

from __future__ import annotations

import os
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass
from numbers import Integral
from pathlib import Path
from typing import Any

from robosubtask_env.subtasks import TASK_SEQUENCES, allowed_transitions, canonical_label

__all__ = [
    "Plan",
    "PlanError",
    "Segment",
    "canonical_labels",
    "chain_plan",
    "canonical_task",
    "collapse",
    "make_plan",
    "median_filter",
    "plan_from_file",
    "read_labels",
    "validate_steps",
]


class PlanError(ValueError):
    """An invalid plan; ``frame`` is the index of the offending label's first frame when known."""

    def __init__(self, message: str, frame: int | None = None, label: str | None = None) -> None:
        super().__init__(message)
        self.frame = frame
        self.label = label


@dataclass(frozen=True)
class Segment:
    """One step of a plan: its canonical label and its frames ``[start, end)`` in the input labels."""

    label: str
    start: int
    end: int

    @property
    def n_frames(self) -> int:
        return self.end - self.start


@dataclass(frozen=True)
class Plan:
    """A validated plan: the task name, its steps (canonical labels) and where each step came from.

    A chain's plan (:func:`chain_plan`) has task ``"chain"`` and ``chain`` set: the validated
    :class:`~robosubtask_env.chain.Chain` whose tasks' sequences the steps concatenate.
    """

    task: str
    steps: tuple[str, ...]
    segments: tuple[Segment, ...]
    chain: Any = None

    def to_dict(self) -> dict[str, Any]:
        """``{"task": ..., "steps": [...], "segments": [{"label", "start", "end"}, ...]}`` (JSON-ready), plus
        ``"chain": [...]`` (the chain's data) for a chain's plan."""
        out: dict[str, Any] = {
            "task": self.task,
            "steps": list(self.steps),
            "segments": [{"label": s.label, "start": s.start, "end": s.end} for s in self.segments],
        }
        if self.chain is not None:
            out["chain"] = self.chain.as_data()
        return out


def canonical_task(name: str) -> str:
    """Canonical task name (case-insensitive; ``-``, spaces and ``&`` read as ``_``), or a PlanError."""
    key = str(name).strip().lower().replace("&", "_").replace("-", "_").replace(" ", "_")
    while "__" in key:
        key = key.replace("__", "_")
    if key not in TASK_SEQUENCES:
        raise PlanError(f"unknown task {name!r}; known tasks: {', '.join(TASK_SEQUENCES)}")
    return key


def canonical_labels(labels: Sequence[str], from_frames: bool = True) -> list[str]:
    """Canonical names of ``labels``; a PlanError names the first unknown label and its frame (or step)."""
    unit = "frame" if from_frames else "step"
    out: list[str] = []
    for i, label in enumerate(labels):
        frame = i if from_frames else None
        if not isinstance(label, str):
            raise PlanError(f"{unit} {i}: label is not a string: {label!r}", frame=frame)
        try:
            out.append(canonical_label(label))
        except ValueError as exc:
            raise PlanError(f"{unit} {i}: {exc}", frame=frame, label=label) from None
    return out


def median_filter(labels: Sequence[str], width: int) -> list[str]:
    """Categorical median (majority) filter of odd ``width`` over labels; ``width = 1`` is a no-op."""
    if isinstance(width, bool) or not isinstance(width, Integral) or width < 1 or width % 2 == 0:
        raise ValueError(f"median filter width must be a positive odd integer, got {width!r}")
    half = int(width) // 2
    out: list[str] = []
    for i, centre in enumerate(labels):
        window = Counter(labels[max(0, i - half) : i + half + 1])
        best = max(window.values())
        out.append(
            centre if window[centre] == best else next(x for x, c in window.most_common() if c == best)
        )
    return out


def collapse(labels: Sequence[str]) -> list[Segment]:
    """Merge runs of equal labels into segments (frame indices refer to ``labels``)."""
    segments: list[Segment] = []
    start = 0
    for i in range(1, len(labels) + 1):
        if i == len(labels) or labels[i] != labels[start]:
            segments.append(Segment(labels[start], start, i))
            start = i
    return segments


def _where(segment: Segment, from_frames: bool, index: int) -> str:
    return f"frame {segment.start}" if from_frames else f"step {index}"


def validate_steps(segments: Sequence[Segment], task: str | None = None, from_frames: bool = True) -> str:
    """Check collapsed steps against the task grammars; return the (given or inferred) task name.

    Raises:
        PlanError: on an empty plan, a transition that no task allows, a mismatch with the given task,
            or a sequence that spells out no task; the message names the first offending step.
    """
    if not segments:
        raise PlanError("the plan has no labels")
    steps = tuple(s.label for s in segments)
    candidates = [canonical_task(task)] if task is not None else list(TASK_SEQUENCES)
    for name in candidates:
        if TASK_SEQUENCES[name] == steps:
            return name

    def matched(name: str) -> int:
        seq = TASK_SEQUENCES[name]
        n = 0
        while n < min(len(seq), len(steps)) and seq[n] == steps[n]:
            n += 1
        return n

    best = max(candidates, key=matched)  # the task the plan follows longest; ties keep grammar order
    n, seq = matched(best), TASK_SEQUENCES[best]
    if 0 < n < len(steps) and (steps[n - 1], steps[n]) not in allowed_transitions():
        cur = segments[n]  # the first divergence is a transition that no grammar allows at all
        raise PlanError(
            f"impossible transition {steps[n - 1]} -> {cur.label} at {_where(cur, from_frames, n)}",
            frame=cur.start if from_frames else None,
            label=cur.label,
        )
    scope = f"task {best}" if task is not None else f"any task (closest: {best})"
    if n == len(steps):  # a strict prefix of the grammar
        last = segments[-1]
        raise PlanError(
            f"incomplete plan for {scope}: it ends after {last.label} ({_where(last, from_frames, n - 1)}) "
            f"but {best} continues with {seq[n]}",
            frame=last.start if from_frames else None,
            label=last.label,
        )
    seg = segments[n]
    if n == len(seq):
        raise PlanError(
            f"plan does not match {scope}: extra step {seg.label} at {_where(seg, from_frames, n)} after "
            f"the final {seq[-1]}",
            frame=seg.start if from_frames else None,
            label=seg.label,
        )
    if n == 0:
        raise PlanError(
            f"plan does not match {scope}: it starts with {seg.label} ({_where(seg, from_frames, 0)}), "
            f"expected {seq[0]}",
            frame=seg.start if from_frames else None,
            label=seg.label,
        )
    raise PlanError(
        f"plan does not match {scope}: transition {steps[n - 1]} -> {seg.label} at "
        f"{_where(seg, from_frames, n)}, expected {steps[n - 1]} -> {seq[n]}",
        frame=seg.start if from_frames else None,
        label=seg.label,
    )


def make_plan(
    labels: Sequence[str], task: str | None = None, median: int | None = None, from_frames: bool = True
) -> Plan:
    """Turn frame-level (or step-level) labels into a validated :class:`Plan`.

    Args:
        labels: one label per frame (repetitions allowed) or one per step; any case, aliases accepted.
        task: the expected task (``pick_place``, ``pick_pour``, ``pick_give``, ``cleaning``) or ``None`` to
            infer it from the steps.
        median: odd width of the median filter applied before collapsing; ``None`` or 1 for none.
        from_frames: whether positions in ``labels`` are frame indices (used in error messages).

    Raises:
        PlanError: unknown label, impossible transition, task mismatch or unknown task (first offender).
        ValueError: an invalid median width.
    """
    if isinstance(labels, str):
        raise PlanError("labels must be a sequence of label strings, not one string")
    names = canonical_labels(list(labels), from_frames)
    if task is not None:
        task = canonical_task(task)
    if median is not None:
        names = median_filter(names, median)
    segments = collapse(names)
    found = validate_steps(segments, task, from_frames)
    return Plan(found, tuple(s.label for s in segments), tuple(segments))


def read_labels(path: str | os.PathLike[str]) -> list[str]:
    """Read an MS-TCN groundTruth-style file: one label per line (frame ``i`` is line ``i + 1``).

    Blank lines at the end are ignored; a blank line between labels is a PlanError naming its line.
    """
    source = Path(path)
    if not source.exists():
        raise FileNotFoundError(f"labels file not found: {source}")
    if not source.is_file():
        raise FileNotFoundError(f"labels path is not a file: {source}")
    try:
        lines = [line.strip() for line in source.read_text(encoding="utf-8").splitlines()]
    except UnicodeDecodeError as exc:
        raise PlanError(f"{source} is not a UTF-8 text file: {exc}") from None
    while lines and not lines[-1]:
        lines.pop()
    for i, line in enumerate(lines):
        if not line:
            raise PlanError(f"{source}: empty label on line {i + 1} (frame {i})", frame=i)
    return lines


def plan_from_file(path: str | os.PathLike[str], task: str | None = None, median: int | None = None) -> Plan:
    """:func:`read_labels` then :func:`make_plan` on the frame labels."""
    labels = read_labels(path)
    if not labels:
        raise PlanError(f"{path}: the labels file is empty")
    return make_plan(labels, task=task, median=median, from_frames=True)


def chain_plan(chain: Any, steps: Sequence[str] | None = None, scene: Any = None) -> Plan:
    """The plan of a task chain: its tasks' sub-task sequences concatenated, each step bound to the chain's
    instances when the chain env runs it.

    Args:
        chain: a :class:`~robosubtask_env.chain.Chain`, its data (a list of ``{"task": ..., <argument>:
            <instance>}`` or ``"name(arg, ...)"`` strings) or one ``;``-separated string.
        steps: labels (one per step, any case, aliases accepted) that must spell out the chain's sequence;
            ``None``: the chain's own sequence.
        scene: the scene spec whose instances the chain names (default: the chain scene).

    Raises:
        PlanError: an invalid chain (unknown task or instance, an argument of the wrong kind, 0 or 5 tasks:
            the chain's own message) or steps that differ from the chain's sequence (the first such step and
            the task it belongs to).
    """
    from robosubtask_env.chain import ChainError, parse_chain

    if scene is None:
        from robosubtask_env.tasks import CHAIN_SCENE as scene
    try:
        parsed = parse_chain(chain, scene)
    except ChainError as exc:
        raise PlanError(f"invalid chain: {exc}") from None
    labels = parsed.labels
    if steps is not None:
        if isinstance(steps, str):
            raise PlanError("steps must be a sequence of label strings, not one string")
        given = canonical_labels(list(steps), from_frames=False)
        owner = [i for i, t in enumerate(parsed.tasks) for _ in TASK_SEQUENCES[t.task]]
        for i in range(max(len(given), len(labels))):
            want = labels[i] if i < len(labels) else None
            got = given[i] if i < len(given) else None
            if want != got:
                where = (
                    f"task {owner[i]} ({parsed.tasks[owner[i]]})" if i < len(labels) else "the chain's end"
                )
                raise PlanError(
                    f"step {i}: the chain's plan has {want or 'no further step'} here ({where}), "
                    f"the steps give {got or 'nothing'}",
                    label=got,
                )
    segments = tuple(Segment(label, i, i + 1) for i, label in enumerate(labels))
    return Plan("chain", labels, segments, parsed)
