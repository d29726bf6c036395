"""Make a task env, step it with random and scripted actions, and render frames to PNG.

Run:  MUJOCO_GL=egl python examples/env_basics.py [OUT_DIR]

Writes OUT_DIR/random.png (after random ee_delta actions), OUT_DIR/scripted_delta.png (the gripper lowered by
relative steps) and OUT_DIR/scripted_abs.png (the gripper closed around the bottle with absolute targets), from
the env's fixed ``overview`` camera. A few seconds on a 2-core CPU.
"""

from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")  # off-screen rendering without a display

import gymnasium as gym  # noqa: E402
import imageio.v2 as imageio  # noqa: E402
import numpy as np  # noqa: E402

import robosubtask_env  # noqa: E402, F401  (importing it registers the RoboSubtask/... ids)


def random_actions(out: Path) -> None:
    # The default action mode is ee_delta: Box(7) = [dx, dy, dz, rx, ry, rz] in [-1, 1] (scaled to at most
    # 5 cm and 0.3 rad per 20 Hz control step) and the gripper in [0, 1] (0 open, 1 closed).
    env = gym.make("RoboSubtask/PickPlace-v0", render_mode="rgb_array")
    obs, info = env.reset(seed=0)  # the seed draws the layout: same seed, same scene
    env.action_space.seed(0)
    for _ in range(20):
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
    print(f"random: pinch site at {obs['robot']['ee_pos'].round(3)}, success={info['success']}")
    imageio.imwrite(out / "random.png", env.render())  # render() draws the fixed overview camera
    env.close()


def scripted_delta(out: Path) -> None:
    # Relative steps: a zero action holds the pose, so "down" is only the z component (here 2 cm a step).
    env = gym.make("RoboSubtask/PickPlace-v0", render_mode="rgb_array")
    obs, _ = env.reset(seed=1)
    start = obs["robot"]["ee_pos"].copy()
    down = np.array([0.0, 0.0, -0.4, 0.0, 0.0, 0.0, 0.0], dtype=np.float32)  # target 2 cm lower a step
    for _ in range(8):
        obs, *_ = env.step(down)
    print(f"scripted ee_delta: lowered by {start[2] - obs['robot']['ee_pos'][2]:.3f} m in 8 steps")
    imageio.imwrite(out / "scripted_delta.png", env.render())
    env.close()


def scripted_abs(out: Path) -> None:
    # Absolute targets: Box(8) = world position, quaternion (w, x, y, z) and the gripper. The env's mink IK
    # tracks the target within the Gen3's joint limits and speeds; the grasp holds by friction only.
    env = gym.make("RoboSubtask/PickPlace-v0", action_mode="ee_abs", render_mode="rgb_array")
    obs, info = env.reset(seed=2)
    bottle = obs["objects"]["object"][:3]  # the object's pose: position then quaternion (simulator state)
    down = obs["robot"]["ee_quat"]  # keep the tool orientation of the ready pose (pointing down)
    for t in range(90):
        height = 0.15 if t < 40 else 0.05  # above the bottle, then down around it
        gripper = 0.0 if t < 65 else 1.0  # close once the fingers surround it
        obs, reward, terminated, truncated, info = env.step(
            np.concatenate([bottle + [0, 0, height], down, [gripper]])
        )
    print(
        f"scripted ee_abs: grasped={info['grasped']}, gripper opening {obs['robot']['gripper'][0] * 1000:.0f} mm"
    )
    imageio.imwrite(out / "scripted_abs.png", env.render())
    env.close()


def main(out: Path) -> int:
    out.mkdir(parents=True, exist_ok=True)
    random_actions(out)
    scripted_delta(out)
    scripted_abs(out)
    print(f"frames in {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tempfile.mkdtemp(prefix="env_basics-"))))
