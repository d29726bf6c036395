"""``robosubtask collect``: the skill library's executions of a task recorded as a Minari dataset.

Episode ``i`` resets the task env with ``--seed + i``; see :mod:`robosubtask_cli.minari_dataset` for what is
recorded and how. Prints one line for the dataset (episodes, successes, steps, CPU seconds per episode,
episodes per second, size on disk) and where it is.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path
from typing import Any

from robosubtask_cli.parallel import add_backend_options
from robosubtask_cli.progress import add_quiet_option

TASKS = ("pick_place", "pick_pour", "pick_give", "cleaning")


def register(subparsers: Any) -> None:
    """Add the ``collect`` command to the ``robosubtask`` parser."""
    parser = subparsers.add_parser(
        "collect",
        help="record the skill library's executions of a task as a Minari dataset",
        description=(
            "Run the task's sub-task plan with the skill library on --episodes layouts (seed, seed + 1, ...) "
            "and record every control step through minari.DataCollector: observations, actions, rewards, "
            "terminations, truncations, info success and the sub-task label of every step. Failed episodes "
            "are kept and listed in the metadata (failed_episode_ids). The env spec is stored, so "
            "minari.load_dataset(ID).recover_environment() gives the env back. Needs "
            "pip install 'robosubtask[minari]'."
        ),
    )
    parser.add_argument("--task", required=True, choices=TASKS, help="the task to record")
    parser.add_argument("--episodes", type=int, default=10, help="episodes to record (default 10)")
    parser.add_argument(
        "--dataset-id",
        default=None,
        metavar="ID",
        help="Minari dataset id, (namespace/)name-v<version> (default robosubtask/TASK/expert-v0)",
    )
    parser.add_argument("--obs-mode", choices=("state", "rgb"), default="state", help="env observations")
    parser.add_argument(
        "--perception",
        choices=("camera", "oracle", "ground_truth"),
        default="camera",
        help="the skills' goal source: wrist camera from pixels (default), the same chain on exact simulator "
        "perception (oracle), or simulator poses (ground_truth)",
    )
    parser.add_argument(
        "--reward-type", choices=("sparse", "staged", "dense"), default="sparse", help="env reward type"
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the first episode (default 0)")
    parser.add_argument(
        "--root",
        default=None,
        metavar="DIR",
        help="datasets root (default: MINARI_DATASETS_PATH, else ~/.minari/datasets)",
    )
    add_backend_options(parser)
    add_quiet_option(parser)
    parser.set_defaults(func=run_collect)


def _root(args: argparse.Namespace) -> Path:
    if args.root is not None:
        return Path(args.root)
    env = os.environ.get("MINARI_DATASETS_PATH")
    return Path(env) if env else Path.home() / ".minari" / "datasets"


def run_collect(args: argparse.Namespace) -> int:
    """Record the dataset; 0 when every episode was recorded, 1 when some could not be, 2 on bad input."""
    if args.episodes < 1:
        raise ValueError(f"--episodes must be at least 1, got {args.episodes}")
    try:
        import minari  # noqa: F401
    except ImportError:
        print("error: collect needs Minari: pip install 'robosubtask[minari]'", file=sys.stderr)
        return 2
    from robosubtask_cli.minari_dataset import CollectJob, check_dataset_id, record_episode, write_dataset
    from robosubtask_cli.parallel import check_backend, run_jobs
    from robosubtask_cli.progress import progress_bar

    dataset_id = args.dataset_id or f"robosubtask/{args.task}/expert-v0"
    root = _root(args)
    check_dataset_id(dataset_id, root)  # ValueError (exit 2) before any episode runs
    check_backend(args.backend, args.workers)
    jobs = [
        CollectJob(args.task, args.seed + i, args.obs_mode, args.perception, args.reward_type)
        for i in range(args.episodes)
    ]
    rows: list[dict[str, Any]] = [{}] * len(jobs)
    t0 = time.perf_counter()
    with progress_bar(len(jobs), args.task, args.quiet, unit=" episodes") as bar:
        for i, row in run_jobs(record_episode, jobs, workers=args.workers, backend=args.backend):
            rows[i] = row
            bar.update(1)
    about = {
        "task": args.task,
        "perception": args.perception,
        "obs_mode": args.obs_mode,
        "reward_type": args.reward_type,
        "seeds": [j.seed for j in jobs],
    }
    dataset, unrecorded = write_dataset(rows, dataset_id, root, about)
    wall = time.perf_counter() - t0
    size_mb = sum(p.stat().st_size for p in (root / dataset_id).rglob("*") if p.is_file()) / 1e6
    recorded = [r for r in rows if r["files"]]
    cpu = sum(r["cpu_s"] for r in rows) / len(rows)
    print(
        f"{'dataset':<34} {'episodes':>8} {'success':>7} {'steps':>6} {'cpu s/ep':>8} {'ep/s':>6} {'MB':>7}"
    )
    print(
        f"{dataset_id:<34} {dataset.total_episodes:>8} {sum(r['success'] for r in recorded):>7} "
        f"{dataset.total_steps:>6} {cpu:>8.2f} {len(rows) / wall:>6.2f} {size_mb:>7.2f}"
    )
    print(f"written to {root / dataset_id}")
    for item in unrecorded:
        print(f"not recorded: seed {item['seed']}: {item['cause']}", file=sys.stderr)
    return 1 if unrecorded else 0
