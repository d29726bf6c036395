"""``bench-reachability``: what the plan-stage reachability check (skills.reachability) costs and saves.

1. Time per check: tool-down goals where the task layouts put objects, FK poses of random in-limit
   configurations (with orientation, no work surface: every one is reachable, so misses are false negatives),
   and each kind of unreachable goal.
2. The same unreachable goals sent to the skills' transport (``skills.primitives.motion.transport_to``: the
   DMP path tracked by the env's mink IK, then up to 30 settling steps) in the pick & place env: control steps
   and wall time until it gives up, and how far from the goal the pinch site ends.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

import numpy as np

from robosubtask_io import check_parent_folder, write_json

DOWN = np.array([0.0, 1.0, 0.0, 0.0])
UP = np.array([0.0, 0.0, 0.0, 1.0])
FORWARD = np.array([np.cos(np.pi / 4), 0.0, np.sin(np.pi / 4), 0.0])
#: Repeated checks per unreachable goal (its time is their median).
CHECK_REPEATS = 20


def register(sub: argparse._SubParsersAction) -> None:
    bench = sub.add_parser(
        "bench-reachability",
        help="time of the plan-stage reachability check, and what an unreachable goal costs the transport",
    )
    bench.add_argument("--samples", type=int, default=500, help="goals per kind of reachable goal")
    bench.add_argument("--seed", type=int, default=0, help="seed of the sampled goals")
    bench.add_argument("--json", type=Path, default=None, help="write the results here")
    bench.set_defaults(func=_bench_reachability)


def _yawed_down(yaw: float) -> np.ndarray:
    """Tool down, turned by ``yaw`` about the world z axis."""
    import mujoco

    from robosubtask_env.placement import yaw_quat

    quat = np.empty(4)
    mujoco.mju_mulQuat(quat, yaw_quat(yaw), DOWN)
    return quat


def _timed(checker: Any, goals: list[tuple[np.ndarray, np.ndarray | None]]) -> dict[str, Any]:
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


def _unreachable_goals(checker: Any) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    return {
        "1.2 m away": (np.array([1.2, 0.0, 0.2]), DOWN),
        "5 cm under the table top": (np.array([0.5, 0.0, -0.05]), DOWN),
        "tool up 5 cm over the table": (np.array([0.5, 0.0, 0.05]), UP),
        "edge of the layout band, 30 cm up, tool down": (np.array([0.65, -0.3, 0.3]), DOWN),
        "needs joint 4 past 2.66 rad": (checker.shoulder + [0.2, 0.0, 0.1], FORWARD),
    }


def _transport(goal: np.ndarray, quat: np.ndarray, dmp: Any) -> dict[str, Any]:
    """Run the skills' transport towards ``goal`` in a fresh pick & place episode (seed 0)."""
    from robosubtask_env.env import RoboSubtaskEnv
    from skills.primitives import GroundTruthGoals
    from skills.primitives.base import ExecutionContext, SkillFailure
    from skills.primitives.motion import transport_to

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


def _goals(checkers: tuple[Any, Any], samples: int, seed: int) -> dict[str, list]:
    """Reachable goals of both kinds: where the task layouts put objects (tool down), FK of random postures."""
    import mujoco

    from robosubtask_env.task import REACH_BAND

    rng = np.random.default_rng(seed)
    radius = rng.uniform(*REACH_BAND, samples)
    bearing = rng.uniform(-np.pi / 3, np.pi / 3, samples)
    heights, yaws = rng.uniform(0.02, 0.15, samples), rng.uniform(-np.pi, np.pi, samples)
    task_goals = [
        (np.array([r * np.cos(a), r * np.sin(a), z]), _yawed_down(y))
        for r, a, z, y in zip(radius, bearing, heights, yaws, strict=True)
    ]
    free = checkers[1]
    fk_goals = []
    for q in rng.uniform(free.lower, free.upper, size=(samples, 7)):
        pos, rot = free.forward(q)
        quat = np.empty(4)
        mujoco.mju_mat2Quat(quat, rot.flatten())
        fk_goals.append((pos, quat))
    return {
        "task-layout goals, tool down (table)": task_goals,
        "FK of random configurations (no table)": fk_goals,
    }


def _bench_reachability(args: argparse.Namespace) -> int:
    if args.samples < 1:
        raise ValueError(f"--samples must be at least 1, got {args.samples}")
    if args.json is not None:
        check_parent_folder(args.json, "--json")
    from skills.primitives.motion import fit_transport_dmp
    from skills.reachability import ReachabilityChecker

    table, free = ReachabilityChecker(), ReachabilityChecker(surface_z=None)
    goals = _goals((table, free), args.samples, args.seed)
    checks = {name: _timed(table if "(table)" in name else free, g) for name, g in goals.items()}
    dmp = fit_transport_dmp()
    rows = []
    for name, (goal, quat) in _unreachable_goals(table).items():
        result = table.reachable(goal, quat)
        repeat = _timed(table, [(goal, quat)] * CHECK_REPEATS)
        skill = _transport(goal, quat, dmp)
        rows.append({"goal": name, "check_ms": repeat["median_ms"], "check_reason": result.reason, **skill})
    baseline = _transport(np.array([0.5, 0.1, 0.1]), DOWN, dmp)
    _print(checks, rows, baseline)
    if args.json is not None:
        report = {"samples": args.samples, "seed": args.seed, "checks": checks, "unreachable": rows}
        write_json(args.json, {**report, "reachable_baseline": baseline})
    return 0


def _print(checks: dict[str, dict], rows: list[dict], baseline: dict) -> None:
    print(f"{'checks':<42} {'goals':>6} {'reachable':>9} {'median ms':>10} {'p95 ms':>8} {'max ms':>8}")
    for name, c in checks.items():
        print(
            f"{name:<42} {c['goals']:>6} {c['reachable']:>9} {c['median_ms']:>10.3f} {c['p95_ms']:>8.2f} "
            f"{c['max_ms']:>8.2f}"
        )
    print(
        f"\n{'unreachable goal':<46} {'check ms':>9} {'transport steps':>15} {'transport s':>11} {'end error mm':>12}"
    )
    for r in rows:
        print(
            f"{r['goal']:<46} {r['check_ms']:>9.3f} {r['control_steps']:>15} {r['wall_s']:>11.2f} "
            f"{r['final_error_mm']:>12.1f}"
        )
    print(
        f"{'(reachable baseline 0.5, 0.1, 0.1 tool down)':<46} {'':>9} {baseline['control_steps']:>15} "
        f"{baseline['wall_s']:>11.2f} {baseline['final_error_mm']:>12.1f}"
    )
    for r in rows:
        print(f"- {r['goal']}: check: {r['check_reason']}; transport: {r['failure'] or 'no failure'}")
