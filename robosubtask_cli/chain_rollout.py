"""``robosubtask rollout --chain LEN``: ground-truth task chains executed by the skills in the chain env.

Episode ``i`` resets ``RoboSubtask/Chain-v0`` with seed ``--seed + i`` and ``LEN`` tasks: the layout and the
chain are drawn from the seed by the env itself; the chain's plan (its tasks' sub-task sequences, bound to
its instances) is executed with the skill library and judged by the chain env (every task's effect, no side
effect, the arm retracted). The table counts successes, side-effect failures apart (every task done but
something else changed), failures by stage (the plan step that failed, as ``task/step``), and the CPU time
of an episode (process time of the worker: the machine may be shared).
"""

from __future__ import annotations

import argparse
import time
from collections import Counter
from typing import Any

#: Failure stages besides a failed plan step.
SIDE_EFFECTS, UNMET = "side_effects", "effects_unmet"


def chain_episode(job: tuple[int, int, str, str | None, bool]) -> dict[str, Any]:
    """One episode of a drawn chain (module level: it runs in worker processes).

    ``job``: (chain length, seed, perception, skill library folder or None, scene variation on or off).
    """
    from robosubtask_cli.skill_cache import cached_library
    from robosubtask_env.env import RoboSubtaskEnv
    from skills.executor import execute_plan
    from skills.plan import chain_plan

    length, seed, perception, library, variation = job
    cpu0 = time.process_time()
    env = RoboSubtaskEnv("chain", action_mode="ee_abs", variation=variation)
    try:
        _, info = env.reset(seed=seed, options={"chain_length": length})
        plan = chain_plan(info["chain"])
        result = execute_plan(env, plan, seed=seed, library=cached_library(library), perception=perception)
        out = {"seed": seed, "chain": info["chain"], **result.to_dict()}
    finally:
        env.close()
    out["cpu_s"] = time.process_time() - cpu0
    out["stage"] = failure_stage(out, plan.chain)
    return out


def failure_stage(row: dict[str, Any], chain: Any) -> str | None:
    """Where an episode failed: ``task/step`` of the failed plan step (the task by its index in the chain),
    :data:`SIDE_EFFECTS` (every task done, something else changed), :data:`UNMET` (all steps ran, an effect
    does not hold) or ``None`` for a success."""
    from robosubtask_env.subtasks import TASK_SEQUENCES

    if row["success"]:
        return None
    if row["failed_step"] is not None:
        index, step = row["failed_step"].split(":", 1)
        owner = [t.task for t in chain.tasks for _ in TASK_SEQUENCES[t.task]]
        return f"{owner[int(index)]}/{step}"
    predicates = row["predicates"]
    if predicates.get("tasks_done") and not predicates.get("no_side_effects", True):
        return SIDE_EFFECTS
    return UNMET


def run_chain_rollout(args: argparse.Namespace) -> dict[str, Any]:
    """Run ``args.episodes`` chains of ``args.chain`` tasks; the report row (also printed)."""
    from robosubtask_cli.parallel import run_jobs
    from robosubtask_cli.progress import progress_bar

    jobs = [
        (args.chain, args.seed + i, args.perception, args.library, args.variation)
        for i in range(args.episodes)
    ]
    episodes: list[dict[str, Any]] = [{}] * len(jobs)
    with progress_bar(len(jobs), f"chain {args.chain}", args.quiet, unit=" episodes") as bar:
        for i, row in run_jobs(chain_episode, jobs, workers=args.workers, backend=args.backend):
            episodes[i] = row
            bar.update(1)
    stages = Counter(e["stage"] for e in episodes if e["stage"] is not None)
    side = sum(bool(e["predicates"].get("side_effects")) for e in episodes)
    successes = sum(e["success"] for e in episodes)
    cpu = [e["cpu_s"] for e in episodes]
    row = {
        "chain_length": args.chain,
        "episodes": len(episodes),
        "successes": successes,
        "success_rate": successes / len(episodes),
        "side_effect_failures": stages.get(SIDE_EFFECTS, 0),
        "episodes_with_side_effects": side,
        "failures_by_stage": dict(stages),
        "mean_cpu_s": sum(cpu) / len(cpu),
        "max_cpu_s": max(cpu),
        "failures": [
            {"seed": e["seed"], "chain": e["chain"], "stage": e["stage"], "cause": e["failure"]}
            for e in episodes
            if not e["success"]
        ],
        "episodes_detail": episodes,
    }
    print(
        f"{'chain':<6} {'episodes':>8} {'success':>8} {'rate':>6} {'side eff.':>9} {'cpu s/ep':>8}  failures"
    )
    fails = ", ".join(f"{k} {v}" for k, v in stages.items()) or "-"
    print(
        f"{args.chain:<6} {row['episodes']:>8} {successes:>8} {row['success_rate']:>6.2f} "
        f"{row['side_effect_failures']:>9} {row['mean_cpu_s']:>8.1f}  {fails}",
        flush=True,
    )
    return row
