"""``robosubtask bench-perception``: the pixel perception against the oracle, in one table.

Two parts, both with and without the scene variation:

- **Position error.** For each task and layout, every role is located from the ready pose of a fresh reset (as a
  reach would: survey, P-law servoing, box centre, depth, deprojection) by the ``camera`` perception (pixels
  only) and by the ``oracle`` (segmentation, exact depth and poses); both are compared with the simulator's
  pose. Mean and 95th percentile per object kind (mm), and misses.
- **Detection.** Rendered wrist frames (:func:`skills.wrist_frames.wrist_frames`: random layouts and
  viewpoints), auto-labelled by the oracle's masks; recall and precision of the colour/depth detector's boxes
  per class (IoU >= 0.5), and its CPU time per frame.

``--scene chain`` measures the chain scene instead (``all``: both): every instance (``green_bottle``,
``teal_bottle``, the coasters, ...) located by its name, per instance; a dirt patch (``dirt_left``,
``dirt_right``) by its spots: the mean distance of each spot the camera assigns to the patch to the nearest true
spot of that patch, and how many it took from the other patch (``wrong side``).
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
SCENES = ("tasks", "chain", "all")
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
    parser.add_argument(
        "--scene",
        choices=SCENES,
        default="tasks",
        help="the four single-task scenes (default), the chain scene (per instance), or all",
    )
    parser.set_defaults(func=run_bench_perception)


def _percentile(values: list[float], q: float) -> float:
    import numpy as np

    return float(np.percentile(values, q)) if values else float("nan")


def _chain_roles() -> tuple[str, ...]:
    from robosubtask_env.tasks import get_task

    spec = get_task("chain")
    return (*spec.objects, *spec.markers, "hand")


def _patch_error(ctx, goals, patch: str) -> tuple[list[float], int]:
    """Per spot the camera assigns to ``patch``: distance (mm) to the nearest true spot of the patch; and how many
    of them lie nearer a spot of another patch."""
    import numpy as np

    from skills.primitives import GroundTruthGoals

    found = [s.position for s in goals.locate_group(ctx, patch, 0)]
    spec = ctx.env.spec_task
    true = {
        p: np.array([s.position for s in GroundTruthGoals().locate_group(ctx, p, 0)])
        for p in spec.dirt_patches
    }
    errs, wrong = [], 0
    for point in found:
        near = {p: float(np.min(np.linalg.norm(pts[:, :2] - point[:2], axis=1))) for p, pts in true.items()}
        wrong += min(near, key=near.get) != patch
        errs.append(1000 * near[patch])
    return errs, wrong


def position_errors(layouts: int, seed: int, variation: bool, scene: str = "tasks") -> dict[str, Any]:
    """Per kind (per instance in the chain scene) and mode: mean / p95 position error (mm) against the simulator,
    misses (and, for a chain patch, spots taken from the other patch)."""
    import numpy as np

    from robosubtask_env.env import RoboSubtaskEnv
    from skills.library import default_library
    from skills.primitives import CameraGoals, ExecutionContext, GroundTruthGoals, SkillFailure

    survey = default_library().get("reach").dmps["transport"]
    errors: dict[tuple[str, str], list[float]] = {}
    misses: Counter[tuple[str, str]] = Counter()
    wrong: Counter[tuple[str, str]] = Counter()
    located = {"chain": _chain_roles()} if scene == "chain" else LOCATED_ROLES
    for task, roles in located.items():
        env = RoboSubtaskEnv(task, action_mode="ee_abs", variation=variation)
        for i in range(layouts):
            for role in roles:
                for mode in ("camera", "oracle"):
                    obs, info = env.reset(seed=seed + i)
                    spec = env.spec_task
                    kind = role if scene == "chain" else spec.objects.get(role, role)
                    goals = CameraGoals(env, perception=mode)
                    ctx = ExecutionContext(env=env, goals=goals, obs=obs, info=info, max_steps=10_000)
                    ctx.memory.survey_dmp = survey
                    try:
                        if role in spec.dirt_patches:
                            errs, bad = _patch_error(ctx, goals, role)
                            errors.setdefault((kind, mode), []).extend(errs)
                            wrong[kind, mode] += bad
                            continue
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
        if scene == "chain" and kind.startswith("dirt"):
            table[kind][mode]["wrong_side"] = wrong[kind, mode]
    return table


def detection_scores(frames: int, seed: int, variation: bool, scene: str = "tasks") -> dict[str, Any]:
    """Recall / precision per class over ``frames`` rendered frames (split evenly over the tasks, or all of the
    chain scene), and the detector's time per frame (ms)."""
    import numpy as np

    from robosubtask_env.env import RoboSubtaskEnv
    from skills.detection_metrics import DetectionCounts, ground_truth_boxes, match_frame
    from skills.pixel_detector import ColourDepthDetector
    from skills.wrist_frames import wrist_frames

    counts, times = DetectionCounts(), []
    scenes = ("chain",) if scene == "chain" else TASKS
    per_task = -(-frames // len(scenes))
    for task in scenes:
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


def _measure(part: dict[str, Any], scene: str, args: argparse.Namespace) -> None:
    """Fill ``part`` (``position`` and ``detection``, nominal and with variation) for ``scene``; print the tables."""
    width = 14 if scene == "chain" else 10
    for variation in (False, True):
        name = "variation" if variation else "nominal"
        if args.layouts:
            table = part["position"][name] = position_errors(args.layouts, args.seed, variation, scene)
            print(f"\nposition error, {scene}, {name} scenes ({args.layouts} layouts), mm")
            print(
                f"{'kind':<{width}} {'camera mean':>11} {'p95':>7} {'miss':>4}   {'oracle mean':>11} {'p95':>7} "
                f"{'miss':>4}"
            )
            for kind, modes in table.items():
                cells = []
                for mode in ("camera", "oracle"):
                    row = modes.get(mode, {"mean_mm": float("nan"), "p95_mm": float("nan"), "missed": 0})
                    cells.append(f"{row['mean_mm']:>11.2f} {row['p95_mm']:>7.2f} {row['missed']:>4}")
                side = modes.get("camera", {}).get("wrong_side")
                note = "" if side is None else f"   wrong side (camera): {side}"
                print(f"{kind:<{width}} {cells[0]}   {cells[1]}{note}", flush=True)
        if args.frames:
            det = part["detection"][name] = detection_scores(args.frames, args.seed, variation, scene)
            print(
                f"\ndetection, {scene}, {name} scenes ({det['frames']} frames): {det['ms_mean']:.2f} ms/frame mean, "
                f"{det['ms_median']:.2f} median, {det['ms_p95']:.2f} p95 (fastest of {TIMING_RUNS} runs per frame)"
            )
            print(f"{'class':<{width}} {'truth':>6} {'dets':>6} {'recall':>7} {'precision':>9}")
            for cls, row in det["classes"].items():
                print(
                    f"{cls:<{width}} {row['ground_truth']:>6} {row['detections']:>6} {row['recall']:>7.3f} "
                    f"{row['precision']:>9.3f}",
                    flush=True,
                )


def run_bench_perception(args: argparse.Namespace) -> int:
    if args.layouts < 0 or args.frames < 0:
        print("error: --layouts and --frames must not be negative", file=sys.stderr)
        return 2
    if args.json:
        check_parent_folder(args.json, "--json")
    report: dict[str, Any] = {
        "command": f"robosubtask bench-perception --layouts {args.layouts} --frames {args.frames} "
        f"--seed {args.seed} --scene {args.scene}",
        "machine": f"{platform.machine()} {os.cpu_count()} cores, {platform.python_implementation()} "
        f"{platform.python_version()}",
        "position": {},
        "detection": {},
    }
    scenes = ("tasks", "chain") if args.scene == "all" else (args.scene,)
    for scene in scenes:
        part = report if scene == "tasks" else report.setdefault("chain", {"position": {}, "detection": {}})
        _measure(part, scene, args)
    if args.json:
        write_json(args.json, report, make_parents=False, indent=1)
    return 0
