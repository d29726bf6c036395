"""The segmenter checkpoint that ships inside the package, used when a command gets no ``--checkpoint``.

It is produced by the project's own recipe (``robosubtask make-checkpoint``: generate + features + train;
docs/segmenter.md gives the commands, sizes and time) and records that recipe, the project version and the
feature extractor it expects, so loading it with another extractor is a clear error.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["DEFAULT_CHECKPOINT", "default_checkpoint"]

#: Where the shipped checkpoint lives (package data of ``segmenter``).
DEFAULT_CHECKPOINT = Path(__file__).resolve().parent / "weights" / "default.pt"


def default_checkpoint() -> Path:
    """Path of the shipped checkpoint.

    Raises:
        FileNotFoundError: if the installed package lacks it (a source tree without ``segmenter/weights``).
    """
    if not DEFAULT_CHECKPOINT.is_file():
        raise FileNotFoundError(
            f"the shipped segmenter checkpoint is missing ({DEFAULT_CHECKPOINT}); pass --checkpoint, or "
            "rebuild it with `robosubtask make-checkpoint --out segmenter/weights/default.pt`"
        )
    return DEFAULT_CHECKPOINT
