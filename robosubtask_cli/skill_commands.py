"""Plan commands: ``robosubtask plan`` (frame labels -> validated plan) and ``robosubtask execute`` (a plan
file -> one robot execution judged by the env).

``plan`` reads either a labels file (one label per line) or the JSON that ``robosubtask segment --json``
writes (``{video: {"frame_labels": [...], "sequence": [...]}}``): a JSON with one video is planned directly;
with several, ``--video NAME`` picks the one to plan (a plan is one task, so they are not merged). The
printed plan is what ``execute`` reads back.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from robosubtask_cli.progress import add_quiet_option, progress_bar
from robosubtask_io import check_parent_folder

#: Exit status of ``execute`` for a plan that ran but did not achieve its task.
EXIT_FAILED = 1
#: Exit status for bad input (missing or malformed file, invalid plan, missing output folder).
EXIT_BAD_INPUT = 2


def register(subparsers: Any) -> None:
    """Add the ``plan`` and ``execute`` commands to the ``robosubtask`` parser."""
    parser = subparsers.add_parser(
        "plan",
        help="validate frame-level sub-task labels and print the plan as JSON",
        description=(
            "Read LABELS_FILE (one sub-task label per line, MS-TCN groundTruth style, or the JSON written by "
            "`robosubtask segment --json`), make the labels canonical, optionally median-filter them, "
            "collapse repetitions and check the steps against the task grammars. Prints "
            '{"task": ..., "steps": [...], "segments": [...]} on stdout (the input of `robosubtask '
            "execute`); an invalid plan or a missing file exits with code 2 and the reason on stderr."
        ),
    )
    parser.add_argument(
        "labels_file", metavar="LABELS_FILE", help="labels file (one per line) or `segment --json` output"
    )
    parser.add_argument(
        "--task", default=None, help="expected task (pick_place, pick_pour, pick_give, cleaning)"
    )
    parser.add_argument("--median", type=int, default=None, metavar="K", help="odd median-filter width")
    parser.add_argument(
        "--video",
        default=None,
        metavar="NAME",
        help="which video of a `segment --json` file to plan (needed when it holds several)",
    )
    parser.set_defaults(func=run_plan)

    ex = subparsers.add_parser(
        "execute",
        help="execute a plan file (from `robosubtask plan`) with the skill library and judge it",
        description=(
            "Read PLAN (the JSON `robosubtask plan` prints: task and steps; or a task chain, "
            '{"chain": [{"task": "pick_give", "object": "box"}, ...]} or {"chain": "pick_give(box); '
            'cleaning(dirt_left)"}, run in the chain env), check it against the task grammar, execute it with '
            "the skill library in the task's env on the layout drawn from --seed "
            "and print whether the env's predicates judge it a success. Exit 0 on success, 1 on a failed "
            "execution, 2 on bad input."
        ),
    )
    ex.add_argument("plan_file", metavar="PLAN", help="plan JSON written by `robosubtask plan`")
    ex.add_argument("--seed", type=int, default=0, help="layout seed of the episode")
    ex.add_argument("--perception", choices=("camera", "oracle", "ground_truth"), default="camera")
    ex.add_argument("--library", default=None, metavar="DIR", help="skill library folder (default: built-in)")
    ex.add_argument("--video", default=None, metavar="OUT.mp4", help="record the execution here")
    ex.add_argument("--json", default=None, metavar="OUT", help="write the execution report here")
    add_quiet_option(ex)
    ex.set_defaults(func=run_execute)


def segment_json_labels(data: dict[str, Any], source: str, video: str | None) -> list[str]:
    """The frame labels of one video of a ``segment --json`` report.

    Raises:
        ValueError: for a JSON of another shape, an unknown ``video``, or several videos and no ``video``.
    """
    entries = {k: v for k, v in data.items() if isinstance(v, dict) and "frame_labels" in v}
    if not entries or len(entries) != len(data):
        raise ValueError(
            f"{source}: expected the JSON of `robosubtask segment --json` "
            '({video: {"frame_labels": [...], "sequence": [...]}})'
        )
    if video is None:
        if len(entries) > 1:
            raise ValueError(
                f"{source} holds {len(entries)} videos; choose one with --video ({', '.join(entries)})"
            )
        video = next(iter(entries))
    if video not in entries:
        raise ValueError(f"{source} has no video {video!r}; it holds {', '.join(entries)}")
    labels = entries[video]["frame_labels"]
    if not isinstance(labels, list) or not labels:
        raise ValueError(f"{source}: video {video!r} has no frame labels")
    return labels


def _read_json(path: Path) -> Any | None:
    """The parsed JSON of ``path`` if its content is a JSON object, else None (a plain labels file)."""
    try:
        text = path.read_text(encoding="utf-8")
    except (UnicodeDecodeError, IsADirectoryError):
        return None
    if not text.lstrip().startswith("{"):
        return None
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"{path} is not valid JSON: {exc}") from exc


def run_plan(args: argparse.Namespace) -> int:
    """Validate the labels and print the plan; 0 on success, 2 on an invalid plan or missing file."""
    from skills.plan import make_plan, plan_from_file

    path = Path(args.labels_file)
    try:
        data = _read_json(path) if path.is_file() else None
        if data is None:
            if args.video is not None:
                raise ValueError("--video NAME applies to the JSON of `robosubtask segment --json` only")
            plan = plan_from_file(path, task=args.task, median=args.median)
        else:
            labels = segment_json_labels(data, str(path), args.video)
            plan = make_plan(labels, task=args.task, median=args.median)
    except (ValueError, FileNotFoundError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    print(json.dumps(plan.to_dict()))
    return 0


def read_plan_file(path: str | Path) -> Any:
    """The validated :class:`~skills.plan.Plan` of a plan JSON: one task's (``{"task", "steps", ...}``) or a
    chain's (``{"chain": [...]}`` or ``{"chain": "pick_give(box); cleaning(dirt_left)"}``, optionally with the
    ``steps`` they must spell out).

    Raises:
        FileNotFoundError: if the file is missing.
        ValueError: for a file that is not such a JSON, steps that do not make a valid plan of the task, or an
            invalid chain (an unknown instance, an argument of the wrong kind, ...).
    """
    from skills.plan import chain_plan, make_plan

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"plan file not found: {path}")
    data = _read_json(path)
    if isinstance(data, dict) and "chain" in data:
        steps = data.get("steps")
        if steps is not None and not isinstance(steps, list):
            raise ValueError(f"{path}: 'steps' of a chain's plan must be a list of labels")
        try:
            return chain_plan(data["chain"], steps=steps)
        except ValueError as exc:
            raise ValueError(f"{path}: {exc}") from exc
    if not isinstance(data, dict) or not isinstance(data.get("steps"), list):
        raise ValueError(
            f'{path} is not a plan (the JSON `robosubtask plan` writes: {{"task", "steps"}}, or {{"chain": ...}})'
        )
    try:
        return make_plan(data["steps"], task=data.get("task"), from_frames=False)
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from exc


def _check_output_folders(args: argparse.Namespace) -> None:
    for name in ("video", "json"):
        if getattr(args, name) is not None:
            check_parent_folder(getattr(args, name), f"--{name}")


def run_execute(args: argparse.Namespace) -> int:
    """Execute the plan file; 0 on success, 1 on a failed execution, 2 on bad input."""
    try:
        _check_output_folders(args)
        plan = read_plan_file(args.plan_file)
        from skills.library import SkillLibrary, default_library

        library = SkillLibrary.load(args.library) if args.library else default_library()
    except (ValueError, FileNotFoundError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    from robosubtask_env.demonstrator.video_writer import write_video
    from robosubtask_env.env import RoboSubtaskEnv
    from robosubtask_io import write_json
    from skills.executor import execute_plan

    env = RoboSubtaskEnv(plan.task, action_mode="ee_abs", render_mode="rgb_array" if args.video else None)
    frames: list[Any] = []
    if args.video:  # the start: execute_plan resets with the same seed, so to the same state
        env.reset(seed=args.seed)
        frames.append(env.render())

    with progress_bar(None, f"execute {plan.task}", args.quiet, " steps") as bar:  # control steps so far

        def on_step(e: Any) -> None:
            if args.video:
                frames.append(e.render())
            bar.update()

        try:
            result = execute_plan(
                env, plan, seed=args.seed, library=library, perception=args.perception, on_step=on_step
            )
        finally:
            env.close()
    if args.video:
        write_video(args.video, frames, env.metadata["render_fps"])
    steps = ", ".join(f"{o.skill} {'ok' if o.ok else 'FAILED'}" for o in result.outcomes)
    cause = "" if result.success else f"  ({result.failure})"
    name = plan.task if plan.chain is None else f"chain {plan.chain}"
    print(f"{name} seed {args.seed}: success={result.success}  {steps}  {result.wall_s:.1f} s{cause}")
    if args.json:
        report = {
            "plan_file": str(args.plan_file),
            "seed": args.seed,
            "video": args.video,
            **result.to_dict(),
        }
        write_json(args.json, report, make_parents=False, indent=1)
    return 0 if result.success else EXIT_FAILED
