"""A short pick & place episode through the dm_env interface, with a frame rendered by dm-control.

Run: ``MUJOCO_GL=egl .venv/bin/python examples/dm_env_episode.py`` (a few seconds on a CPU). It lowers the gripper
over the bottle with absolute pinch-site targets, closes it, and writes the last frame of the fixed ``demo``
camera to ``out/dm_env_episode.png``.
"""

from __future__ import annotations

import os
import pathlib

import imageio.v3 as iio
import numpy as np

os.environ.setdefault("MUJOCO_GL", "egl")

from robosubtask_env import dm  # noqa: E402  (needs dm-control: pip install -e '.[dm]')

# Any task name that robosubtask_env.tasks.get_task accepts; extra arguments go to the Gymnasium env.
env = dm.load("pick_place", seed=0, action_mode="ee_abs", max_episode_steps=60)
print("observations:", {key: spec.shape for key, spec in env.observation_spec().items()})
print("action:", env.action_spec())

timestep = env.reset()  # StepType.FIRST, no reward or discount
bottle = timestep.observation["objects/object"][:3]
down = timestep.observation["robot/ee_quat"]  # keep the tool pointing down, as at reset
ret = 0.0
for t in range(60):
    height = 0.15 if t < 25 else 0.04  # above the bottle, then down around it
    gripper = 0.0 if t < 40 else 1.0  # close for the last 20 steps
    action = np.concatenate([bottle + [0.0, 0.0, height], down, [gripper]]).astype(np.float32)
    timestep = env.step(action)
    ret += timestep.reward
    if timestep.last():  # the time limit (discount 1.0) or success (discount 0.0)
        break

print(f"steps: {t + 1}, return: {ret}, discount: {timestep.discount}, grasped: {env.info['grasped']}")
# `physics` is a dm_control.mujoco.Physics on the env's own MjModel/MjData: named access and rendering work.
print("pinch site:", env.physics.named.data.site_xpos["pinch_site"].round(3))
out = pathlib.Path("out")
out.mkdir(exist_ok=True)
iio.imwrite(out / "dm_env_episode.png", env.physics.render(height=240, width=320, camera_id="demo"))
env.close()
