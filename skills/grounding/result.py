"""What grounding a chain returns: per task, the instance each argument names, the evidence (a frame and an
image position) it was read from, and the arguments the video does not settle, with the reason."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

__all__ = ["NOTHING_SEEN", "ChainGrounding", "Evidence", "TaskGrounding"]

#: An unsettled argument's reason starts with this when the video shows nothing of what the task needs (no
#: candidate left its place, no coaster was covered, no patch lost its spots, none seen at all); a choice the
#: video leaves open names its candidates instead ("several candidates ...", "2 candidates of the colour ...").
NOTHING_SEEN = "no "


@dataclass
class Evidence:
    """Where a grounding was read: ``frame`` (index in the video), ``xy`` (image pixels at the frames' own
    size) and ``table_xy`` (the same point in the table's image extent, 0-1 across and down; ``None`` where the
    table was not found)."""

    frame: int
    xy: tuple[float, float]
    table_xy: tuple[float, float] | None = None

    def to_dict(self) -> dict[str, Any]:
        return {
            "frame": int(self.frame),
            "xy": [round(float(v), 2) for v in self.xy],
            "table_xy": None if self.table_xy is None else [round(float(v), 4) for v in self.table_xy],
        }


@dataclass
class TaskGrounding:
    """One task's grounding: ``args`` (argument -> instance, ``None`` where unsettled), ``evidence`` per settled
    argument, ``unsettled`` (argument -> why the video does not settle it)."""

    task: str
    args: dict[str, str | None]
    evidence: dict[str, Evidence] = field(default_factory=dict)
    unsettled: dict[str, str] = field(default_factory=dict)

    @property
    def settled(self) -> bool:
        return not self.unsettled and all(v is not None for v in self.args.values())

    @property
    def contradicted(self) -> bool:
        """Every unsettled argument is one the video shows nothing of (:data:`NOTHING_SEEN`): the frames speak
        against this task rather than leave a choice between instances open."""
        return bool(self.unsettled) and all(r.startswith(NOTHING_SEEN) for r in self.unsettled.values())

    def to_dict(self) -> dict[str, Any]:
        return {
            "task": self.task,
            "args": dict(self.args),
            "evidence": {k: e.to_dict() for k, e in self.evidence.items()},
            "unsettled": dict(self.unsettled),
            "settled": self.settled,
        }


@dataclass
class ChainGrounding:
    """Every task's grounding and the CPU ``seconds`` it took."""

    tasks: list[TaskGrounding]
    seconds: float

    @property
    def settled(self) -> bool:
        return all(t.settled for t in self.tasks)

    def chain_data(self) -> list[dict[str, str]]:
        """The chain as :func:`robosubtask_env.chain.parse_chain` reads it.

        Raises:
            ValueError: an argument is unsettled (naming the task, the argument and why).
        """
        out = []
        for i, t in enumerate(self.tasks):
            missing = {a: t.unsettled.get(a, "no instance") for a, v in t.args.items() if v is None}
            if missing:
                why = "; ".join(f"{a}: {r}" for a, r in missing.items())
                raise ValueError(f"task {i} ({t.task}) is not settled by the video: {why}")
            out.append({"task": t.task, **{a: str(v) for a, v in t.args.items()}})
        return out

    def to_dict(self) -> dict[str, Any]:
        return {
            "tasks": [t.to_dict() for t in self.tasks],
            "settled": self.settled,
            "seconds": round(float(self.seconds), 4),
        }
