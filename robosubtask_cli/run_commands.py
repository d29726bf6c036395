"""``robosubtask run``: the main job — a demonstration video to a judged robot execution, per task.

Without ``--video`` the simulated human demonstrates each task (layout from ``--seed``); ``--chain LEN`` a
chain of LEN tasks in the chain scene, read and executed in the chain env (:mod:`robosubtask.chain_episode`).
With ``--video`` a given video is imitated: with ``--task``, as that task; otherwise read as a chain, and a
one-task reading that settles no chain-scene instance runs the single-task path as before
(:func:`robosubtask.chain_episode.run_video_episode`). Each task (a chain: ``chain``) gets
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

from robosubtask_cli.pipeline_options import (
    add_chain_checkpoint_argument,
    add_variation_options,
    add_video_options,
    chain_checkpoint_of,
    video_limits,
)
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
    p.add_argument(
        "--chain",
        type=int,
        default=None,
        metavar="LEN",
        help="demonstrate a chain of LEN (1-4) tasks in the chain scene and execute the chain read from it",
    )
    p.add_argument(
        "--reading",
        choices=("video", "oracle"),
        default="video",
        help="chains: read from the video (default) or ORACLE: the demonstration's own chain (execution alone)",
    )
    p.add_argument("--checkpoint", default=None, help="segmenter checkpoint (default: the shipped one)")
    add_chain_checkpoint_argument(p)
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
    """``segmentation.png`` (a chain's task boundaries drawn on its bars) and ``report.json`` of a finished
    episode into its working folder."""
    from segmenter.plot import plot_segmentation

    bounds = {
        "predicted": [a for a, _ in getattr(report, "task_spans", None) or []][1:],
        "demonstrated": [a for a, _ in getattr(report, "demonstrated_spans", None) or []][1:],
    }
    if report.labels:
        truth = report.demonstrated_labels
        if truth is not None and len(truth) == len(report.labels):
            plot_segmentation(
                workdir / "segmentation.png",
                truth,
                {"predicted": report.labels},
                classes,
                first_row="demonstrated",
                boundaries=bounds,
            )
        else:
            plot_segmentation(
                workdir / "segmentation.png",
                report.labels,
                {},
                classes,
                first_row="predicted",
                boundaries=bounds,
            )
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
    if getattr(report, "chain", None) and report.plan:
        plan = "; ".join(
            f"{c['task']}({', '.join(str(v) for k, v in c.items() if k != 'task')})" for c in report.chain
        )
    note = f"[{report.failure['stage']}] {report.failure['reason']}" if report.failure else plan
    if getattr(report, "low_confidence", False):
        note += " (low-confidence chain parse)"
    imitated = "-" if report.imitated is None else str(report.imitated)
    return (
        f"{report.task or '-':<11} {str(report.success):>7} {imitated:>8} "
        f"{report.timings.get('total', 0.0):>7.1f}  {note}"
    )


def run_run(args: argparse.Namespace) -> int:
    """Run the episodes; see the module docstring for files and exit codes."""
    from robosubtask.chain_episode import chain_dataset_truth
    from robosubtask.pipeline import Pipeline, dataset_truth
    from segmenter.inference import Segmenter

    if args.task not in TASK_CHOICES:
        raise ValueError(f"unknown task {args.task!r}; choose from {', '.join(TASK_CHOICES)}")
    check_chain_options(args)
    truth = None
    limits = video_limits(args)
    if args.video is not None:
        check_video(args.video, limits.get("max_seconds"))
        # a chain file that does not read (an unknown instance, ...) or labels that make no plan: bad input
        truth = chain_dataset_truth(args.video) if args.task == "all" else None
        truth = truth or dataset_truth(args.video)
        if args.reading == "oracle" and getattr(truth, "chain", None) is None:
            raise ValueError(
                f"--reading oracle needs a chain dataset video (its chains/<id>.json): {args.video}"
            )
    segmenter = Segmenter.from_checkpoint(args.checkpoint)
    chains = args.chain is not None or (args.video is not None and args.task == "all")
    pipeline = Pipeline(
        segmenter,
        chain_segmenter=Segmenter.from_checkpoint(chain_checkpoint_of(args)) if chains else None,
        perception=args.perception,
        retry=not args.no_retry,
        on_stage=stage_printer(args.quiet),
        demo_variation=args.variation,
        scene_variation=args.scene_variation,
        video_options=limits,
    )
    if args.chain is not None:
        tasks: list[str | None] = [f"chain{args.chain}"]
    elif args.video is not None:
        tasks = [None if args.task == "all" else args.task]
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
            report = _run_one(args, pipeline, task, workdir, truth)
            if args.video is not None and report.failure and report.failure["stage"] == "segmentation":
                raise ValueError(report.failure["reason"])  # unreadable, cut off: bad input, whatever --task
            if args.video is not None and task is None and report.plan is None and not _read_chain(report):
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


def check_chain_options(args: argparse.Namespace) -> None:
    """``--chain`` is 1-4 and excludes ``--video`` and ``--task``; ``--reading oracle`` needs a known chain.

    Raises:
        ValueError: naming the option at fault.
    """
    from robosubtask_env.chain import MAX_TASKS, MIN_TASKS

    if args.chain is not None:
        if not MIN_TASKS <= args.chain <= MAX_TASKS:
            raise ValueError(f"--chain must be {MIN_TASKS}-{MAX_TASKS} tasks, got {args.chain}")
        if args.video is not None or args.task != "all":
            raise ValueError("--chain demonstrates a chain itself: it takes neither --video nor --task")
    elif args.reading == "oracle" and args.video is None:
        raise ValueError("--reading oracle is for chains: give --chain LEN or a chain dataset video")


def _read_chain(report: Any) -> bool:
    """A chain episode that got as far as a decoded chain (its stop is a failure, not bad input)."""
    return bool(getattr(report, "chain", None)) and (report.failure or {}).get("stage") != "parse"


def _run_one(args: argparse.Namespace, pipeline: Any, task: str | None, workdir: Path, truth: Any) -> Any:
    """One episode: a simulated chain (``--chain``), a given video by the decision rule
    (:func:`robosubtask.chain_episode.run_video_episode`), or a simulated single task."""
    from robosubtask.chain_episode import run_chain_episode, run_video_episode

    if args.chain is not None:
        return run_chain_episode(pipeline, args.chain, args.seed, workdir, record=True, reading=args.reading)
    if args.video is None:
        return pipeline.run(task, args.seed, workdir, record=True)
    if args.reading == "oracle":
        return run_chain_episode(pipeline, None, args.seed, workdir, args.video, True, truth, "oracle")
    return run_video_episode(pipeline, args.video, args.seed, workdir, record=True, task=task)
