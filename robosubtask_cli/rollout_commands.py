"""``robosubtask rollout``: scripted rollouts of each task's ground-truth plan through the dispatcher.

Every episode resets the task env on a new random layout (seed ``--seed + i``), executes the task's
sub-task sequence with the skill library (camera perception by default) and records the env's success
predicate. Prints a table (success rate, per-step failures, wall time) and optionally writes it as JSON and
a video of the first episode of each task.

Also ``robosubtask perception-error`` (camera estimates against the simulator's poses) and
``robosubtask skill-library DIR`` (write the built-in skill library to files).
"""

from __future__ import annotations

import argparse
import os
import platform
import sys
import time
from collections import Counter
from pathlib import Path
from typing import Any

from robosubtask_cli.parallel import add_backend_options
from robosubtask_cli.progress import add_quiet_option
from robosubtask_cli.skill_cache import cached_library as _library
from robosubtask_io import check_parent_folder, write_json

TASK_CHOICES = ("pick_place", "pick_pour", "pick_give", "cleaning", "all")
PERCEPTION_CHOICES = ("camera", "oracle", "ground_truth")


def register(subparsers: Any) -> None:
    """Add the ``rollout`` command to the ``robosubtask`` parser."""
    parser = subparsers.add_parser(
        "rollout",
        help="run scripted episodes of a task's plan and report the success rate",
        description=(
            "Run each task's ground-truth sub-task plan through the dispatcher on random layouts (seed, "
            "seed + 1, ...) and report the success rate judged by the env's predicates, per-step failures "
            "and wall time."
        ),
    )
    parser.add_argument("--task", default=None, choices=TASK_CHOICES, help="task to run, or all four")
    parser.add_argument(
        "--chain",
        type=int,
        default=None,
        metavar="LEN",
        help="instead of --task: chains of LEN tasks (1-4) drawn from each episode's seed in the chain env",
    )
    parser.add_argument("--episodes", type=int, default=10, help="episodes per task (default 10)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the first episode (default 0)")
    parser.add_argument(
        "--perception",
        choices=PERCEPTION_CHOICES,
        default="camera",
        help="goal source: wrist-camera detection from pixels and servoing (default), the same chain on exact "
        "simulator perception (oracle), or simulator poses (ground_truth)",
    )
    parser.add_argument(
        "--variation",
        action="store_true",
        help="reset every episode with the scene variation (lighting, table colour, clutter)",
    )
    parser.add_argument(
        "--library", default=None, metavar="DIR", help="skill library folder (default: built-in)"
    )
    parser.add_argument("--json", default=None, metavar="PATH", help="write the report as JSON here")
    parser.add_argument("--video", default=None, metavar="PATH", help="record the first episode (mp4)")
    add_backend_options(parser)
    add_quiet_option(parser)
    parser.set_defaults(func=run_rollout)

    lib = subparsers.add_parser(
        "skill-library",
        help="write the built-in skill library (DMPs and parameters) into a folder",
        description="Write the eight built-in skills into DIR (library.json plus one JSON file per DMP); "
        "edit or extend it and pass it to `robosubtask rollout --library DIR`.",
    )
    lib.add_argument("folder", metavar="DIR", help="output folder (created if missing)")
    lib.set_defaults(func=run_skill_library)

    perr = subparsers.add_parser(
        "perception-error",
        help="measure the wrist-camera position estimates against the simulator's poses",
        description=(
            "For each task and N random layouts, locate every role with the camera chain (survey, P-law "
            "servoing, box centre, depth, deprojection, camera -> base) and compare with the true pose."
        ),
    )
    perr.add_argument("--episodes", type=int, default=10, help="layouts per task (default 10)")
    perr.add_argument(
        "--perception",
        choices=("camera", "oracle"),
        default="camera",
        help="camera perception mode (default camera)",
    )
    perr.add_argument("--variation", action="store_true", help="reset with the scene variation")
    perr.add_argument("--seed", type=int, default=0, help="seed of the first layout (default 0)")
    perr.add_argument("--json", default=None, metavar="PATH", help="write the errors as JSON here")
    perr.set_defaults(func=run_perception_error)


def _video_path(base: Path, task: str, several: bool) -> Path:
    return base.with_name(f"{base.stem}_{task}{base.suffix or '.mp4'}") if several else base


def rollout_episode(job: tuple[str, int, str, str | None, str | None, bool]) -> dict[str, Any]:
    """One scripted episode of a task's ground-truth plan (module level: it runs in worker processes).

    ``job``: (task, seed, perception, skill library folder or None, mp4 path to record it to or None, scene
    variation on or off).
    """
    import numpy as np

    from robosubtask_env.demonstrator import write_video
    from robosubtask_env.env import RoboSubtaskEnv
    from robosubtask_env.subtasks import TASK_SEQUENCES
    from skills.executor import execute_plan

    task, seed, perception, library, video, variation = job
    env = RoboSubtaskEnv(
        task, action_mode="ee_abs", render_mode="rgb_array" if video else None, variation=variation
    )
    frames: list[Any] = []
    cpu0 = time.process_time()
    try:
        result = execute_plan(
            env,
            TASK_SEQUENCES[task],
            seed=seed,
            library=_library(library),
            perception=perception,
            on_step=(lambda e: frames.append(e.render())) if video else None,
        )
        if frames:
            write_video(video, np.stack(frames), env.metadata["render_fps"])
        cpu_s = round(time.process_time() - cpu0, 3)  # this process's CPU (rendering threads included)
        return {"seed": seed, **result.to_dict(), "cpu_s": cpu_s, "control_dt": env.control_dt}
    finally:
        env.close()


def _run_task(task: str, args: argparse.Namespace, video: Path | None) -> dict[str, Any]:
    from robosubtask_cli.parallel import run_jobs
    from robosubtask_cli.progress import progress_bar

    jobs = [
        (
            task,
            args.seed + i,
            args.perception,
            args.library,
            str(video) if video and i == 0 else None,
            args.variation,
        )
        for i in range(args.episodes)
    ]
    episodes: list[dict[str, Any]] = [{}] * len(jobs)
    with progress_bar(len(jobs), task, args.quiet, unit=" episodes") as bar:
        for i, row in run_jobs(rollout_episode, jobs, workers=args.workers, backend=args.backend):
            episodes[i] = row
            bar.update(1)
    step_failures: Counter[str] = Counter()
    for e in episodes:
        if e["failed_step"] is not None:
            step_failures[e["failed_step"].split(":", 1)[1]] += 1
        elif not e["success"]:
            step_failures["predicates"] += 1
    successes = sum(e["success"] for e in episodes)
    walls = [e["wall_s"] for e in episodes]
    steps = [e["control_steps"] for e in episodes]
    return {
        "episodes": len(episodes),
        "successes": successes,
        "success_rate": successes / len(episodes),
        "mean_wall_s": sum(walls) / len(walls),
        "max_wall_s": max(walls),
        "mean_cpu_s": sum(e["cpu_s"] for e in episodes) / len(episodes),
        "mean_control_steps": sum(steps) / len(steps),
        "mean_sim_s": sum(steps) / len(steps) * episodes[0]["control_dt"],
        "step_failures": dict(step_failures),
        "failures": [{"seed": e["seed"], "cause": e["failure"]} for e in episodes if not e["success"]],
        "episodes_detail": episodes,
    }


def run_rollout(args: argparse.Namespace) -> int:
    """Run the rollouts, print the table, write the JSON; 0 on completion, 2 on bad arguments."""
    if args.episodes < 1:
        print(f"error: --episodes must be at least 1, got {args.episodes}", file=sys.stderr)
        return 2
    for name in ("json", "video"):
        if getattr(args, name) is not None:
            check_parent_folder(getattr(args, name), f"--{name}")
    from robosubtask_cli.parallel import check_backend

    check_backend(args.backend, args.workers)  # ValueError: exit 2 before anything runs
    if (args.task is None) == (args.chain is None):
        print("error: give either --task or --chain LEN", file=sys.stderr)
        return 2
    if args.chain is not None and not 1 <= args.chain <= 4:
        print(f"error: --chain must be 1 to 4 tasks, got {args.chain}", file=sys.stderr)
        return 2
    if args.chain is not None and args.video is not None:
        print("error: --video is for --task rollouts", file=sys.stderr)
        return 2
    try:
        _library(args.library)  # a bad library folder fails here, before any episode
    except (ValueError, FileNotFoundError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if args.chain is not None:
        return _rollout_chains(args)
    tasks = [t for t in TASK_CHOICES if t != "all"] if args.task == "all" else [args.task]
    t0 = time.perf_counter()
    report: dict[str, Any] = {**_report_head(args, f"--task {args.task}"), "tasks": {}}
    print(
        f"{'task':<11} {'episodes':>8} {'success':>8} {'rate':>6} {'wall s/ep':>9} {'cpu s/ep':>8} {'sim s/ep':>8}  "
        "failures"
    )
    for task in tasks:
        video = _video_path(Path(args.video), task, len(tasks) > 1) if args.video else None
        row = _run_task(task, args, video)
        report["tasks"][task] = row
        fails = ", ".join(f"{k} {v}" for k, v in row["step_failures"].items()) or "-"
        print(
            f"{task:<11} {row['episodes']:>8} {row['successes']:>8} {row['success_rate']:>6.2f} "
            f"{row['mean_wall_s']:>9.2f} {row['mean_cpu_s']:>8.2f} {row['mean_sim_s']:>8.1f}  {fails}",
            flush=True,
        )
    report["total_wall_s"] = time.perf_counter() - t0
    if args.json:
        write_json(args.json, report, make_parents=False, indent=1)
    return 0


def _report_head(args: argparse.Namespace, selector: str) -> dict[str, Any]:
    """The report's command line, settings and machine (``selector``: ``--task T`` or ``--chain LEN``)."""
    return {
        "command": f"robosubtask rollout {selector} --episodes {args.episodes} --seed {args.seed} "
        f"--perception {args.perception}" + (" --variation" if args.variation else ""),
        "perception": args.perception,
        "variation": args.variation,
        "seed": args.seed,
        "machine": f"{platform.machine()} {os.cpu_count()} cores, {platform.python_implementation()} "
        f"{platform.python_version()}",
    }


def _rollout_chains(args: argparse.Namespace) -> int:
    from robosubtask_cli.chain_rollout import run_chain_rollout

    t0 = time.perf_counter()
    report = {
        **_report_head(args, f"--chain {args.chain}"),
        "chains": {str(args.chain): run_chain_rollout(args)},
    }
    report["total_wall_s"] = time.perf_counter() - t0
    if args.json:
        write_json(args.json, report, make_parents=False, indent=1)
    return 0


def run_skill_library(args: argparse.Namespace) -> int:
    """Save :func:`skills.library.default_library` into ``args.folder``."""
    from skills.library import default_library

    check_parent_folder(args.folder, "the library")
    index = default_library().save(args.folder)
    print(index)
    return 0


#: Roles measured per task by ``perception-error`` (the dirt spots and the hand are scored separately).
PERCEIVED_ROLES = {
    "pick_place": ("object", "place", "distractor"),
    "pick_pour": ("source", "target", "place"),
    "pick_give": ("object", "hand"),
}


def run_perception_error(args: argparse.Namespace) -> int:
    """Locate each role with the camera and with ground truth; print mean / max error per role (mm)."""
    if args.episodes < 1:
        print(f"error: --episodes must be at least 1, got {args.episodes}", file=sys.stderr)
        return 2
    if args.json:
        check_parent_folder(args.json, "--json")
    import numpy as np

    from robosubtask_env.env import RoboSubtaskEnv
    from skills.library import default_library
    from skills.primitives import CameraGoals, ExecutionContext, GroundTruthGoals, SkillFailure

    survey = default_library().get("reach").dmps["transport"]
    errors: dict[str, list[float]] = {}
    misses: Counter[str] = Counter()
    for task, roles in PERCEIVED_ROLES.items():
        env = RoboSubtaskEnv(task, action_mode="ee_abs", variation=args.variation)
        for i in range(args.episodes):
            for role in roles:  # each role from the ready pose of a fresh reset, as a reach would see it
                obs, info = env.reset(seed=args.seed + i)
                goals = CameraGoals(env, perception=args.perception)
                ctx = ExecutionContext(env=env, goals=goals, obs=obs, info=info, max_steps=10_000)
                ctx.memory.survey_dmp = survey
                try:
                    est = goals.locate(ctx, role).position
                except SkillFailure:
                    misses[f"{task}/{role}"] += 1
                    continue
                finally:
                    goals.close()
                truth = GroundTruthGoals().locate(ctx, role).position
                errors.setdefault(f"{task}/{role}", []).append(float(np.linalg.norm(est - truth)))
        env.close()
    print(f"{'task/role':<22} {'n':>4} {'mean mm':>8} {'max mm':>8} {'missed':>6}")
    table = {}
    for key, errs in errors.items():
        arr = 1000 * np.asarray(errs)
        table[key] = {
            "n": len(errs),
            "mean_mm": float(arr.mean()),
            "max_mm": float(arr.max()),
            "missed": misses[key],
        }
        print(f"{key:<22} {len(errs):>4} {arr.mean():>8.2f} {arr.max():>8.2f} {misses[key]:>6}")
    if args.json:
        write_json(
            args.json,
            {"episodes": args.episodes, "seed": args.seed, "roles": table},
            make_parents=False,
            indent=1,
        )
    return 0
