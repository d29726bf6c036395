"""What every benchmark episode's worker process shares: the loaded segmenter and skill library, the
pipeline built on them, and the jobs of a benchmark (``benchmark``, ``benchmark --chain``)."""

from __future__ import annotations

import argparse
from typing import Any

#: Per worker process: the loaded segmenter and skill library, keyed by checkpoint path.
_CACHE: dict[str, Any] = {}


def worker_tools(checkpoint: str | None) -> tuple[Any, Any]:
    """(segmenter, skill library) of ``checkpoint``, loaded once per process (one torch thread)."""
    key = str(checkpoint)
    if key not in _CACHE:
        import torch

        from segmenter.inference import Segmenter
        from skills.library import default_library

        torch.set_num_threads(1)  # one core per episode, and the same arithmetic for any worker count
        _CACHE[key] = (Segmenter.from_checkpoint(checkpoint), default_library())
    return _CACHE[key]


def bench_pipeline(
    checkpoint: str | None, perception: str, retry: bool, profile: str, scene_variation: bool
) -> Any:
    """The worker's :class:`robosubtask.Pipeline` on its cached segmenter and skill library."""
    from robosubtask.pipeline import Pipeline

    segmenter, library = worker_tools(checkpoint)
    return Pipeline(
        segmenter,
        library,
        perception=perception,
        retry=retry,
        demo_variation=profile,
        scene_variation=scene_variation,
    )


def episode_jobs(args: argparse.Namespace, checkpoint: str, units: list, *extra: Any) -> list[tuple]:
    """One job per unit (a task, a chain length) and episode: (unit, seed, checkpoint, perception, retry,
    demonstration profile, scene variation, *extra)."""
    return [
        (
            unit,
            args.seed + i,
            checkpoint,
            args.perception,
            not args.no_retry,
            args.variation,
            args.scene_variation,
            *extra,
        )
        for unit in units
        for i in range(args.episodes)
    ]
