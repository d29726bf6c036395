"""``robosubtask imitate``: from a demonstration video to a robot execution.

For every video: extract the features, segment them with a trained checkpoint (median filter, then
repetition collapse), turn the frame labels into a plan checked against the task grammar (the task is
inferred from the steps), execute the plan with the skill library in that task's env on a seeded layout and
report whether the env's predicates judge it a success. A video whose labels make no valid plan is reported
with the reason and nothing is executed for it; so is a video that cannot be read, and the batch goes on.
The JSON report is rewritten (atomically) after every video, so an interrupted batch keeps its finished
rows. The exit status is 0 when every video was executed successfully, 1 when one was not, 2 on bad input
found before the batch starts. When the video sits in a dataset folder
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
    p.add_argument("videos", nargs="*", metavar="VIDEO", help="video files, or folders of videos")
    p.add_argument(
        "--data", default=None, metavar="DIR", help="take the videos of a dataset split (with --split)"
    )
    p.add_argument(
        "--split", default="test", metavar="NAME", help="split of --data: DIR/splits/NAME.split1.bundle"
    )
    p.add_argument(
        "--checkpoint",
        default=None,
        help="segmenter checkpoint (default: the shipped one, segmenter/weights)",
    )
    p.add_argument("--seed", type=int, default=0, help="layout seed of the first video")
    p.add_argument("--perception", choices=("camera", "ground_truth"), default="camera")
    p.add_argument(
        "--extractor", default=None, help="feature extractor (default: the one the checkpoint was trained on)"
    )
    p.add_argument("--median-window", type=int, default=3)
    p.add_argument("--library", default=None, metavar="DIR", help="skill library folder (default: built-in)")
    p.add_argument("--json", default=None, metavar="PATH", help="write the per-video report here")
    p.add_argument(
        "--video", default=None, metavar="DIR", help="record each execution as DIR/<video name>.mp4"
    )
    p.set_defaults(func=run_imitate)


def checkpoint_path(args: argparse.Namespace) -> str:
    """The checkpoint to load: ``--checkpoint``, else the shipped one (FileNotFoundError if it is missing)."""
    from segmenter.shipped import default_checkpoint

    return str(args.checkpoint or default_checkpoint())


def split_videos(data: str | Path, split: str) -> list[Path]:
    """The videos of ``split`` of the dataset folder ``data`` (``DIR/videos/<id>.<ext>`` for each
    ``<id>.txt`` listed in ``DIR/splits/<split>.split1.bundle``).

    Raises:
        FileNotFoundError: for a missing bundle or a listed video that is not in ``DIR/videos``.
        ValueError: for an empty bundle.
    """
    from segmenter.data import read_bundle, split_path, video_stem
    from segmenter.extract.video import VIDEO_SUFFIXES

    root = Path(data)
    out = []
    for entry in read_bundle(split_path(root, split)):
        stem = video_stem(entry)
        found = [root / "videos" / f"{stem}{ext}" for ext in VIDEO_SUFFIXES]
        found = [f for f in found if f.is_file()]
        if not found:
            raise FileNotFoundError(f"video {stem} of split {split} not found in {root / 'videos'}")
        out.append(found[0])
    return out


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
    row: dict[str, Any] = {"video": str(video), "seed": seed, "sequence": []}
    if demo is not None:
        row["demo_task"], row["demo_sequence"] = demo
    try:
        extractor = args.extractor or getattr(segmenter, "extractor", "grid")
        seg = segmenter.segment(_video_features(video, extractor), args.median_window, str(video))
        row["sequence"] = seg.sequence
        plan = make_plan(seg.frame_labels)
    except (PlanError, ValueError, FileNotFoundError) as exc:
        cause = "no valid plan" if isinstance(exc, PlanError) else "unreadable video"
        row.update(task=None, success=False, error=f"{cause}: {exc}")
        if demo is not None:
            row["imitated"] = False
        row["wall_s"] = time.perf_counter() - t0
        return row
    record = getattr(args, "video", None) is not None
    env = RoboSubtaskEnv(plan.task, action_mode="ee_abs", render_mode="rgb_array" if record else None)
    frames: list[Any] = []
    try:
        result = execute_plan(
            env,
            plan,
            seed=seed,
            library=library,
            perception=args.perception,
            on_step=(lambda e: frames.append(e.render())) if record else None,
        )
    finally:
        env.close()
    if record and frames:
        from robosubtask_env.demonstrator.video_writer import write_video

        row["recording"] = str(Path(args.video) / f"{video.stem}.mp4")
        write_video(row["recording"], frames, env.metadata["render_fps"])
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


def _report(args: argparse.Namespace, rows: list[dict], total: int) -> dict[str, Any]:
    """The JSON report of the rows done so far (``complete`` once all ``total`` videos are in)."""
    successes = sum(r["success"] for r in rows)
    judged = [r for r in rows if "imitated" in r]
    return {
        "checkpoint": str(checkpoint_path(args)),
        "perception": args.perception,
        "videos": len(rows),
        "total_videos": total,
        "complete": len(rows) == total,
        "successes": successes,
        "success_rate": successes / len(rows) if rows else 0.0,
        "with_ground_truth": len(judged),
        "imitated": sum(r["imitated"] for r in judged),
        "rows": rows,
    }


def _inputs(args: argparse.Namespace) -> list[Path]:
    """The videos named on the command line and those of ``--data``'s ``--split``."""
    if not args.videos and args.data is None:
        raise ValueError("name demonstration videos (VIDEO...) or a dataset split (--data DIR --split NAME)")
    videos = collect_videos(args.videos) if args.videos else []
    if args.data is not None:
        videos.extend(split_videos(args.data, args.split))
    return videos


def run_imitate(args: argparse.Namespace) -> int:
    """Run every video, print one line each and a total; 0 if all succeeded, 1 if not, 2 on bad input."""
    if args.json is not None and not Path(args.json).resolve().parent.is_dir():
        print(f"error: folder for --json does not exist: {Path(args.json).resolve().parent}", file=sys.stderr)
        return 2
    from robosubtask_cli.jsonio import write_json
    from segmenter.inference import Segmenter
    from skills.library import SkillLibrary, default_library

    videos = _inputs(args)
    demos = [demonstrated_plan(v) for v in videos]  # bad ground truth fails here, before any execution
    segmenter = Segmenter.from_checkpoint(checkpoint_path(args), extractor=args.extractor)
    library = SkillLibrary.load(args.library) if args.library else default_library()
    if args.video is not None:
        Path(args.video).mkdir(parents=True, exist_ok=True)
    rows: list[dict[str, Any]] = []
    print(f"{'video':<28} {'task':<11} {'success':>7} {'wall s':>6}  sequence / failure")
    for i, video in enumerate(videos):
        row = imitate_video(video, segmenter, args.seed + i, args, library, demos[i])
        rows.append(row)
        if args.json:
            write_json(args.json, _report(args, rows, len(videos)), make_parents=False, indent=1)
        note = row["error"] or " -> ".join(row["sequence"])
        print(
            f"{video.name:<28} {row['task'] or '-':<11} {str(row['success']):>7} {row['wall_s']:>6.1f}  {note}",
            flush=True,
        )
    report = _report(args, rows, len(videos))
    print(f"{report['successes']}/{len(rows)} videos executed successfully")
    if report["with_ground_truth"]:
        print(
            f"{report['imitated']}/{report['with_ground_truth']} executed the demonstrated sub-task sequence "
            "(videos with ground truth)"
        )
    return 0 if report["successes"] == len(rows) else 1
