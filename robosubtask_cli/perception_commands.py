"""``robosubtask bench-perception``: the pixel perception against the oracle, in one table.

Two parts, both with and without the scene variation:

- **Position error.** For each task and layout, every role is located from the ready pose of a fresh reset (as a
  reach would: survey, P-law servoing, box centre, depth, deprojection) by the ``camera`` perception (pixels
  only) and by the ``oracle`` (segmentation, exact depth and poses); both are compared with the simulator's
  pose. Mean and 95th percentile per object kind (mm), and misses.
- **Detection.** Rendered wrist frames (:func:`skills.wrist_frames.wrist_frames`: random layouts and
  viewpoints), auto-labelled by the oracle's masks; recall and precision of the colour/depth detector's boxes
  per class (IoU >= 0.5), and its CPU time per frame.
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from collections import Counter
from typing import Any

from robosubtask_io import check_parent_folder, write_json

TASKS = ("pick_place", "pick_pour", "pick_give", "cleaning")
#: The detector runs this many times on each frame; its time is the fastest run (the machine is shared).
TIMING_RUNS = 3
#: Roles whose position is measured, per task (the dirt spots are measured by detection only).
LOCATED_ROLES = {
    "pick_place": ("object", "place", "distractor"),
    "pick_pour": ("source", "target", "place", "distractor"),
    "pick_give": ("object", "hand"),
}


def register(subparsers: Any) -> None:
    parser = subparsers.add_parser(
        "bench-perception",
        help="pixel perception against the oracle: position errors, detection recall/precision, detector time",
        description=__doc__.split("\n\n", 1)[1],
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--layouts", type=int, default=10, help="layouts per task for the position errors")
    parser.add_argument("--frames", type=int, default=520, help="rendered frames in all for the detection")
    parser.add_argument("--seed", type=int, default=0, help="seed of the first layout")
    parser.add_argument("--json", default=None, metavar="PATH", help="write the tables as JSON here")
    parser.set_defaults(func=run_bench_perception)


def _percentile(values: list[float], q: float) -> float:
    import numpy as np

    return float(np.percentile(values, q)) if values else float("nan")


def position_errors(layouts: int, seed: int, variation: bool) -> dict[str, Any]:
    """Per kind and mode: mean / p95 position error (mm) against the simulator, misses."""
    import numpy as np

    from robosubtask_env.env import RoboSubtaskEnv
    from skills.library import default_library
    from skills.primitives import CameraGoals, ExecutionContext, GroundTruthGoals, SkillFailure

    survey = default_library().get("reach").dmps["transport"]
    errors: dict[tuple[str, str], list[float]] = {}
    misses: Counter[tuple[str, str]] = Counter()
    for task, roles in LOCATED_ROLES.items():
        env = RoboSubtaskEnv(task, action_mode="ee_abs", variation=variation)
        spec = env.spec_task
        for i in range(layouts):
            for role in roles:
                kind = spec.objects.get(role, role)
                for mode in ("camera", "oracle"):
                    obs, info = env.reset(seed=seed + i)
                    goals = CameraGoals(env, perception=mode)
                    ctx = ExecutionContext(env=env, goals=goals, obs=obs, info=info, max_steps=10_000)
                    ctx.memory.survey_dmp = survey
                    try:
                        est = goals.locate(ctx, role).position
                    except SkillFailure:
                        misses[kind, mode] += 1
                        continue
                    finally:
                        goals.close()
                    truth = GroundTruthGoals().locate(ctx, role).position
                    errors.setdefault((kind, mode), []).append(1000 * float(np.linalg.norm(est - truth)))
        env.close()
    table: dict[str, Any] = {}
    for kind, mode in sorted(set(errors) | set(misses)):
        errs = errors.get((kind, mode), [])
        table.setdefault(kind, {})[mode] = {
            "n": len(errs),
            "mean_mm": float(np.mean(errs)) if errs else float("nan"),
            "p95_mm": _percentile(errs, 95),
            "max_mm": max(errs, default=float("nan")),
            "missed": misses[kind, mode],
        }
    return table


def detection_scores(frames: int, seed: int, variation: bool) -> dict[str, Any]:
    """Recall / precision per class over ``frames`` rendered frames (split evenly over the tasks), and the
    detector's time per frame (ms)."""
    import numpy as np

    from robosubtask_env.env import RoboSubtaskEnv
    from skills.detection_metrics import DetectionCounts, ground_truth_boxes, match_frame
    from skills.pixel_detector import ColourDepthDetector
    from skills.wrist_frames import wrist_frames

    counts, times = DetectionCounts(), []
    per_task = -(-frames // len(TASKS))
    for task in TASKS:
        env = RoboSubtaskEnv(task, action_mode="ee_abs")
        detector = ColourDepthDetector(env.spec_task)
        for item in wrist_frames(env, per_task, seed, variation=variation):
            runs = []
            for _ in range(TIMING_RUNS):
                t0 = time.perf_counter()
                blobs = detector.detect_all(item.frame)
                runs.append(1000 * (time.perf_counter() - t0))
            times.append(min(runs))
            dets = [(b.cls, b.bbox) for b in sorted(blobs, key=lambda b: -b.n_pixels)]
            counts.add(match_frame(dets, ground_truth_boxes(item.labels, item.roles, detector.class_of)))
        env.close()
    return {
        "frames": len(times),
        "classes": counts.table(),
        "ms_mean": float(np.mean(times)),
        "ms_median": _percentile(times, 50),
        "ms_p95": _percentile(times, 95),
    }


def run_bench_perception(args: argparse.Namespace) -> int:
    if args.layouts < 0 or args.frames < 0:
        print("error: --layouts and --frames must not be negative", file=sys.stderr)
        return 2
    if args.json:
        check_parent_folder(args.json, "--json")
    report: dict[str, Any] = {
        "command": f"robosubtask bench-perception --layouts {args.layouts} --frames {args.frames} "
        f"--seed {args.seed}",
        "machine": f"{platform.machine()} {os.cpu_count()} cores, {platform.python_implementation()} "
        f"{platform.python_version()}",
        "position": {},
        "detection": {},
    }
    for variation in (False, True):
        name = "variation" if variation else "nominal"
        if args.layouts:
            table = report["position"][name] = position_errors(args.layouts, args.seed, variation)
            print(f"\nposition error, {name} scenes ({args.layouts} layouts/task), mm")
            print(
                f"{'kind':<10} {'camera mean':>11} {'p95':>7} {'miss':>4}   {'oracle mean':>11} {'p95':>7} {'miss':>4}"
            )
            for kind, modes in table.items():
                cells = []
                for mode in ("camera", "oracle"):
                    row = modes.get(mode, {"mean_mm": float("nan"), "p95_mm": float("nan"), "missed": 0})
                    cells.append(f"{row['mean_mm']:>11.2f} {row['p95_mm']:>7.2f} {row['missed']:>4}")
                print(f"{kind:<10} {cells[0]}   {cells[1]}", flush=True)
        if args.frames:
            det = report["detection"][name] = detection_scores(args.frames, args.seed, variation)
            print(
                f"\ndetection, {name} scenes ({det['frames']} frames): {det['ms_mean']:.2f} ms/frame mean, "
                f"{det['ms_median']:.2f} median, {det['ms_p95']:.2f} p95 (fastest of {TIMING_RUNS} runs per frame)"
            )
            print(f"{'class':<8} {'truth':>6} {'dets':>6} {'recall':>7} {'precision':>9}")
            for cls, row in det["classes"].items():
                print(
                    f"{cls:<8} {row['ground_truth']:>6} {row['detections']:>6} {row['recall']:>7.3f} "
                    f"{row['precision']:>9.3f}",
                    flush=True,
                )
    if args.json:
        write_json(args.json, report, make_parents=False, indent=1)
    return 0
