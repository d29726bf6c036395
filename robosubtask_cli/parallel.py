"""Independent jobs run in parallel for the batch commands (``benchmark``, ``rollout``, ...).

One function, :func:`run_jobs`, with a backend name: ``local`` (default) is this machine's process pool
(``spawn`` start method, so no worker inherits a MuJoCo GL context or torch threads from the parent); with
one worker the jobs run in this process, which keeps tracebacks and profiles simple. Results come back as
``(index, result)`` pairs in completion order, so a caller can write each row as it finishes and still sort
the final table by index: the same jobs give the same results whatever the worker count.
"""

from __future__ import annotations

import multiprocessing as mp
from collections.abc import Callable, Iterator, Sequence
from typing import Any, TypeVar

__all__ = ["BACKENDS", "run_jobs"]

J = TypeVar("J")
R = TypeVar("R")

#: Known backend names.
BACKENDS: tuple[str, ...] = ("local",)


def _call(payload: tuple[Callable[[Any], Any], int, Any]) -> tuple[int, Any]:
    fn, index, job = payload
    return index, fn(job)


def run_jobs(
    fn: Callable[[J], R], jobs: Sequence[J], *, workers: int = 1, backend: str = "local"
) -> Iterator[tuple[int, R]]:
    """Yield ``(index, fn(jobs[index]))`` for every job, in completion order.

    ``fn`` must be a module-level function (it is pickled to the workers) and should catch the failures
    it can report in its own result; an exception it raises ends the iteration.

    Raises:
        ValueError: for ``workers < 1`` or an unknown backend.
    """
    if workers < 1:
        raise ValueError(f"workers must be at least 1, got {workers}")
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; known: {', '.join(BACKENDS)}")
    if workers == 1 or len(jobs) <= 1:
        for i, job in enumerate(jobs):
            yield i, fn(job)
        return
    payloads = [(fn, i, job) for i, job in enumerate(jobs)]
    with mp.get_context("spawn").Pool(min(workers, len(jobs))) as pool:
        yield from pool.imap_unordered(_call, payloads)
