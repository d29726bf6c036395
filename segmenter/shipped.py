"""What ships inside the package: the segmenter checkpoint (used when a command gets no ``--checkpoint``)
and the frame encoder of the ``cnn`` feature extractor.

The checkpoint is produced by the project's own recipe (``robosubtask make-checkpoint``: generate + features +
train; docs/segmenter.md gives the commands, sizes and time) and records that recipe, the project version and
the feature extractor it expects, so loading it with another extractor is a clear error. The encoder is
produced by ``robosubtask train-encoder`` on the recipe's training split and records its settings.
"""

from __future__ import annotations

from pathlib import Path

__all__ = ["DEFAULT_CHECKPOINT", "DEFAULT_ENCODER", "default_checkpoint", "default_encoder"]

#: Where the shipped checkpoint lives (package data of ``segmenter``). One checkpoint reads single-task and chain
#: videos alike: the recipe with chain demonstrations beside the single tasks (``make-checkpoint --per-task 20
#: --chains-per-length 8 --train-seed 1 --budget-minutes 25``, docs/benchmarks.md "chain.pt retrained on the
#: current chain layouts" and "One shipped checkpoint"): from-video single tasks 50/50 per task (default profile),
#: 49, 49, 48, 50 of 50 (heldout); chains on chval2 12/12 (the single-task recipe's: 4/12).
DEFAULT_CHECKPOINT = Path(__file__).resolve().parent / "weights" / "default.pt"
#: The frame encoder of the ``cnn`` extractor (package data too; ``robosubtask train-encoder`` made it).
DEFAULT_ENCODER = Path(__file__).resolve().parent / "weights" / "encoder.pt"


def _packaged(path: Path, what: str, remedy: str) -> Path:
    """``path`` if the installed package has it, else FileNotFoundError naming ``what`` and the ``remedy``."""
    if not path.is_file():
        raise FileNotFoundError(f"the shipped {what} is missing ({path}); {remedy}")
    return path


def default_checkpoint() -> Path:
    """Path of the shipped checkpoint.

    Raises:
        FileNotFoundError: if the installed package lacks it (a source tree without ``segmenter/weights``).
    """
    return _packaged(
        DEFAULT_CHECKPOINT,
        "segmenter checkpoint",
        "pass --checkpoint, or rebuild it with `robosubtask make-checkpoint --per-task 20 --chains-per-length 8 "
        "--train-seed 1 --out segmenter/weights/default.pt`",
    )


def default_encoder() -> Path:
    """Path of the shipped frame encoder (the ``cnn`` extractor's weights).

    Raises:
        FileNotFoundError: if the installed package lacks it.
    """
    return _packaged(
        DEFAULT_ENCODER,
        "frame encoder",
        "pass weights=, or train one with `robosubtask train-encoder --data DATA --out segmenter/weights/encoder.pt`",
    )
