"""A chain video's chain file: its tasks with their instance arguments and frame spans, and the video's fps.

``chains/<id>.json`` beside ``videos/<id>.mp4`` and ``groundTruth/<id>.txt`` (the MS-TCN layout is unchanged)::

    {"id": "chain2_0003", "fps": 30.0, "frames": 1012,
     "chain": "pick_pour(green_bottle, red_cup, blue_coaster); cleaning(dirt_left)",
     "tasks": [{"task": "pick_pour", "args": {"source": "green_bottle", "target": "red_cup",
                                               "place": "blue_coaster"}, "span": [0, 655]},
               {"task": "cleaning", "args": {"patch": "dirt_left"}, "span": [655, 1012]}]}

A span is ``[start, end)`` in frames; the spans tile the video and each task's frames carry exactly its
sub-task sequence (:func:`task_spans` derives them from the labels: the tasks' sequences concatenated have no
label twice in a row, so each run of equal labels is one step of the chain). An augmented copy's file adds
``copy_of`` (the original's id) and ``mirrored`` (a left-right flipped image: instances keep their colours,
but the patch called ``dirt_left`` is then seen on the right).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from robosubtask_env.chain import Chain, ChainError, parse_chain
from robosubtask_env.subtasks import TASK_SEQUENCES
from robosubtask_env.task import TaskSpec
from robosubtask_io import write_text

#: The folder of a dataset that holds the chain files.
CHAINS_FOLDER = "chains"


def task_spans(labels: Sequence[str], chain: Chain) -> list[tuple[int, int]]:
    """Each task's frame span ``[start, end)`` in a video labelled ``labels``.

    Raises:
        ValueError: the labels' runs are not the chain's sub-task sequence.
    """
    starts = [0] + [k for k in range(1, len(labels)) if labels[k] != labels[k - 1]]
    runs = tuple(labels[k] for k in starts)
    if runs != chain.labels:
        raise ValueError(f"the labels run {list(runs)}, not the chain's sequence {list(chain.labels)}")
    bounds = [*starts, len(labels)]
    spans, step = [], 0
    for t in chain.tasks:
        n = len(TASK_SEQUENCES[t.task])
        spans.append((bounds[step], bounds[step + n]))
        step += n
    return spans


def chain_record(
    vid: str, chain: Chain, spans: Sequence[tuple[int, int]], fps: float, **extra: Any
) -> dict[str, Any]:
    """The JSON-able chain file of video ``vid`` (``extra`` keys are added as they are)."""
    return {
        "id": vid,
        "fps": float(fps),
        "frames": int(spans[-1][1]) if spans else 0,
        "chain": str(chain),
        "tasks": [
            {"task": t.task, "args": dict(t.args), "span": [int(a), int(b)]}
            for t, (a, b) in zip(chain.tasks, spans, strict=True)
        ],
        **extra,
    }


def write_chain_file(path: Path, record: dict[str, Any]) -> None:
    """Write a chain file atomically (a temporary name, then renamed)."""
    write_text(Path(path), json.dumps(record, indent=1) + "\n")


@dataclass(frozen=True)
class ChainFile:
    """A chain file read back: its validated chain, the spans, the fps and the raw record."""

    chain: Chain
    spans: tuple[tuple[int, int], ...]
    fps: float
    record: dict[str, Any]


def read_chain_file(path: Path, spec: TaskSpec) -> ChainFile:
    """Read and check a chain file against the scene ``spec`` (its instances).

    Raises:
        ValueError: not JSON, a missing key, spans that do not tile the frames, or a chain
            :func:`~robosubtask_env.chain.parse_chain` refuses (an unknown instance, ...); the message names the
            file.
    """
    path = Path(path)
    try:
        record = json.loads(path.read_text(encoding="utf-8"))
        tasks = record["tasks"]
        chain = parse_chain([{"task": t["task"], **t["args"]} for t in tasks], spec)
        spans = tuple((int(t["span"][0]), int(t["span"][1])) for t in tasks)
        fps = float(record["fps"])
    except json.JSONDecodeError as exc:
        raise ValueError(f"chain file {path} is not valid JSON: {exc}") from None
    except ChainError as exc:
        raise ValueError(f"chain file {path}: {exc}") from None
    except (KeyError, TypeError, IndexError) as exc:
        raise ValueError(f"chain file {path}: missing or malformed {exc}") from None
    ends = [0, *(b for _, b in spans)]
    if any(a != ends[i] or b <= a for i, (a, b) in enumerate(spans)):
        raise ValueError(f"chain file {path}: spans {list(spans)} do not tile the video from frame 0")
    return ChainFile(chain, spans, fps, record)
