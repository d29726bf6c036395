"""The command-line options of the commands that run the video-to-execution pipeline
(:mod:`robosubtask.pipeline`) or read a user's video, and their conversion to the pipeline's keywords."""

from __future__ import annotations

from typing import Any


def add_variation_options(parser: Any) -> None:
    """``--variation`` (the simulated human's profile) and ``--scene-variation`` (the robot's scene) for the
    commands that run a :class:`Pipeline` (``run``, ``benchmark``)."""
    parser.add_argument(
        "--variation",
        default="default",
        help="the simulated human's variation profile: default, heldout (outside the training ranges) or a JSON file",
    )
    parser.add_argument(
        "--scene-variation",
        action="store_true",
        help="the robot's scene varies too (light, table finish, clutter) for both plan and video runs",
    )


def add_video_options(parser: Any) -> None:
    """``--max-minutes`` and ``--allow-partial`` for the commands that read a user's video."""
    parser.add_argument(
        "--max-minutes",
        type=float,
        default=None,
        help="refuse a video longer than this, before any work (default: 10, "
        "segmenter.extract.video.DEFAULT_MAX_SECONDS)",
    )
    parser.add_argument(
        "--allow-partial",
        action="store_true",
        help="read a cut-off video (fewer frames than its container declares) up to where it stops; the "
        "report says partial",
    )


def video_limits(args: Any) -> dict[str, Any]:
    """The ``video_features`` keywords (``max_seconds``, ``allow_partial``) of :func:`add_video_options`'s
    options; a limit not given is left to the reader's default.

    Raises:
        ValueError: for a limit that is not positive.
    """
    out: dict[str, Any] = {"allow_partial": bool(getattr(args, "allow_partial", False))}
    minutes = getattr(args, "max_minutes", None)
    if minutes is not None:
        if not minutes > 0:
            raise ValueError(f"--max-minutes must be > 0, got {minutes}")
        out["max_seconds"] = 60.0 * minutes
    return out


def add_chain_checkpoint_argument(parser: Any) -> None:
    """``--chain-checkpoint``: the segmenter that reads chain videos (:func:`chain_checkpoint_of`)."""
    parser.add_argument(
        "--chain-checkpoint",
        default=None,
        help="segmenter checkpoint that reads chain videos (default: --checkpoint if given, else the shipped one)",
    )


def chain_checkpoint_of(args: Any) -> str:
    """The chain reader's checkpoint: ``--chain-checkpoint``, else ``--checkpoint``, else the shipped one."""
    from segmenter.shipped import default_checkpoint

    return str(args.chain_checkpoint or args.checkpoint or default_checkpoint())
