"""Several envs at once with ``gymnasium.make_vec``: batched observations, actions and autoreset.

Run:  MUJOCO_GL=egl python examples/vector_envs.py [OUT_DIR]

Steps 3 cleaning envs in one process (``sync``) and 2 pick & place envs in worker processes (``async``) with
random actions, and writes OUT_DIR/vector_envs.png (the first frame of each sync env side by side) and
OUT_DIR/vector_envs.json (returns and batch shapes). About 15 s on a 2-core CPU.
"""

from __future__ import annotations

import json
import os
import sys
import tempfile
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym  # noqa: E402
import imageio.v2 as imageio  # noqa: E402
import numpy as np  # noqa: E402

import robosubtask_env  # noqa: E402, F401  (registers the RoboSubtask/... ids)


def run(envs: gym.vector.VectorEnv, steps: int, seed: int) -> dict:
    """Random actions for ``steps`` control steps; per-env returns and what the batches look like."""
    obs, info = envs.reset(seed=seed)  # env i gets seed + i: different layouts, reproducible
    envs.action_space.seed(seed)  # the batched space: one row per env
    returns = np.zeros(envs.num_envs)
    for _ in range(steps):
        obs, reward, terminated, truncated, info = envs.step(envs.action_space.sample())
        returns += reward  # an env that ends is reset automatically on its next step
    return {
        "num_envs": envs.num_envs,
        "ee_pos_batch": list(obs["robot"]["ee_pos"].shape),  # dict observations: every leaf gets a batch axis
        "action_batch": list(envs.action_space.shape),
        "returns": returns.tolist(),
        "success": [bool(s) for s in info["success"]],  # info entries are batched too
    }


def main(out: Path) -> int:
    out.mkdir(parents=True, exist_ok=True)

    # sync: the envs step one after the other in this process (no start-up cost; good for cheap envs).
    sync = gym.make_vec(
        "RoboSubtask/Cleaning-v0", num_envs=3, vectorization_mode="sync", render_mode="rgb_array"
    )
    report = {"sync": run(sync, steps=30, seed=0)}
    frames = sync.render()  # one frame per env
    imageio.imwrite(out / "vector_envs.png", np.concatenate(frames, axis=1))
    sync.close()

    # async: one worker process per env (each compiles its own MuJoCo model); kwargs go to every env.
    vec = gym.make_vec(
        "RoboSubtask/PickPlace-v0",
        num_envs=2,
        vectorization_mode="async",
        vector_kwargs={"context": "spawn"},  # fresh workers: no GL context or threads inherited
        action_mode="ee_abs",
    )
    report["async"] = run(vec, steps=30, seed=10)
    vec.close()

    print(json.dumps(report))
    (out / "vector_envs.json").write_text(json.dumps(report, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tempfile.mkdtemp(prefix="vector_envs-"))))
