"""``robosubtask run``: the main job — a demonstration video to a judged robot execution, per task.

Without ``--video`` the simulated human demonstrates each task (layout from ``--seed``); with ``--video`` a
given video is imitated (its task inferred from the labels unless ``--task`` names one). Each task gets
``OUT/<task>/`` with ``report.json``, ``demo.mp4``, ``execution.mp4``, ``side_by_side.mp4`` (both, labelled:
:mod:`robosubtask.side_by_side`) and ``segmentation.png``, written in a hidden temporary folder that
replaces the old one only when complete. Exit status: 0 when every episode succeeded, 1 when one failed, 2 on
bad input (not a video, unreadable checkpoint, unknown task, a video whose labels make no task) with nothing
written.
"""

from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path
from typing import Any

from robosubtask_cli.pipeline_options import add_variation_options, add_video_options, video_limits
from robosubtask_io import partial_name, write_json

TASK_CHOICES = ("pick_place", "pick_pour", "pick_give", "cleaning", "all")


def register(subparsers: Any) -> None:
    """Add ``run`` to the ``robosubtask`` parser."""
    p = subparsers.add_parser(
        "run",
        help="demonstration video -> segmentation -> plan -> robot execution -> verdict (the main job)",
        description=(
            "For each task: the simulated human demonstrates it (or --video is imitated), the shipped "
            "segmenter labels every frame, the dispatcher makes a validated plan, the Gen3 executes it on a "
            "fresh layout with camera perception, and the env's predicates judge it. Writes "
            "OUT/<task>/{report.json, demo.mp4, execution.mp4, side_by_side.mp4, segmentation.png}."
        ),
    )
    p.add_argument("--task", default="all", help=f"one of {', '.join(TASK_CHOICES)}")
    p.add_argument("--seed", type=int, default=0, help="episode seed (demonstration and robot layouts)")
    p.add_argument("--video", type=Path, default=None, help="imitate this video instead of a simulated demo")
    p.add_argument("--checkpoint", default=None, help="segmenter checkpoint (default: the shipped one)")
    p.add_argument("--perception", choices=("camera", "oracle", "ground_truth"), default="camera")
    p.add_argument("--out", type=Path, default=Path("out/run"), help="output folder")
    p.add_argument("--no-retry", action="store_true", help="no re-perception and retry of a failed step")
    add_variation_options(p)
    add_video_options(p)
    p.add_argument("--quiet", action="store_true", help="no stage progress on stderr")
    p.set_defaults(func=run_run)


def check_video(path: Path, max_seconds: float | None = None) -> None:
    """Fail early, with the file named, on a path that is not a readable video or is too long.

    Raises:
        FileNotFoundError: a missing file. ValueError: not a video suffix, nothing decodable in it, or longer
            than ``max_seconds`` (None: the reader's default limit).
    """
    from segmenter.extract.video import VIDEO_SUFFIXES, probe_video

    if not path.is_file():
        raise FileNotFoundError(f"video not found: {path}")
    if path.suffix.lower() not in VIDEO_SUFFIXES:
        raise ValueError(f"{path} is not a video ({', '.join(VIDEO_SUFFIXES)})")
    if max_seconds is None:
        probe_video(path)
    else:
        probe_video(path, max_seconds)


def stage_printer(quiet: bool):
    """A ``(task, stage)`` callback that shows the current stage on stderr (one line, or lines if no tty)."""
    if quiet:
        return None
    tty = sys.stderr.isatty()

    def show(task: str, stage: str) -> None:
        end = "\r" if tty else "\n"
        print(f"  {task:<11} {stage:<14}", end=end, file=sys.stderr, flush=True)

    return show


def write_episode_files(report: Any, workdir: Path, classes: list[str]) -> None:
    """``segmentation.png`` and ``report.json`` of a finished episode into its working folder."""
    from segmenter.plot import plot_segmentation

    if report.labels:
        truth = report.demonstrated_labels
        if truth is not None and len(truth) == len(report.labels):
            plot_segmentation(
                workdir / "segmentation.png",
                truth,
                {"predicted": report.labels},
                classes,
                first_row="demonstrated",
            )
        else:
            plot_segmentation(workdir / "segmentation.png", report.labels, {}, classes, first_row="predicted")
    write_json(workdir / "report.json", report.to_dict(), make_parents=False, indent=1)


def publish(workdir: Path, final: Path) -> None:
    """Replace ``final`` by the complete ``workdir`` (a rename; the old folder goes only after it)."""
    old = None
    if final.exists():
        old = final.with_name(f".{final.name}.old-{workdir.name}")
        final.rename(old)
    workdir.rename(final)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def summary_header() -> str:
    return f"{'task':<11} {'success':>7} {'imitated':>8} {'total s':>7}  plan / failure"


def summary_row(report: Any) -> str:
    plan = " -> ".join(report.plan["steps"]) if report.plan else "-"
    note = f"[{report.failure['stage']}] {report.failure['reason']}" if report.failure else plan
    imitated = "-" if report.imitated is None else str(report.imitated)
    return (
        f"{report.task or '-':<11} {str(report.success):>7} {imitated:>8} "
        f"{report.timings.get('total', 0.0):>7.1f}  {note}"
    )


def run_run(args: argparse.Namespace) -> int:
    """Run the episodes; see the module docstring for files and exit codes."""
    from robosubtask.pipeline import Pipeline, dataset_truth
    from segmenter.inference import Segmenter

    if args.task not in TASK_CHOICES:
        raise ValueError(f"unknown task {args.task!r}; choose from {', '.join(TASK_CHOICES)}")
    truth = None
    limits = video_limits(args)
    if args.video is not None:
        check_video(args.video, limits.get("max_seconds"))
        truth = dataset_truth(args.video)
    segmenter = Segmenter.from_checkpoint(args.checkpoint)
    pipeline = Pipeline(
        segmenter,
        perception=args.perception,
        retry=not args.no_retry,
        on_stage=stage_printer(args.quiet),
        demo_variation=args.variation,
        scene_variation=args.scene_variation,
        video_options=limits,
    )
    if args.video is not None:
        tasks: list[str | None] = [None if args.task == "all" else args.task]
    else:
        tasks = [t for t in TASK_CHOICES if t != "all"] if args.task == "all" else [args.task]
    created = not args.out.exists()
    args.out.mkdir(parents=True, exist_ok=True)
    try:
        failed = _run_tasks(args, pipeline, segmenter, tasks, truth)
    except ValueError:
        if created and not any(args.out.iterdir()):
            args.out.rmdir()  # bad input: leave nothing behind
        raise
    print(f"{len(tasks) - failed}/{len(tasks)} episodes succeeded; reports in {args.out}/<task>/report.json")
    return 0 if failed == 0 else 1


def _run_tasks(args: argparse.Namespace, pipeline: Any, segmenter: Any, tasks: list, truth: Any) -> int:
    """Run and publish every task's episode, printing its summary row; returns the number that failed."""
    print(summary_header())
    failed = 0
    for task in tasks:
        workdir = partial_name(args.out / (task or "video"))  # unique; made with the umask's permissions
        workdir.mkdir()
        try:
            report = pipeline.run(task, args.seed, workdir, video=args.video, record=True, truth=truth)
            if args.video is not None and report.failure and report.failure["stage"] == "segmentation":
                raise ValueError(report.failure["reason"])  # unreadable, cut off: bad input, whatever --task
            if args.video is not None and task is None and report.plan is None:
                stage = report.failure["stage"] if report.failure else "plan"
                raise ValueError(
                    f"{args.video}: a video of no known task ({stage}: "
                    f"{report.failure['reason'] if report.failure else 'no plan'})"
                )
            if args.video is not None:
                shutil.copyfile(args.video, workdir / f"demo{args.video.suffix.lower()}")
            write_episode_files(report, workdir, segmenter.classes)
            publish(workdir, args.out / (report.task or "video"))
        finally:
            if workdir.exists():
                shutil.rmtree(workdir, ignore_errors=True)
        if not args.quiet and sys.stderr.isatty():
            print(" " * 30, end="\r", file=sys.stderr)
        print(summary_row(report), flush=True)
        failed += not report.success
    return failed
