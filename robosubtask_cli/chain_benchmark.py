"""``robosubtask benchmark --chain LEN [LEN ...]``: chains read from a demonstration video and executed.

Episode ``i`` of a length (seed ``--seed + i``) is one chain episode of the product
(:func:`robosubtask.run_chain_episode`): the simulated human demonstrates a chain of that length, the chain is
read from the video (segmentation, chain parse, grounding) and executed in the chain env on the robot's own
layout. Per length: from-video success (the demonstrated chain reproduced: the same tasks in order on the same
instances and targets, executed successfully with no side effect), sequence accuracy (the decoded tasks are the
demonstrated ones, in order), object and target grounding accuracy per task (over the tasks decoded as the
demonstrated task at their place; an unsettled argument counts as wrong), failures by stage, seconds and CPU
seconds per episode. ``--oracle-column`` also runs every episode with the ORACLE reading (the demonstration's
own chain) for the "execution given a perfect reading" column.
"""

from __future__ import annotations

import tempfile
import time
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np

#: Per task, the arguments naming the object the hand takes, and those naming where it goes (or what it wipes).
OBJECT_ARGS = {"pick_place": ("object",), "pick_pour": ("source",), "pick_give": ("object",), "cleaning": ()}
TARGET_ARGS = {
    "pick_place": ("target",),
    "pick_pour": ("target", "place"),
    "pick_give": (),
    "cleaning": ("patch",),
}


def grounding_scores(shown: list[dict[str, Any]], read: list[dict[str, Any]] | None) -> dict[str, list[int]]:
    """``{"objects": [correct, of], "targets": [correct, of]}`` over the demonstrated tasks that were decoded
    as that task at their place in the chain (a task has its object, its targets: all of them must match)."""
    out = {"objects": [0, 0], "targets": [0, 0]}
    for want, got in zip(shown, read or [], strict=False):
        if got.get("task") != want["task"]:
            continue
        for key, args in (("objects", OBJECT_ARGS), ("targets", TARGET_ARGS)):
            names = args[want["task"]]
            if names:
                out[key][1] += 1
                out[key][0] += all(got.get(a) == want[a] for a in names)
    return out


def chain_benchmark_episode(job: tuple[int, int, str, str, bool, str, bool, bool]) -> dict[str, Any]:
    """One episode (module level: it runs in worker processes).

    ``job``: (chain length, seed, checkpoint, perception, retry, demonstration profile, scene variation,
    also the oracle reading).
    """
    from robosubtask.chain_episode import run_chain_episode
    from robosubtask_cli.bench_workers import bench_pipeline

    length, seed, checkpoint, perception, retry, profile, scene_variation, oracle = job
    pipeline = bench_pipeline(checkpoint, perception, retry, profile, scene_variation)
    cpu0 = time.process_time()
    with tempfile.TemporaryDirectory(prefix="robosubtask-chain-bench-") as tmp:
        report = run_chain_episode(pipeline, length, seed, Path(tmp))
    shown = report.demonstrated_chain or []
    read = report.chain
    row: dict[str, Any] = {
        "chain_length": length,
        "seed": seed,
        "cpu_seconds": round(time.process_time() - cpu0, 3),
        "video_success": bool(report.imitated),
        "executed_success": report.success,
        "sequence_correct": [t.get("task") for t in read or []] == [t["task"] for t in shown],
        "grounding": grounding_scores(shown, read),
        "demonstrated": shown,
        "read": read,
        "low_confidence": report.low_confidence,
        "reading_revised": report.reading_revised,
        "chain_margin_per_frame": report.chain_margin_per_frame,
        "failure": report.failure,
        "side_effects": report.side_effects,
        "timings": report.timings,
    }
    if oracle:
        cpu1 = time.process_time()
        with tempfile.TemporaryDirectory(prefix="robosubtask-chain-bench-") as tmp:
            perfect = run_chain_episode(pipeline, length, seed, Path(tmp), reading="oracle")
        row.update(
            oracle_success=bool(perfect.imitated),
            oracle_failure=perfect.failure,
            oracle_cpu_seconds=round(time.process_time() - cpu1, 3),
        )
    return row


def summarise_chains(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """The per-length table of the benchmark's JSON from its episode rows."""
    table: dict[str, Any] = {}
    for length in sorted({r["chain_length"] for r in rows}):
        mine = [r for r in rows if r["chain_length"] == length]
        n = len(mine)
        stages = Counter(r["failure"]["stage"] for r in mine if r["failure"])
        objects = np.sum([r["grounding"]["objects"] for r in mine], axis=0)
        targets = np.sum([r["grounding"]["targets"] for r in mine], axis=0)
        secs = np.array([r["timings"]["total"] for r in mine])
        entry = {
            "episodes": n,
            "video_success": sum(r["video_success"] for r in mine) / n,
            "sequence_accuracy": sum(r["sequence_correct"] for r in mine) / n,
            "object_grounding_accuracy": _ratio(objects),
            "target_grounding_accuracy": _ratio(targets),
            "grounded_tasks": {"objects": int(objects[1]), "targets": int(targets[1])},
            "low_confidence": sum(bool(r["low_confidence"]) for r in mine),
            "revised_to_runner_up": sum(bool(r.get("reading_revised")) for r in mine),
            "side_effect_episodes": sum(bool(r["side_effects"]) for r in mine),
            "failures": dict(sorted(stages.items())),
            "seconds_mean": round(float(secs.mean()), 3),
            "seconds_p95": round(float(np.percentile(secs, 95)), 3),
            "cpu_seconds_mean": round(float(np.mean([r["cpu_seconds"] for r in mine])), 3),
        }
        if all("oracle_success" in r for r in mine):
            entry["oracle_success"] = sum(r["oracle_success"] for r in mine) / n
        table[str(length)] = entry
    return table


def _ratio(pair: np.ndarray) -> float | None:
    return None if pair[1] == 0 else round(float(pair[0] / pair[1]), 4)


def format_chain_table(table: dict[str, Any]) -> str:
    oracle = any("oracle_success" in r for r in table.values())
    lines = [
        f"{'chain':<6} {'episodes':>8} {'video':>6} {'seq':>6} {'object':>6} {'target':>6}"
        + (f" {'oracle':>6}" if oracle else "")
        + f" {'s/ep':>6} {'cpu s':>6}  failures"
    ]
    for length, r in table.items():
        fails = ", ".join(f"{k} {v}" for k, v in r["failures"].items()) or "-"
        acc = [r["object_grounding_accuracy"], r["target_grounding_accuracy"]]
        obj, tgt = ("-" if a is None else f"{a:.2f}" for a in acc)
        lines.append(
            f"{length:<6} {r['episodes']:>8} {r['video_success']:>6.2f} {r['sequence_accuracy']:>6.2f} "
            f"{obj:>6} {tgt:>6}"
            + (f" {r.get('oracle_success', float('nan')):>6.2f}" if oracle else "")
            + f" {r['seconds_mean']:>6.1f} {r['cpu_seconds_mean']:>6.1f}  {fails}"
        )
    return "\n".join(lines)


def chain_jobs(args: Any, checkpoint: str) -> list[tuple]:
    """The benchmark's episode jobs, every length's episodes in order.

    Raises:
        ValueError: a chain length outside 1-4.
    """
    from robosubtask_env.chain import MAX_TASKS, MIN_TASKS

    bad = [n for n in args.chain if not MIN_TASKS <= n <= MAX_TASKS]
    if bad:
        raise ValueError(f"--chain lengths must be {MIN_TASKS}-{MAX_TASKS}, got {bad}")
    from robosubtask_cli.bench_workers import episode_jobs

    return episode_jobs(args, checkpoint, list(args.chain), bool(args.oracle_column))
