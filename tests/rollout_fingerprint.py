"""Fingerprint skill rollouts, to show that a refactor left them byte-identical (or by how much they differ).

    python tests/rollout_fingerprint.py run OUT.npz [SEED ...]    # every task's plan, camera perception
    python tests/rollout_fingerprint.py compare A.npz B.npz        # max |difference| per episode

``run`` resets each task's env with each seed (default 0 1 2), executes the task's sub-task sequence with the
default skill library and camera perception, and prints one line per episode: steps, success and a SHA-256 of
the qpos trajectory (every control step) and the success flag; OUT.npz keeps the trajectories. Run it with
``PYTHONPATH`` set to each snapshot (e.g. ``git archive`` of two commits) to compare code versions.
"""

from __future__ import annotations

import argparse
import hashlib
import os
import sys

import numpy as np

os.environ.setdefault("MUJOCO_GL", "egl")


def run(out: str, seeds: list[int]) -> None:
    from robosubtask_env.env import RoboSubtaskEnv
    from robosubtask_env.subtasks import TASK_SEQUENCES
    from skills.executor import execute_plan
    from skills.library import default_library

    library, arrays = default_library(), {}
    for task in sorted(TASK_SEQUENCES):
        env = RoboSubtaskEnv(task, action_mode="ee_abs")
        for seed in seeds:
            qpos: list[np.ndarray] = []
            result = execute_plan(
                env,
                TASK_SEQUENCES[task],
                seed=seed,
                library=library,
                on_step=lambda e, sink=qpos: sink.append(e.data.qpos.copy()),
            )
            traj = np.array(qpos)
            digest = hashlib.sha256(traj.tobytes() + str(result.success).encode()).hexdigest()[:16]
            print(
                f"{task} seed={seed} steps={len(traj)} success={result.success} sha256={digest}", flush=True
            )
            arrays[f"{task}_{seed}"], arrays[f"{task}_{seed}_success"] = traj, np.array(result.success)
        env.close()
    np.savez(out, **arrays)


def compare(path_a: str, path_b: str) -> int:
    a, b = np.load(path_a), np.load(path_b)
    if set(a.files) != set(b.files):
        print(
            f"error: the files hold different episodes: {sorted(set(a.files) ^ set(b.files))}",
            file=sys.stderr,
        )
        return 2
    for key in sorted(k for k in a.files if not k.endswith("_success")):
        success = "same success" if a[f"{key}_success"] == b[f"{key}_success"] else "SUCCESS DIFFERS"
        if a[key].shape != b[key].shape:
            print(f"{key}: {len(a[key])} vs {len(b[key])} steps, {success}")
        elif np.array_equal(a[key], b[key]):
            print(f"{key}: identical, {success}")
        else:
            print(f"{key}: max |diff| {np.abs(a[key] - b[key]).max():.3g}, {success}")
    return 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n", 1)[0])
    sub = parser.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run")
    r.add_argument("out")
    r.add_argument("seeds", nargs="*", type=int, default=[0, 1, 2])
    c = sub.add_parser("compare")
    c.add_argument("a")
    c.add_argument("b")
    args = parser.parse_args()
    if args.command == "run":
        run(args.out, args.seeds)
        return 0
    return compare(args.a, args.b)


if __name__ == "__main__":
    sys.exit(main())
