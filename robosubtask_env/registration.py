"""Gymnasium ids of the four task envs and the chain env (registered when :mod:`robosubtask_env` is imported)."""

from __future__ import annotations

import gymnasium as gym

from robosubtask_env.tasks import get_task

#: Gymnasium id -> task name.
ENV_IDS: dict[str, str] = {
    "RoboSubtask/PickPlace-v0": "pick_place",
    "RoboSubtask/PickPour-v0": "pick_pour",
    "RoboSubtask/PickGive-v0": "pick_give",
    "RoboSubtask/Cleaning-v0": "cleaning",
}
#: Gymnasium id -> scene name, for the envs whose episodes are task chains (``options={"chain": ...}`` at reset).
CHAIN_ENV_IDS: dict[str, str] = {"RoboSubtask/Chain-v0": "chain"}


def register_envs() -> None:
    """Register every id once (idempotent), each with its task's TimeLimit."""
    for env_id, task in {**ENV_IDS, **CHAIN_ENV_IDS}.items():
        if env_id in gym.registry:
            continue
        gym.register(
            id=env_id,
            entry_point="robosubtask_env.env:RoboSubtaskEnv",
            kwargs={"task": task},
            max_episode_steps=get_task(task).max_episode_steps,
        )
