"""The sub-task vocabulary and the four task grammars (the paper's table of sub-task sequences).

This module is pure Python (no MuJoCo), so every layer can use it as the one source of truth.
"""

from __future__ import annotations

from typing import Final

#: Canonical sub-task labels, in the index order used for datasets (``mapping.txt``).
SUBTASKS: Final[tuple[str, ...]] = ("reach", "pick", "move", "pour", "place", "give", "wipe", "retract")

#: Alternative names accepted on input (the authors' release calls retract "Withdraw" and pour "Tilt").
ALIASES: Final[dict[str, str]] = {
    "withdraw": "retract",
    "tilt": "pour",
    "grasp": "pick",
    "approach": "reach",
    "transport": "move",
    "handover": "give",
    "hand_over": "give",
    "clean": "wipe",
}

#: Task name -> its sub-task sequence.
TASK_SEQUENCES: Final[dict[str, tuple[str, ...]]] = {
    "pick_place": ("reach", "pick", "move", "place", "retract"),
    "pick_pour": ("reach", "pick", "move", "pour", "move", "place", "retract"),
    "cleaning": ("reach", "wipe", "retract"),
    "pick_give": ("reach", "pick", "give", "retract"),
}

TASK_NAMES: Final[tuple[str, ...]] = tuple(TASK_SEQUENCES)


def canonical_label(name: str) -> str:
    """Return the canonical sub-task name for ``name`` (case-insensitive, aliases accepted).

    Raises:
        ValueError: if ``name`` is not a known sub-task or alias.
    """
    key = name.strip().lower().replace("-", "_").replace(" ", "_")
    key = ALIASES.get(key, key)
    if key not in SUBTASKS:
        raise ValueError(
            f"unknown sub-task label {name!r}; known: {', '.join(SUBTASKS)} (aliases: {', '.join(ALIASES)})"
        )
    return key


def allowed_transitions() -> set[tuple[str, str]]:
    """All (previous, next) label pairs that occur in some task grammar, self-transitions included."""
    pairs: set[tuple[str, str]] = {(s, s) for s in SUBTASKS}
    for seq in TASK_SEQUENCES.values():
        pairs.update(zip(seq[:-1], seq[1:]))
    return pairs
