"""``robosubtask bench-video``: reading a user's video, measured (robosubtask_cli.video_bench)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from robosubtask_io import write_json

TASKS = ("pick_place", "pick_pour", "pick_give", "cleaning")


def register(sub: Any) -> None:
    p = sub.add_parser(
        "bench-video",
        help="peak memory and CPU per frame of segment / run --video on 1080p videos; plans across frame rates",
    )
    p.add_argument(
        "--lengths", type=float, nargs="*", default=[10.0, 300.0], help="video lengths in s (none: skip)"
    )
    p.add_argument("--no-run", action="store_true", help="measure segment only, not run --video")
    p.add_argument("--tasks", nargs="*", default=list(TASKS), help="tasks of the frame-rate check ('' none)")
    p.add_argument("--seed", type=int, default=5, help="demonstration seed of the frame-rate check")
    p.add_argument(
        "--workdir", type=Path, default=Path("/tmp/robosubtask-bench-video"), help="videos go here"
    )
    p.add_argument("--json", type=Path, default=None, help="write the results here")
    p.set_defaults(func=_bench_video)


def _bench_video(args: argparse.Namespace) -> int:
    from robosubtask_cli.video_bench import bench_memory, bench_rates, memory_table, rates_table
    from robosubtask_env.demonstrator import record_demonstration

    if any(s <= 0 for s in args.lengths):
        raise ValueError(f"--lengths must be > 0, got {args.lengths}")
    tasks = [t for t in args.tasks if t]
    unknown = sorted(set(tasks) - set(TASKS))
    if unknown:
        raise ValueError(f"unknown task(s) {', '.join(unknown)}; choose from {', '.join(TASKS)}")
    results: dict[str, Any] = {}
    if args.lengths:
        demo = record_demonstration("pick_pour", args.seed).frames
        results["memory"] = bench_memory(args.workdir, demo, args.lengths, with_run=not args.no_run)
        print(memory_table(results["memory"]))
    if tasks:
        results["rates"] = bench_rates(args.workdir / "rates", tasks, args.seed)
        print(rates_table(results["rates"]))
    if args.json:
        write_json(args.json, results)
    return 0
