"""Gymnasium ids of the four task envs (registered when :mod:`robosubtask_env` is imported)."""

from __future__ import annotations

import gymnasium as gym

from robosubtask_env.tasks import TASKS

#: Gymnasium id -> task name.
ENV_IDS: dict[str, str] = {
    "RoboSubtask/PickPlace-v0": "pick_place",
    "RoboSubtask/PickPour-v0": "pick_pour",
    "RoboSubtask/PickGive-v0": "pick_give",
    "RoboSubtask/Cleaning-v0": "cleaning",
}


def register_envs() -> None:
    """Register every id once (idempotent), each with its task's TimeLimit."""
    for env_id, task in ENV_IDS.items():
        if env_id in gym.registry:
            continue
        gym.register(
            id=env_id,
            entry_point="robosubtask_env.env:RoboSubtaskEnv",
            kwargs={"task": task},
            max_episode_steps=TASKS[task].max_episode_steps,
        )
