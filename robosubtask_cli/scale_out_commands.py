"""``bench-scale-out``: throughput of ``robosubtask generate`` and ``robosubtask features`` on each backend.

Each run is the real command in a fresh folder (a subprocess, so the wall time includes start-up: imports,
the process pool or a local Ray), alternating the backends so that a busy machine slows both alike. Prints one
row per run: demonstrations rendered, videos written (with the augmented copies), wall and in-command seconds,
demonstrations per minute, and the same per core (per worker); then feature extraction of each folder.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from robosubtask_cli.parallel import BACKENDS
from robosubtask_io import check_parent_folder, write_json


def register(sub: argparse._SubParsersAction) -> None:
    bench = sub.add_parser(
        "bench-scale-out",
        help="demonstrations/min of generate and videos/min of features, local pool against local Ray",
    )
    bench.add_argument("--per-task", type=int, default=4, help="demonstrations per task in each run")
    bench.add_argument("--workers", type=int, default=2)
    bench.add_argument("--repeats", type=int, default=1, help="runs per backend (the order alternates)")
    bench.add_argument("--backends", nargs="+", choices=BACKENDS, default=["local", "ray"])
    bench.add_argument("--tasks", nargs="+", default=None, help="subset of tasks (default: all four)")
    bench.add_argument("--size", nargs=2, type=int, default=(160, 120), metavar=("W", "H"))
    bench.add_argument("--json", type=Path, default=None, help="write the results here")
    bench.set_defaults(func=_bench_scale_out)


def _run(args: list[str]) -> tuple[dict[str, Any], float]:
    """Run ``robosubtask ARGS`` in a subprocess; its last stdout line (JSON) and its wall seconds."""
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    start = time.perf_counter()
    done = subprocess.run(
        [sys.executable, "-m", "robosubtask_cli.main", *args], env=env, capture_output=True, text=True
    )
    wall = time.perf_counter() - start
    if done.returncode != 0:
        raise SystemExit(f"robosubtask {' '.join(args)} failed:\n{done.stderr[-2000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1]), wall


def _one_run(args: argparse.Namespace, backend: str, out: Path) -> dict[str, Any]:
    common = ["--backend", backend, "--workers", str(args.workers), "--quiet"]
    tasks = ["--tasks", *args.tasks] if args.tasks else []
    load = os.getloadavg()[0]
    gen, gen_wall = _run(
        ["generate", "--out", str(out), "--per-task", str(args.per_task), "--seed", "0", *tasks]
        + ["--width", str(args.size[0]), "--height", str(args.size[1]), *common]
    )
    feat, feat_wall = _run(["features", "--data", str(out), *common])
    videos = len(list((out / "videos").glob("*.mp4")))
    return {
        "backend": backend,
        "workers": args.workers,
        "demos": gen["rendered"],
        "videos": videos,
        "wall_s": round(gen_wall, 1),
        "in_command_s": gen["seconds"],
        "demos_per_min": round(60 * gen["rendered"] / gen_wall, 2),
        "demos_per_min_per_core": round(60 * gen["rendered"] / gen_wall / args.workers, 2),
        "videos_per_min": round(60 * videos / gen_wall, 2),
        "features_wall_s": round(feat_wall, 1),
        "features_videos_per_min": round(60 * feat["written"] / feat_wall, 1),
        "load_before": round(load, 2),
    }


def _bench_scale_out(args: argparse.Namespace) -> int:
    for name in ("per_task", "workers", "repeats"):
        if getattr(args, name) < 1:
            raise ValueError(f"--{name.replace('_', '-')} must be at least 1, got {getattr(args, name)}")
    if args.json is not None:
        check_parent_folder(args.json, "--json")
    rows = []
    with tempfile.TemporaryDirectory(prefix="robosubtask-scale-out-") as tmp:
        for repeat in range(args.repeats):
            order = args.backends if repeat % 2 == 0 else args.backends[::-1]
            for backend in order:
                rows.append(_one_run(args, backend, Path(tmp) / f"{backend}_{repeat}"))
                print(json.dumps(rows[-1]), file=sys.stderr)
    print(
        f"{'backend':<8}{'workers':>8}{'demos':>7}{'videos':>8}{'wall s':>8}{'demos/min':>11}"
        f"{'per core':>10}{'videos/min':>12}{'feat s':>8}{'feat v/min':>12}{'load':>6}"
    )
    for r in rows:
        print(
            f"{r['backend']:<8}{r['workers']:>8}{r['demos']:>7}{r['videos']:>8}{r['wall_s']:>8.1f}"
            f"{r['demos_per_min']:>11.2f}{r['demos_per_min_per_core']:>10.2f}{r['videos_per_min']:>12.2f}"
            f"{r['features_wall_s']:>8.1f}{r['features_videos_per_min']:>12.1f}{r['load_before']:>6.2f}"
        )
    if args.json is not None:
        machine = {"processor": platform.processor() or platform.machine(), "cpus": os.cpu_count()}
        settings = {k: v for k, v in vars(args).items() if k not in ("json", "func")}
        write_json(args.json, {"machine": machine, "settings": settings, "rows": rows})
    return 0
