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
from pathlib import Path
from typing import Any

from robosubtask_cli.pipeline_options import add_video_options
from robosubtask_io import check_parent_folder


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
    p.add_argument("--perception", choices=("camera", "oracle", "ground_truth"), default="camera")
    p.add_argument(
        "--extractor", default=None, help="feature extractor (default: the one the checkpoint was trained on)"
    )
    p.add_argument("--median-window", type=int, default=3)
    p.add_argument("--library", default=None, metavar="DIR", help="skill library folder (default: built-in)")
    p.add_argument("--json", default=None, metavar="PATH", help="write the per-video report here")
    p.add_argument(
        "--video",
        default=None,
        metavar="DIR",
        help="record each execution as DIR/<video name>.mp4 (and with its video: <video name>.side_by_side.mp4)",
    )
    add_video_options(p)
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
    pipeline: Any,
    seed: int,
    args: argparse.Namespace,
    truth: tuple[str, list[str], list[str]] | None = None,
) -> dict:
    """Segment, plan and execute one video with the ``run`` pipeline; the report row.

    ``truth``: the demonstrated (task, steps, frame labels), from :func:`~robosubtask.pipeline.dataset_truth`,
    to judge ``imitated`` by. A video that cannot be read or planned is a row with ``error``, not an exception.
    """
    import shutil
    import tempfile

    from skills.plan import collapse

    record = getattr(args, "video", None) is not None
    with tempfile.TemporaryDirectory(prefix="robosubtask-imitate-") as tmp:
        report = pipeline.run(None, seed, Path(tmp), video=video, record=record, truth=truth)
        recording = Path(tmp) / "execution.mp4"
        row: dict[str, Any] = {"video": str(video), "seed": seed}
        if record and recording.is_file():
            row["recording"] = str(Path(args.video) / f"{video.stem}.mp4")
            shutil.move(recording, row["recording"])
        if record and report.side_by_side is not None:
            row["side_by_side"] = str(Path(args.video) / f"{video.stem}.side_by_side.mp4")
            shutil.move(Path(tmp) / report.side_by_side, row["side_by_side"])
    failure = report.failure
    error = None
    if failure is not None:
        cause = {"segmentation": "unreadable video", "plan": "no valid plan"}.get(
            failure["stage"], failure["stage"]
        )
        error = f"{cause}: {failure['reason']}"
    row.update(
        source=report.source,
        task=report.plan["task"] if report.plan else None,
        sequence=report.plan["steps"] if report.plan else [s.label for s in collapse(report.labels)],
        success=report.success,
        error=error,
        failure=failure,
        wall_s=report.timings["total"],
    )
    if report.plan is not None:  # it was executed (well or not)
        row["execution"] = {
            "control_steps": report.control_steps,
            "steps": report.steps,
            "predicates": report.predicates,
        }
    if truth is not None:
        row["demo_task"], row["demo_sequence"], row["imitated"] = truth[0], truth[1], bool(report.imitated)
    return row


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
    if args.json is not None:
        check_parent_folder(args.json, "--json")
    from robosubtask.pipeline import Pipeline, dataset_truth
    from robosubtask_cli.pipeline_options import video_limits
    from robosubtask_io import write_json
    from segmenter.inference import Segmenter
    from skills.library import SkillLibrary, default_library

    limits = video_limits(args)  # a bad limit fails before any video
    videos = _inputs(args)
    demos = [dataset_truth(v) for v in videos]  # bad ground truth fails here, before any execution
    segmenter = Segmenter.from_checkpoint(checkpoint_path(args), extractor=args.extractor)
    library = SkillLibrary.load(args.library) if args.library else default_library()
    pipeline = Pipeline(
        segmenter, library, perception=args.perception, median_window=args.median_window, video_options=limits
    )
    if args.video is not None:
        Path(args.video).mkdir(parents=True, exist_ok=True)
    rows: list[dict[str, Any]] = []
    print(f"{'video':<28} {'task':<11} {'success':>7} {'wall s':>6}  sequence / failure")
    for i, video in enumerate(videos):
        row = imitate_video(video, pipeline, args.seed + i, args, demos[i])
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
