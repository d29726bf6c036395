"""What the plan-stage reachability check (skills.reachability) costs and what it saves.

Run: ``MUJOCO_GL=egl .venv/bin/python benchmarks/reachability.py [--samples N] [--json out/reachability.json]``.

1. Time per check: tool-down goals where the task layouts put objects, FK poses of random in-limit
   configurations (with orientation, no work surface: every one is reachable, so misses are false negatives),
   and each kind of unreachable goal.
2. The same unreachable goals sent to the skills' transport (``skills.primitives.motion.transport_to``: the
   DMP path tracked by the env's mink IK, then up to 30 settling steps) in the pick & place env: control steps
   and wall time until it gives up, and how far from the goal the pinch site ends.
"""

from __future__ import annotations

import argparse
import json
import pathlib
import time

import mujoco
import numpy as np

from robosubtask_env.env import RoboSubtaskEnv
from robosubtask_env.task import REACH_BAND
from skills.primitives import GroundTruthGoals
from skills.primitives.base import ExecutionContext, SkillFailure
from skills.primitives.motion import fit_transport_dmp, transport_to
from skills.reachability import ReachabilityChecker

DOWN = np.array([0.0, 1.0, 0.0, 0.0])
UP = np.array([0.0, 0.0, 0.0, 1.0])
FORWARD = np.array([np.cos(np.pi / 4), 0.0, np.sin(np.pi / 4), 0.0])


def _yawed_down(yaw: float) -> np.ndarray:
    """Tool down, turned by ``yaw`` about the world z axis."""
    quat = np.empty(4)
    mujoco.mju_mulQuat(quat, np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)]), DOWN)
    return quat


def _timed(checker: ReachabilityChecker, goals: list[tuple[np.ndarray, np.ndarray | None]]) -> dict:
    times, verdicts = [], []
    for pos, quat in goals:
        start = time.perf_counter()
        verdicts.append(checker.reachable(pos, quat).reachable)
        times.append(time.perf_counter() - start)
    ms = 1e3 * np.asarray(times)
    return {
        "goals": len(goals),
        "reachable": int(sum(verdicts)),
        "median_ms": float(np.median(ms)),
        "p95_ms": float(np.percentile(ms, 95)),
        "max_ms": float(ms.max()),
    }


def _unreachable_goals(checker: ReachabilityChecker) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    return {
        "1.2 m away": (np.array([1.2, 0.0, 0.2]), DOWN),
        "5 cm under the table top": (np.array([0.5, 0.0, -0.05]), DOWN),
        "tool up 5 cm over the table": (np.array([0.5, 0.0, 0.05]), UP),
        "edge of the layout band, 30 cm up, tool down": (np.array([0.65, -0.3, 0.3]), DOWN),
        "needs joint 4 past 2.66 rad": (checker.shoulder + [0.2, 0.0, 0.1], FORWARD),
    }


def _transport(goal: np.ndarray, quat: np.ndarray, dmp) -> dict:
    """Run the skills' transport towards ``goal`` in a fresh pick & place episode."""
    env = RoboSubtaskEnv("pick_place", action_mode="ee_abs")
    obs, info = env.reset(seed=0)
    ctx = ExecutionContext(env=env, goals=GroundTruthGoals(), obs=obs, info=info, max_steps=2000)
    start = time.perf_counter()
    failure = ""
    try:
        transport_to(ctx, dmp, goal, quat)
    except SkillFailure as err:
        failure = str(err)
    wall = time.perf_counter() - start
    error = float(np.linalg.norm(ctx.ee_pos - goal))
    env.close()
    return {"control_steps": ctx.steps, "wall_s": wall, "final_error_mm": 1e3 * error, "failure": failure}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=500)
    parser.add_argument("--json", type=pathlib.Path, default=None)
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    table = ReachabilityChecker()
    free = ReachabilityChecker(surface_z=None)

    radius = rng.uniform(*REACH_BAND, args.samples)
    bearing = rng.uniform(-np.pi / 3, np.pi / 3, args.samples)
    task_goals = [
        (np.array([r * np.cos(a), r * np.sin(a), z]), _yawed_down(y))
        for r, a, z, y in zip(
            radius, bearing, rng.uniform(0.02, 0.15, args.samples), rng.uniform(-np.pi, np.pi, args.samples)
        )
    ]
    fk_goals = []
    for q in rng.uniform(free.lower, free.upper, size=(args.samples, 7)):
        pos, rot = free.forward(q)
        quat = np.empty(4)
        mujoco.mju_mat2Quat(quat, rot.flatten())
        fk_goals.append((pos, quat))
    checks = {
        "task-layout goals, tool down (table)": _timed(table, task_goals),
        "FK of random configurations (no table)": _timed(free, fk_goals),
    }
    unreachable = _unreachable_goals(table)
    dmp = fit_transport_dmp()
    rows = []
    for name, (goal, quat) in unreachable.items():
        result = table.reachable(goal, quat)
        repeat = _timed(table, [(goal, quat)] * 20)
        skill = _transport(goal, quat, dmp)
        rows.append({"goal": name, "check_ms": repeat["median_ms"], "check_reason": result.reason, **skill})
    baseline = _transport(np.array([0.5, 0.1, 0.1]), DOWN, dmp)

    print(f"{'checks':<42} {'goals':>6} {'reachable':>9} {'median ms':>10} {'p95 ms':>8} {'max ms':>8}")
    for name, c in checks.items():
        print(
            f"{name:<42} {c['goals']:>6} {c['reachable']:>9} {c['median_ms']:>10.3f} {c['p95_ms']:>8.2f} {c['max_ms']:>8.2f}"
        )
    print(
        f"\n{'unreachable goal':<46} {'check ms':>9} {'transport steps':>15} {'transport s':>11} {'end error mm':>12}"
    )
    for r in rows:
        print(
            f"{r['goal']:<46} {r['check_ms']:>9.3f} {r['control_steps']:>15} {r['wall_s']:>11.2f} {r['final_error_mm']:>12.1f}"
        )
    print(
        f"{'(reachable baseline 0.5, 0.1, 0.1 tool down)':<46} {'':>9} {baseline['control_steps']:>15} {baseline['wall_s']:>11.2f} {baseline['final_error_mm']:>12.1f}"
    )
    for r in rows:
        print(f"- {r['goal']}: check: {r['check_reason']}; transport: {r['failure'] or 'no failure'}")
    if args.json is not None:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        report = {"checks": checks, "unreachable": rows, "reachable_baseline": baseline}
        args.json.write_text(json.dumps(report, indent=2) + "\n")


if __name__ == "__main__":
    main()
