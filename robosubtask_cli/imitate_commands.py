"""``robosubtask imitate``: from a demonstration video to a robot execution.

For every video: extract the features, segment them with a trained checkpoint (median filter, then
repetition collapse), turn the frame labels into a plan checked against the task grammar (the task is
inferred from the steps), execute the plan with the skill library in that task's env on a seeded layout and
report whether the env's predicates judge it a success. A video whose labels make no valid plan is reported
with the reason and nothing is executed for it. When the video sits in a dataset folder
(``DIR/videos/<id>.mp4`` with ``DIR/groundTruth/<id>.txt``), the plan is also compared with the plan of the
true labels: ``imitated`` is True only for a successful execution of the demonstrated sub-task sequence (a
wrong task executed well is a success of the robot, not an imitation).

This is the one module that joins the segmenter (torch) and the world (MuJoCo).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any


def register(subparsers: Any) -> None:
    """Add the ``imitate`` command to the ``robosubtask`` parser."""
    p = subparsers.add_parser(
        "imitate",
        help="segment demonstration videos, plan, and execute each plan on the robot",
        description=(
            "For each demonstration video (or each video in a folder): features, segmentation with the "
            "checkpoint, plan (task inferred from the steps, checked against the grammar), execution with "
            "the skill library on the layout of --seed (+ i for the i-th video), success judged by the env."
        ),
    )
    p.add_argument("videos", nargs="+", metavar="VIDEO", help="video files, or folders of videos")
    p.add_argument("--checkpoint", required=True, help="segmenter checkpoint (robosubtask train)")
    p.add_argument("--seed", type=int, default=0, help="layout seed of the first video (default 0)")
    p.add_argument("--perception", choices=("camera", "ground_truth"), default="camera")
    p.add_argument("--extractor", default="grid", help="feature extractor the checkpoint was trained on")
    p.add_argument("--median-window", type=int, default=3)
    p.add_argument("--library", default=None, metavar="DIR", help="skill library folder (default: built-in)")
    p.add_argument("--json", default=None, metavar="PATH", help="write the per-video report here")
    p.set_defaults(func=run_imitate)


def collect_videos(inputs: list[str]) -> list[Path]:
    """Video files named directly or found (sorted) in the named folders.

    Raises:
        FileNotFoundError: for a path that does not exist or a folder without videos.
        ValueError: for a file that is not a video.
    """
    from segmenter.extract.video import VIDEO_SUFFIXES

    out: list[Path] = []
    for name in inputs:
        path = Path(name)
        if path.is_dir():
            found = sorted(p for p in path.iterdir() if p.suffix.lower() in VIDEO_SUFFIXES)
            if not found:
                raise FileNotFoundError(f"no video ({', '.join(VIDEO_SUFFIXES)}) in {path}")
            out.extend(found)
        elif path.is_file():
            if path.suffix.lower() not in VIDEO_SUFFIXES:
                raise ValueError(f"{path} is not a video ({', '.join(VIDEO_SUFFIXES)})")
            out.append(path)
        else:
            raise FileNotFoundError(f"video not found: {path}")
    return out


def imitate_video(
    video: Path,
    segmenter: Any,
    seed: int,
    args: argparse.Namespace,
    library: Any,
    demo: tuple[str, list[str]] | None = None,
) -> dict:
    """Segment, plan and execute one video; the report row (``success`` False with ``error`` if no plan).

    ``demo``: the demonstrated (task, steps), from :func:`demonstrated_plan`, to judge ``imitated`` by.
    """
    from robosubtask_cli.segmenter_commands import _video_features
    from robosubtask_env.env import RoboSubtaskEnv
    from skills.executor import execute_plan
    from skills.plan import PlanError, make_plan

    t0 = time.perf_counter()
    seg = segmenter.segment(_video_features(video, args.extractor), args.median_window, str(video))
    row: dict[str, Any] = {"video": str(video), "seed": seed, "sequence": seg.sequence}
    if demo is not None:
        row["demo_task"], row["demo_sequence"] = demo
    try:
        plan = make_plan(seg.frame_labels)
    except PlanError as exc:
        row.update(task=None, success=False, error=f"no valid plan: {exc}")
        if demo is not None:
            row["imitated"] = False
        row["wall_s"] = time.perf_counter() - t0
        return row
    env = RoboSubtaskEnv(plan.task, action_mode="ee_abs")
    try:
        result = execute_plan(env, plan, seed=seed, library=library, perception=args.perception)
    finally:
        env.close()
    row.update(task=plan.task, success=result.success, error=result.failure, execution=result.to_dict())
    if demo is not None:
        row["imitated"] = bool(result.success and (plan.task, list(plan.steps)) == demo)
    row["wall_s"] = time.perf_counter() - t0
    return row


def demonstrated_plan(video: Path) -> tuple[str, list[str]] | None:
    """(task, sub-task names) of the true labels of a dataset video, or None when it has no ground truth.

    Raises:
        ValueError: if the ground-truth labels make no valid plan.
    """
    from segmenter.data import read_ground_truth
    from skills.plan import PlanError, make_plan

    truth = video.parent.parent / "groundTruth" / f"{video.stem}.txt"
    if video.parent.name != "videos" or not truth.is_file():
        return None
    try:
        plan = make_plan(read_ground_truth(truth))
    except PlanError as exc:
        raise ValueError(f"{truth}: the ground-truth labels make no valid plan ({exc})") from exc
    return plan.task, list(plan.steps)


def run_imitate(args: argparse.Namespace) -> int:
    """Run every video, print one line each and a total; 0 on completion, 2 on bad input."""
    if args.json is not None and not Path(args.json).resolve().parent.is_dir():
        print(f"error: folder for --json does not exist: {Path(args.json).resolve().parent}", file=sys.stderr)
        return 2
    from robosubtask_cli.jsonio import write_json
    from segmenter.inference import Segmenter
    from skills.library import SkillLibrary, default_library

    videos = collect_videos(args.videos)
    demos = [demonstrated_plan(v) for v in videos]  # bad ground truth fails here, before any execution
    segmenter = Segmenter.from_checkpoint(args.checkpoint)
    library = SkillLibrary.load(args.library) if args.library else default_library()
    rows = []
    print(f"{'video':<28} {'task':<11} {'success':>7} {'wall s':>6}  sequence / failure")
    for i, video in enumerate(videos):
        row = imitate_video(video, segmenter, args.seed + i, args, library, demos[i])
        rows.append(row)
        note = row["error"] or " -> ".join(row["sequence"])
        print(
            f"{video.name:<28} {row['task'] or '-':<11} {str(row['success']):>7} {row['wall_s']:>6.1f}  {note}",
            flush=True,
        )
    successes = sum(r["success"] for r in rows)
    print(f"{successes}/{len(rows)} videos executed successfully")
    judged = [r for r in rows if "imitated" in r]
    imitated = sum(r["imitated"] for r in judged)
    if judged:
        print(
            f"{imitated}/{len(judged)} executed the demonstrated sub-task sequence (videos with ground truth)"
        )
    if args.json:
        report = {
            "checkpoint": str(args.checkpoint),
            "perception": args.perception,
            "videos": len(rows),
            "successes": successes,
            "success_rate": successes / len(rows),
            "with_ground_truth": len(judged),
            "imitated": imitated,
            "rows": rows,
        }
        write_json(args.json, report, make_parents=False, indent=1)
    return 0
