"""The README's main job: each task's start frame and a short scripted motion, rendered from the demo camera.

The motions are the scripted IK routines of :mod:`robosubtask_env.scripted` played through ``env.step``; the
frames come from ``env.render()`` after every control step (20 fps video).
"""

from __future__ import annotations

from pathlib import Path

import imageio.v2 as imageio
import numpy as np

from robosubtask_env.env import RoboSubtaskEnv
from robosubtask_env.scripted import get_kind, go_home, move, pick, pour, wipe


def _motion(env: RoboSubtaskEnv, obs) -> dict:
    task = env.spec_task.name
    if task == "cleaning":
        return wipe(env, obs, press=0.005)
    role = "source" if task == "pick_pour" else "object"
    obs, info, height, quat = pick(env, obs, role)
    if task in ("pick_pour", "pick_place"):
        if task == "pick_pour":
            obs, info = pour(env, obs, quat)
            obs, info = move(env, obs["robot"]["ee_pos"], quat, 1.0, min_steps=10)  # tilt back
        target = obs["objects"]["place"][:3] + [0.0, 0.0, height]
        lift = max(obs["robot"]["ee_pos"][2], target[2] + 0.2)  # carry well above the cup
        move(env, [*obs["robot"]["ee_pos"][:2], lift], quat, 1.0, min_steps=5)
        move(env, [*target[:2], lift], quat, 1.0, min_steps=10)
        move(env, target + [0, 0, 0.003], quat, 1.0, min_steps=10)
        move(env, target + [0, 0, 0.003], quat, 0.0, min_steps=12, max_steps=12)
        approach = env.data.site_xmat[env.index.pinch_site].reshape(3, 3)[:, 2]
        move(
            env, target - 0.1 * approach + [0, 0, 0.01], quat, 0.0, min_steps=10, speed=0.1
        )  # back off slowly
    else:  # pick_give
        hand = env.data.site_xpos[env.index.hand_grasp_site].copy()
        move(env, obs["robot"]["ee_pos"] + [0, 0, 0.15], quat, 1.0, min_steps=10)
        obs, info = move(env, hand + [0, 0, height - get_kind("box").height / 2], quat, 1.0, min_steps=10)
        obs, info = move(env, obs["robot"]["ee_pos"], quat, 0.0, min_steps=15, max_steps=15)
        move(env, obs["robot"]["ee_pos"] + [0.0, 0.12, 0.05], quat, 0.0, min_steps=10)
    _, info = go_home(env)
    return info


def render_task(
    task: str, out: Path, seed: int = 0, size: tuple[int, int] = (480, 360)
) -> tuple[Path, Path, int]:
    """Write ``<task>_start.png`` and ``<task>_motion.mp4`` into ``out``; return their paths and the frame count.

    Files are written under a temporary name and renamed, so an interrupted run leaves nothing half-written.
    """
    env = RoboSubtaskEnv(task, action_mode="ee_abs", render_mode="rgb_array", render_size=size)
    obs, _ = env.reset(seed=seed)
    frames = [env.render()]
    step = env.step

    def recording_step(action):
        result = step(action)
        frames.append(env.render())
        return result

    env.step = recording_step  # type: ignore[method-assign]
    info = _motion(env, obs)
    env.close()
    out.mkdir(parents=True, exist_ok=True)
    png, mp4 = out / f"{task}_start.png", out / f"{task}_motion.mp4"
    tmp_png, tmp_mp4 = png.with_name(png.stem + ".tmp.png"), mp4.with_name(mp4.stem + ".tmp.mp4")
    imageio.imwrite(tmp_png, frames[0])
    imageio.mimsave(
        tmp_mp4, [np.asarray(f) for f in frames], fps=env.metadata["render_fps"], macro_block_size=8
    )
    tmp_png.replace(png)
    tmp_mp4.replace(mp4)
    print(
        f"  {task}: success={info['success']} "
        + ", ".join(f"{k}={v}" for k, v in info.items() if k != "physics")
    )
    return png, mp4, len(frames)
