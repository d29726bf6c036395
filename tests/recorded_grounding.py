"""Recorded chain demonstrations for grounding tests: the frames a fixture under ``fixtures/grounding`` kept
(``fixtures/grounding/make.py`` writes them), read like a video, and the chain grounded on them."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from skills.grounding import ground_chain

FIXTURES = Path(__file__).parent / "fixtures" / "grounding"


class _Recorded:
    """The frames a fixture kept, by their index in the video (any other index is an error)."""

    def __init__(self, path: Path) -> None:
        data = np.load(path)
        self.meta = json.loads(str(data["meta"]))
        self.kept = {int(k): f for k, f in zip(data["index"], data["frames"], strict=True)}

    def __len__(self) -> int:
        return int(self.meta["frames"])

    def __getitem__(self, k: int) -> np.ndarray:
        if int(k) not in self.kept:
            raise IndexError(f"frame {k} is not in the fixture")
        return self.kept[int(k)]

    def labels(self) -> list[str]:
        return [lab for lab, n in self.meta["labels"] for _ in range(n)]


def ground_fixture(name: str):
    """(the fixture's recorded tasks, ``ground_chain`` on its frames, labels and spans)."""
    rec = _Recorded(FIXTURES / f"{name}.npz")
    tasks = rec.meta["tasks"]
    got = ground_chain(rec, [t["task"] for t in tasks], [tuple(t["span"]) for t in tasks], rec.labels())
    return tasks, got
