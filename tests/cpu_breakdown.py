"""Where an episode's CPU goes: process CPU seconds (all threads) per stage and per hot function.

    python tests/cpu_breakdown.py pick_pour 0 1      # from-video episodes (Pipeline.run, as `benchmark` times it)
    python tests/cpu_breakdown.py chain 3 0 1        # chain demonstrations (rendered) + chain executions (camera)

Run it from the tree to measure (``PYTHONPATH`` set to it). The named functions are wrapped with
``time.process_time`` (no profiler: the Python-heavy parts are not inflated); a function's time is listed under the
stage it ran in (``demonstration``, ``encode``, ``features``, ``segmentation``, ``execution``, ``chain_demo``). A
wrapped function's time includes the wrapped functions it calls (``env_step`` includes its ``mj_step``).
"""

from __future__ import annotations

import functools
import os
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path
from typing import Any

import mujoco

os.environ.setdefault("MUJOCO_GL", "egl")
TOTAL: dict[str, float] = defaultdict(float)
CALLS: dict[str, int] = defaultdict(int)
STAGE = ["other"]


def wrap(owner: Any, name: str, label: str | None = None, stage: bool = False) -> None:
    """Replace ``owner.name`` by a wrapper that adds its CPU time to ``TOTAL`` (a stage: under its own name)."""
    fn, label = getattr(owner, name), label or name

    @functools.wraps(fn)
    def timed(*args: Any, **kwargs: Any) -> Any:
        key = label if stage else f"{STAGE[-1]}/{label}"
        if stage:
            STAGE.append(label)
        t0 = time.process_time()
        try:
            return fn(*args, **kwargs)
        finally:
            TOTAL[key] += time.process_time() - t0
            CALLS[key] += 1
            if stage:
                STAGE.pop()

    setattr(owner, name, timed)


def instrument() -> None:
    import robosubtask_env.demonstrator as demo_pkg
    import skills.executor as executor
    from robosubtask import pipeline
    from robosubtask_env import cameras, env, ik
    from robosubtask_env.demonstrator import chain_demo, demonstrate, hand, trajectory
    from skills import dmp_core, pixel_detector

    for name in ("mj_step", "mj_forward", "mj_kinematics"):
        wrap(mujoco, name)
    for owner in (demonstrate, demo_pkg):
        wrap(owner, "record_demonstration", "demonstration", stage=True)
    wrap(chain_demo, "record_chain_demonstration", "chain_demo", stage=True)
    wrap(demo_pkg, "write_video", "encode", stage=True)
    wrap(pipeline.Pipeline, "features", stage=True)
    wrap(executor, "execute_plan", "execution", stage=True)
    for kind in ("rgb", "depth", "segmentation"):
        wrap(cameras.CameraRig, kind, f"render_{kind}")
    wrap(ik.ArmIK, "solve", "ik")
    wrap(dmp_core.DMPBase, "step", "dmp")
    wrap(trajectory.Trajectory, "pose", "traj_pose")
    wrap(hand.HandPoser, "set_fingers")
    wrap(hand.HandPoser, "set_palm")
    wrap(pixel_detector.ColourDepthDetector, "detect_all")
    wrap(env.RoboSubtaskEnv, "step", "env_step")
    wrap(env.RoboSubtaskEnv, "_info", "env_info")
    wrap(env.RoboSubtaskEnv, "_observation", "env_obs")


def from_video(task: str, seeds: list[int]) -> None:
    from robosubtask.pipeline import Pipeline
    from robosubtask_cli.bench_workers import worker_tools

    segmenter, library = worker_tools(None)
    wrap(type(segmenter), "segment", "segmentation", stage=True)
    pipe = Pipeline(segmenter, library, perception="camera", retry=True)
    for seed in seeds:
        c0, children0 = time.process_time(), sum(os.times()[2:4])
        with tempfile.TemporaryDirectory() as tmp:
            report = pipe.run(task, seed, Path(tmp))
        children = sum(os.times()[2:4]) - children0
        print(
            f"seed {seed}: {time.process_time() - c0:.2f} CPU s (+{children:.2f} in child processes: the encoder)"
            f", success {report.success}",
            flush=True,
        )


def chain(length: int, seeds: list[int]) -> None:
    from robosubtask_cli.chain_rollout import chain_episode
    from robosubtask_env.demonstrator import chain_demo

    for seed in seeds:
        c0 = time.process_time()
        chain_demo.record_chain_demonstration(length, seed, 160, 120)
        c1 = time.process_time()
        row = chain_episode((length, seed, "camera", None, False))
        print(
            f"seed {seed}: demonstration {c1 - c0:.2f} CPU s, execution {time.process_time() - c1:.2f}, "
            f"success {row['success']}",
            flush=True,
        )


def main(argv: list[str]) -> None:
    instrument()
    if argv[0] == "chain":
        seeds = [int(s) for s in argv[2:]]
        chain(int(argv[1]), seeds)
    else:
        seeds = [int(s) for s in argv[1:]]
        from_video(argv[0], seeds)
    print("CPU s / episode   calls / episode   stage/function")
    for key in sorted(TOTAL, key=lambda k: -TOTAL[k]):
        print(f"{TOTAL[key] / len(seeds):15.3f} {CALLS[key] / len(seeds):17.0f}   {key}")


if __name__ == "__main__":
    main(sys.argv[1:])
