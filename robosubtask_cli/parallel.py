"""Independent jobs run in parallel for the batch commands (``benchmark``, ``rollout``, ``generate``, ...).

One function, :func:`run_jobs`, with a backend name:

* ``local`` (default): this machine's process pool (``spawn`` start method, so no worker inherits a MuJoCo GL
  context or torch threads from the parent); with one worker the jobs run in this process, which keeps
  tracebacks and profiles simple. Each pool worker dies with the process that started it, so a ``kill -9``
  of the command leaves no worker rendering on.
* ``ray``: Ray tasks, one CPU each, on the cluster that ``RAY_ADDRESS`` names, else on a local Ray started
  here with ``workers`` CPUs. A task whose worker process dies is rerun by Ray (up to ``RAY_MAX_RETRIES``
  times); the workers get this process's ``MUJOCO_GL`` (and, on a local Ray, its ``sys.path``).

Results come back as ``(index, result)`` pairs in completion order, so a caller can write each row as it
finishes and still sort the final table by index: the same jobs give the same results whatever the worker
count or backend.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from typing import Any, TypeVar

__all__ = ["BACKENDS", "RAY_MAX_RETRIES", "add_backend_options", "check_backend", "run_jobs"]

J = TypeVar("J")
R = TypeVar("R")

#: Known backend names.
BACKENDS: tuple[str, ...] = ("local", "ray")
#: Reruns Ray grants a task whose worker process died (a crash, an out-of-memory kill, a lost node).
RAY_MAX_RETRIES = 3
#: Environment variables the Ray workers get from this process (rendering must use the same GL backend).
RAY_ENV_VARS = ("MUJOCO_GL", "PYOPENGL_PLATFORM")
#: Linux prctl option: the signal a process gets when the thread that created it exits.
_PR_SET_PDEATHSIG = 1
#: Seconds between parent checks of the watchdog thread where prctl is not available.
_WATCHDOG_PERIOD_S = 0.5


def _call(payload: tuple[Callable[[Any], Any], int, Any]) -> tuple[int, Any]:
    fn, index, job = payload
    return index, fn(job)


def _die_with_parent(parent_pid: int) -> None:
    """Pool initializer: end this worker as soon as the process that started it is gone."""
    if sys.platform.startswith("linux"):
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        if libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0) == 0:
            if os.getppid() != parent_pid:  # the parent died before prctl took effect
                os._exit(1)
            return

    def watch() -> None:
        while os.getppid() == parent_pid:
            time.sleep(_WATCHDOG_PERIOD_S)
        os._exit(1)

    threading.Thread(target=watch, name="parent-watchdog", daemon=True).start()


def add_backend_options(parser: Any, what: str = "episode") -> None:
    """The batch commands' ``--workers`` and ``--backend`` options (``what``: the unit of a job)."""
    parser.add_argument("--workers", type=int, default=1, help=f"parallel {what} processes")
    parser.add_argument(
        "--backend",
        choices=BACKENDS,
        default="local",
        help="job backend (ray: RAY_ADDRESS or a local Ray)",
    )


def check_backend(backend: str, workers: int = 1) -> None:
    """Raise now what :func:`run_jobs` (a generator) would raise only at its first result, so that a command
    can refuse bad options before it writes anything.

    Raises:
        ValueError: for ``workers < 1``, an unknown backend, or ``ray`` when Ray is not installed.
    """
    if workers < 1:
        raise ValueError(f"workers must be at least 1, got {workers}")
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; known: {', '.join(BACKENDS)}")
    if backend == "ray":
        _import_ray()


def run_jobs(
    fn: Callable[[J], R], jobs: Sequence[J], *, workers: int = 1, backend: str = "local"
) -> Iterator[tuple[int, R]]:
    """Yield ``(index, fn(jobs[index]))`` for every job, in completion order.

    ``fn`` must be a module-level function (it is pickled to the workers) and should catch the failures
    it can report in its own result; an exception it raises ends the iteration (re-raised here, as an
    instance of its own class on either backend).

    Raises:
        ValueError: for ``workers < 1``, an unknown backend, or ``ray`` when Ray is not installed.
    """
    check_backend(backend, workers)
    if backend == "ray":
        yield from _run_ray(fn, jobs, workers)
        return
    if workers == 1 or len(jobs) <= 1:
        for i, job in enumerate(jobs):
            yield i, fn(job)
        return
    payloads = [(fn, i, job) for i, job in enumerate(jobs)]
    context = mp.get_context("spawn")
    with context.Pool(min(workers, len(jobs)), initializer=_die_with_parent, initargs=(os.getpid(),)) as pool:
        yield from pool.imap_unordered(_call, payloads)


def _import_ray():
    try:
        import ray
    except ImportError as exc:
        raise ValueError(
            "the ray backend needs Ray: pip install 'robosubtask[ray]' (or use --backend local)"
        ) from exc
    return ray


def _ray_connect(ray, workers: int) -> None:
    """Connect to ``RAY_ADDRESS`` or start a local Ray with ``workers`` CPUs, once per process."""
    if ray.is_initialized():
        return
    import logging

    env = {name: os.environ[name] for name in RAY_ENV_VARS if name in os.environ}
    options: dict[str, Any] = {"logging_level": logging.WARNING, "log_to_driver": False}
    if os.environ.get("RAY_ADDRESS"):
        ray.init(address=os.environ["RAY_ADDRESS"], runtime_env={"env_vars": env}, **options)
        return
    # A local Ray's workers import what this process imports, as the spawn pool's do.
    env["PYTHONPATH"] = os.pathsep.join(p for p in [*sys.path, os.environ.get("PYTHONPATH", "")] if p)
    ray.init(num_cpus=workers, include_dashboard=False, runtime_env={"env_vars": env}, **options)


def _ray_task(fn: Callable[[Any], Any], job: Any) -> Any:
    return fn(job)


def _run_ray(fn: Callable[[J], R], jobs: Sequence[J], workers: int) -> Iterator[tuple[int, R]]:
    ray = _import_ray()
    if not jobs:  # nothing to do (a finished run resumed): no cluster to start or join
        return
    _ray_connect(ray, workers)
    remote = ray.remote(num_cpus=1, max_retries=RAY_MAX_RETRIES, retry_exceptions=False)(_ray_task)
    fn_ref = ray.put(fn)
    index = {remote.remote(fn_ref, job): i for i, job in enumerate(jobs)}
    pending = list(index)
    try:
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            try:
                result = ray.get(done[0])
            except ray.exceptions.RayTaskError as exc:
                raise exc.as_instanceof_cause() from None
            yield index.pop(done[0]), result
    finally:
        for ref in pending:  # the caller stopped early or a job failed: do not leave the rest running
            ray.cancel(ref, force=True)
