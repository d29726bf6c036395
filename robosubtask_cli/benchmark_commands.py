"""``robosubtask benchmark``: the success rate from a demonstration video, per task, over seeded episodes.

Episode ``i`` of a task (seed ``--seed + i``) runs twice on the same robot layout: (a) the task's
ground-truth plan through the skill library (``plan_success``), and (b) the whole ``run`` pipeline from a
fresh simulated demonstration (``video_success``; ``imitated`` when the plan was the demonstrated one).
Failures of (b) are counted by stage. Episodes are independent jobs (``--workers`` processes), so the table
is identical for any worker count, timings aside. ``--min-video-success`` turns the table into a check
(exit 1 when a task's from-video success falls under it), which CI uses.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

from robosubtask_cli.bench_workers import bench_pipeline, episode_jobs, worker_tools
from robosubtask_cli.pipeline_options import (
    add_chain_checkpoint_argument,
    add_variation_options,
    chain_checkpoint_of,
)
from robosubtask_cli.progress import add_quiet_option
from robosubtask_io import check_parent_folder, write_json

TASKS = ("pick_place", "pick_pour", "pick_give", "cleaning")


def register(subparsers: Any) -> None:
    """Add ``benchmark`` to the ``robosubtask`` parser."""
    p = subparsers.add_parser(
        "benchmark",
        help="success rate of the ground-truth plan and of the plan read from a fresh demonstration video",
        description=(
            "Per task and episode (seed, seed + 1, ...): execute the task's ground-truth plan, and run the "
            "demonstration -> segmentation -> plan -> execution pipeline, on the same fresh robot layout. "
            "Prints a table; --json writes it with every episode's row."
        ),
    )
    p.add_argument("--episodes", type=int, default=50, help="episodes per task (per chain length)")
    p.add_argument("--tasks", nargs="+", default=["all"], help="task names, or all")
    p.add_argument("--workers", type=int, default=1, help="parallel episode processes")
    p.add_argument(
        "--backend",
        choices=("local", "ray"),
        default="local",
        help="job backend (ray: RAY_ADDRESS or a local Ray)",
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the first episode")
    p.add_argument("--checkpoint", default=None, help="segmenter checkpoint (default: the shipped one)")
    add_chain_checkpoint_argument(p)
    p.add_argument("--perception", choices=("camera", "oracle", "ground_truth"), default="camera")
    p.add_argument("--no-retry", action="store_true", help="no re-perception and retry of a failed step")
    add_variation_options(p)
    p.add_argument(
        "--chain",
        type=int,
        nargs="+",
        default=None,
        metavar="LEN",
        help="benchmark chains of these lengths (1-4) read from video instead of the single tasks "
        "(robosubtask_cli.chain_benchmark)",
    )
    p.add_argument(
        "--oracle-column",
        action="store_true",
        help="chains: also run each episode with the ORACLE reading (the demonstration's own chain)",
    )
    p.add_argument(
        "--min-video-success", type=float, default=None, help="exit 1 if a task's from-video success is lower"
    )
    p.add_argument("--json", type=Path, default=None, help="write the table and every episode here")
    add_quiet_option(p)
    p.set_defaults(func=run_benchmark)


def run_episode(job: tuple[str, int, str | None, str, bool, str, bool]) -> dict[str, Any]:
    """One benchmark episode (a module-level function: it runs in worker processes).

    ``job``: (task, seed, checkpoint, perception, retry, demonstration variation profile, scene variation).
    """
    from robosubtask.pipeline import execution_seed
    from robosubtask_env.env import RoboSubtaskEnv
    from robosubtask_env.subtasks import TASK_SEQUENCES
    from skills.executor import execute_plan

    task, seed, checkpoint, perception, retry, profile, scene_variation = job
    _, library = worker_tools(checkpoint)
    row: dict[str, Any] = {"task": task, "seed": seed}
    t0 = time.perf_counter()
    env = RoboSubtaskEnv(task, action_mode="ee_abs", variation=scene_variation)
    try:
        gt = execute_plan(
            env,
            TASK_SEQUENCES[task],
            seed=execution_seed(seed, task),
            library=library,
            perception=perception,
            retry=retry,
        )
        row["plan_success"], row["plan_failure"] = gt.success, gt.failure
    except Exception as exc:  # noqa: BLE001 - a crash is this episode's failure, not the benchmark's
        row["plan_success"], row["plan_failure"] = False, f"system: {type(exc).__name__}: {exc}"
    finally:
        env.close()
    row["plan_seconds"] = round(time.perf_counter() - t0, 3)
    cpu0 = time.process_time()
    with tempfile.TemporaryDirectory(prefix="robosubtask-bench-") as tmp:
        pipeline = bench_pipeline(checkpoint, perception, retry, profile, scene_variation)
        report = pipeline.run(task, seed, Path(tmp))
    row["cpu_seconds"] = round(time.process_time() - cpu0, 3)
    row.update(
        video_success=report.success,
        imitated=bool(report.imitated),
        failure=report.failure,
        plan=report.plan,
        timings=report.timings,
        retried=[s["label"] for s in report.steps if s["retries"]],
    )
    return row


def summarise(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """The per-task table of the benchmark's JSON from its episode rows."""
    table: dict[str, Any] = {}
    for task in dict.fromkeys(r["task"] for r in rows):
        mine = [r for r in rows if r["task"] == task]
        n = len(mine)
        secs = np.array([r["timings"]["total"] for r in mine])
        stages = Counter(r["failure"]["stage"] for r in mine if r["failure"])
        table[task] = {
            "episodes": n,
            "plan_success": sum(r["plan_success"] for r in mine) / n,
            "video_success": sum(r["video_success"] for r in mine) / n,
            "imitated": sum(r["imitated"] for r in mine) / n,
            "failures": dict(sorted(stages.items())),
            "retried_episodes": sum(bool(r["retried"]) for r in mine),
            "seconds_mean": round(float(secs.mean()), 3),
            "seconds_p95": round(float(np.percentile(secs, 95)), 3),
            "cpu_seconds_mean": round(float(np.mean([r["cpu_seconds"] for r in mine])), 3),
            "plan_seconds_mean": round(float(np.mean([r["plan_seconds"] for r in mine])), 3),
        }
    return table


def format_table(table: dict[str, Any]) -> str:
    lines = [
        f"{'task':<11} {'episodes':>8} {'plan':>6} {'video':>6} {'imitated':>8} {'s/ep':>6} {'p95':>6} "
        f"{'cpu s':>6}  failures"
    ]
    for task, r in table.items():
        fails = ", ".join(f"{k} {v}" for k, v in r["failures"].items()) or "-"
        lines.append(
            f"{task:<11} {r['episodes']:>8} {r['plan_success']:>6.2f} {r['video_success']:>6.2f} "
            f"{r['imitated']:>8.2f} {r['seconds_mean']:>6.1f} {r['seconds_p95']:>6.1f} "
            f"{r['cpu_seconds_mean']:>6.1f}  {fails}"
        )
    return "\n".join(lines)


def run_benchmark(args: argparse.Namespace) -> int:
    """Run every episode, print the table, write the JSON; 0 unless a floor is missed (1) or input is bad."""
    from robosubtask_cli.parallel import check_backend, run_jobs
    from robosubtask_cli.progress import progress_bar
    from segmenter.checkpoint import load_checkpoint
    from segmenter.shipped import default_checkpoint

    if args.episodes < 1:
        raise ValueError(f"--episodes must be at least 1, got {args.episodes}")
    check_backend(args.backend, args.workers)
    tasks = list(TASKS) if args.tasks == ["all"] else args.tasks
    unknown = [t for t in tasks if t not in TASKS]
    if unknown:
        raise ValueError(f"unknown task(s) {unknown}; choose from {', '.join(TASKS)} or all")
    if args.json is not None:
        check_parent_folder(args.json, "--json")
    checkpoint = str(args.checkpoint or default_checkpoint())
    load_checkpoint(checkpoint)  # a bad checkpoint fails here, before any episode
    from robosubtask_env.demonstrator import load_variation_profile

    load_variation_profile(args.variation)  # an unknown profile or a bad file fails here too
    jobs = episode_jobs(args, checkpoint, tasks)
    episode, summary, table_of, key = run_episode, summarise, format_table, "tasks"
    if args.chain is not None:
        from robosubtask_cli import chain_benchmark as cb

        checkpoint = chain_checkpoint_of(args)
        load_checkpoint(checkpoint)
        jobs = cb.chain_jobs(args, checkpoint)
        episode, summary, table_of, key = (
            cb.chain_benchmark_episode,
            cb.summarise_chains,
            cb.format_chain_table,
            "chains",
        )
    rows: list[dict[str, Any] | None] = [None] * len(jobs)
    t0 = time.perf_counter()
    config = {
        "episodes": args.episodes,
        "seed": args.seed,
        key: tasks if args.chain is None else args.chain,
        "workers": args.workers,
        "backend": args.backend,
        "checkpoint": checkpoint,
        "perception": args.perception,
        "retry": not args.no_retry,
        "variation": args.variation,
        "scene_variation": args.scene_variation,
        "machine": f"{platform.machine()} {os.cpu_count()} cores, Python {platform.python_version()}",
    }

    def save(complete: bool) -> None:  # rewritten as episodes finish: a long run can be watched or cut short
        done = [r for r in rows if r is not None]
        body = {
            key: summary(done) if done else {},
            "config": config,
            "complete": complete,
            "episodes": done,
        }
        write_json(args.json, body, make_parents=False, indent=1)

    with progress_bar(len(jobs), "episodes", args.quiet, unit=" episodes") as bar:
        for done, (i, row) in enumerate(
            run_jobs(episode, jobs, workers=args.workers, backend=args.backend), 1
        ):
            rows[i] = row
            bar.update(1)
            if args.json is not None and done < len(jobs):
                save(False)
    table = summary([r for r in rows if r is not None])
    print(table_of(table))
    config["wall_s"] = round(time.perf_counter() - t0, 1)
    if args.json is not None:
        save(True)
    if args.min_video_success is not None:
        low = {t: r["video_success"] for t, r in table.items() if r["video_success"] < args.min_video_success}
        if low:
            print(f"from-video success under the floor {args.min_video_success}: {low}", file=sys.stderr)
            return 1
    return 0
