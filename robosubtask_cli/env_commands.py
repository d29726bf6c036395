"""Simulator commands: ``bench-env`` (speed table) and ``render`` (each task's start and an executed plan)."""

from __future__ import annotations

import argparse
import os
import platform
from collections.abc import Callable
from pathlib import Path
from typing import Any

from robosubtask_cli.progress import add_quiet_option, progress_bar
from robosubtask_io import check_parent_folder, write_json


def register(sub: argparse._SubParsersAction) -> None:
    bench = sub.add_parser(
        "bench-env", help="control steps/s per task with and without a camera, IK time per step"
    )
    bench.add_argument(
        "--tasks", nargs="*", default=None, help="task names (default: all four and the chain scene)"
    )
    bench.add_argument("--steps", type=int, default=300, help="control steps timed per task")
    bench.add_argument("--camera-size", type=int, nargs=2, default=(128, 128), metavar=("W", "H"))
    bench.add_argument("--json", type=Path, default=None, help="write the results here")
    bench.add_argument(
        "--reward-type", default="sparse", help="the envs' reward_type: sparse (default), staged or dense"
    )
    bench.set_defaults(func=_bench_env)

    particles = sub.add_parser(
        "bench-particles",
        help="what pick & pour's liquid particles cost: physics per step in a demonstration and an execution",
    )
    particles.add_argument("--episodes", type=int, default=3, help="episodes (seeds from --seed)")
    particles.add_argument("--seed", type=int, default=0)
    particles.add_argument("--perception", default="camera", choices=("camera", "ground_truth"))
    particles.add_argument("--json", type=Path, default=None, help="write the results here")
    particles.set_defaults(func=_bench_particles)

    render = sub.add_parser(
        "render", help="render each task's start (PNG) and its plan executed by the skill library (MP4)"
    )
    render.add_argument("--out", type=Path, default=Path("out/render"), help="output folder")
    render.add_argument("--task", default="all", help="a task name or 'all'")
    render.add_argument("--seed", type=int, default=0)
    render.add_argument("--size", type=int, nargs=2, default=(480, 360), metavar=("W", "H"))
    add_quiet_option(render)
    render.set_defaults(func=_render)


def _tasks(names: list[str] | None, scenes: bool = False) -> list[str]:
    """The named tasks, or all four (and the chain scene with ``scenes``)."""
    from robosubtask_env.tasks import SCENES, TASKS, get_task

    if not names or names == ["all"]:
        return [*TASKS, *(SCENES if scenes else ())]
    return [get_task(n).name for n in names]


def _machine() -> dict[str, object]:
    return {"platform": platform.platform(), "cpus": os.cpu_count(), "python": platform.python_version()}


def _bench_env(args: argparse.Namespace) -> int:
    from robosubtask_cli.env_bench import bench_ik, bench_task

    if args.steps < 10:
        raise ValueError(f"--steps must be at least 10, got {args.steps}")
    rows = [
        bench_task(t, args.steps, tuple(args.camera_size), reward_type=args.reward_type).as_dict()
        for t in _tasks(args.tasks, scenes=True)
    ]
    ik = bench_ik()
    reward = args.reward_type != "sparse"
    head = f" {'reward ms/step':>15}" if reward else ""
    print(
        f"{'task':<12} {'steps/s':>9} {'steps/cpu s':>12} {'steps/s+cam':>12} {'physics ms/step':>16}{head}"
    )
    for r in rows:
        print(
            f"{r['task']:<12} {r['steps_per_s']:>9.0f} {r['steps_per_cpu_s']:>12.0f} "
            f"{r['steps_per_s_camera']:>12.0f} {r['physics_ms']:>16.2f}"
            + (f" {r['reward_ms']:>15.3f}" if reward else "")
        )
    print(f"IK step: median {ik['ik_median_ms']:.3f} ms, p95 {ik['ik_p95_ms']:.3f} ms (mink + daqp)")
    if args.json is not None:
        write_json(
            args.json,
            {
                "tasks": rows,
                **ik,
                "camera": rows[0]["camera"] if rows else "",
                "reward_type": args.reward_type,
                "machine": _machine(),
            },
        )
    return 0


def _bench_particles(args: argparse.Namespace) -> int:
    from robosubtask_cli.particle_bench import VARIANTS, pour_episode, summarise

    if args.episodes < 1:
        raise ValueError(f"--episodes must be at least 1, got {args.episodes}")
    if args.json is not None:
        check_parent_folder(args.json, "--json")
    episodes = [pour_episode(args.seed + i, args.perception).as_dict() for i in range(args.episodes)]
    summary = summarise(episodes)
    probes = "  ".join(f"{'us ' + v:>24}" for v in VARIANTS)
    print(
        "cpu s: the phase's process CPU (the step probes included); us: thread CPU per mj_step; probes: the same"
    )
    print(
        "states stepped once more on the model as is, without particle-particle contacts, without particle contacts"
    )
    print(
        f"{'phase':<14} {'cpu s':>6} {'physics s':>9} {'steps':>6} {'us/step':>7} {'contacts':>8} {'p-p':>5} {'p-other':>7} "
        f"{'awake p':>7}  {probes}"
    )
    for phase, row in summary["phases"].items():
        cells = "  ".join(f"{row['probe_us ' + v]:>24.1f}" for v in VARIANTS)
        print(
            f"{phase:<14} {row['cpu_s']:>6.2f} {row['physics_cpu_s']:>9.2f} {row['steps']:>6.0f} {row['us_per_step']:>7.1f} "
            f"{row['contacts']:>8.1f} {row['particle_particle']:>5.1f} {row['particle_other']:>7.1f} "
            f"{row['awake_particles']:>7.1f}  {cells}"
        )
    for name, m in summary["margins"].items():
        print(
            f"{name}: in target {m['in_target']} (min {m['min_in_target']:.2f}, needs >= {m['needs_in']}), "
            f"spilled {m['spilled']} (max {m['max_spilled']:.2f}, needs <= {m['needs_spilled']})"
        )
    print(f"execution success {summary['successes']}/{len(episodes)}")
    if args.json is not None:
        write_json(args.json, {"episodes": episodes, **summary, "machine": _machine()})
    return 0


def _recorder(frames: list, bar) -> Callable[[Any], None]:
    """An ``on_step`` callback that keeps each rendered frame and advances the progress bar."""

    def record(env: Any) -> None:
        frames.append(env.render())
        bar.update()

    return record


def _render(args: argparse.Namespace) -> int:
    """Each task's start and its ground-truth plan executed by the skill library with camera perception."""
    from robosubtask_cli.showcase import write_start_and_motion
    from robosubtask_env.env import RoboSubtaskEnv
    from robosubtask_env.subtasks import TASK_SEQUENCES
    from skills.executor import execute_plan

    tasks = _tasks(None if args.task == "all" else [args.task])
    for i, task in enumerate(tasks, start=1):
        env = RoboSubtaskEnv(
            task, action_mode="ee_abs", render_mode="rgb_array", render_size=tuple(args.size)
        )
        env.reset(seed=args.seed)
        frames = [env.render()]
        desc = f"render {task} ({i}/{len(tasks)})"
        with progress_bar(None, desc, args.quiet, unit=" steps") as bar:  # control steps so far
            try:
                result = execute_plan(
                    env, TASK_SEQUENCES[task], seed=args.seed, on_step=_recorder(frames, bar)
                )
            finally:
                env.close()
        png, mp4 = write_start_and_motion(frames, args.out, task, env.metadata["render_fps"])
        cause = "" if result.success else f" ({result.failure})"
        print(f"{task:<12} success={result.success}{cause}  start {png}  motion {mp4} ({len(frames)} frames)")
    return 0
