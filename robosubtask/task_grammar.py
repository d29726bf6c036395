"""The project's task grammar as the segmenter's checkpoints hold it.

The segmenter (pure PyTorch) knows nothing of tasks; this module joins it to :mod:`robosubtask_env.subtasks`:
a dataset's label names are mapped through ``canonical_label``, the allowed transitions become the
forbidden-transition mask a model trains with, and the task sequences and minimum durations become the fields
grammar decoding reads from a checkpoint.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["decoding_payload", "grammar_mask", "grammar_sequences", "load_splits", "with_grammar"]


def grammar_mask(classes: list[str]):
    """Forbidden-transition mask over the dataset's ``classes`` from the project's task grammar.

    Labels outside the sub-task vocabulary (e.g. ``background``) may follow and precede anything.
    """
    import numpy as np

    from robosubtask_env.subtasks import allowed_transitions, canonical_label
    from segmenter.grammar import transition_mask

    canon: dict[str, str | None] = {}
    for c in classes:
        try:
            canon[c] = canonical_label(c)
        except ValueError:
            canon[c] = None
    allowed_canon = allowed_transitions()
    pairs = [
        (a, b)
        for a in classes
        for b in classes
        if canon[a] is None or canon[b] is None or (canon[a], canon[b]) in allowed_canon
    ]
    return transition_mask(classes, pairs).astype(np.float32)


def grammar_sequences(classes: list[str]) -> dict[str, list[int]]:
    """Task -> class indices (into the dataset's ``classes``) of its sub-task sequence, for grammar decoding.

    Class names are matched through ``canonical_label`` (so Withdraw/Tilt work); a task with a sub-task
    that no class names is left out.

    Raises:
        ValueError: if no task's sequence can be spelled with ``classes``.
    """
    from robosubtask_env.subtasks import TASK_SEQUENCES, canonical_label

    index: dict[str, int] = {}
    for i, c in enumerate(classes):
        try:
            index.setdefault(canonical_label(c), i)
        except ValueError:
            continue
    out = {
        task: [index[s] for s in seq] for task, seq in TASK_SEQUENCES.items() if all(s in index for s in seq)
    }
    if not out:
        raise ValueError(f"labels {classes} spell no task sequence of {', '.join(TASK_SEQUENCES)}")
    return out


def decoding_payload(classes: list[str], train) -> dict:
    """Checkpoint fields for grammar decoding: the task sequences and per-class minimum durations (frames)."""
    from segmenter.decode import min_durations_from_labels

    durations = min_durations_from_labels([v.labels for v in train], len(classes))
    return {"task_sequences": grammar_sequences(classes), "min_durations": [int(d) for d in durations]}


def with_grammar(seg):
    """A loaded Segmenter with the project's task sequences (checkpoints from before they were stored)."""
    if seg.task_sequences is None:
        seg.set_task_sequences(grammar_sequences(seg.classes))
    return seg


def load_splits(data: str, split_id: int, seed: int):
    """Train and validation videos (validation from ``val`` if present, else held out of ``train``)."""
    from segmenter.batching import hold_out
    from segmenter.data import has_split, load_split, read_mapping

    classes = read_mapping(Path(data) / "mapping.txt")
    train = load_split(data, "train", classes, split_id)
    if has_split(data, "val", split_id):
        val = load_split(data, "val", classes, split_id)
    else:
        train, val = hold_out(train, 0.15, seed)
    return classes, train, val
