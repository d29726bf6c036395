"""RoboSubtask simulated world: Kinova Gen3 in MuJoCo, task scenes, predicates and Gymnasium envs.

Importing the package registers ``RoboSubtask/PickPlace-v0``, ``PickPour-v0``, ``PickGive-v0``,
``Cleaning-v0`` and ``Chain-v0`` (task chains in one scene, :mod:`robosubtask_env.chain`). Rendering defaults to headless EGL unless ``MUJOCO_GL`` is already set.
"""

import os

os.environ.setdefault("MUJOCO_GL", "egl")

from robosubtask_env.env import RoboSubtaskEnv  # noqa: E402
from robosubtask_env.registration import CHAIN_ENV_IDS, ENV_IDS, register_envs  # noqa: E402
from robosubtask_env.subtasks import (  # noqa: E402
    ALIASES,
    SUBTASKS,
    TASK_NAMES,
    TASK_SEQUENCES,
    canonical_label,
)
from robosubtask_env.task import Layout, Region, TaskSpec, sample_layout  # noqa: E402
from robosubtask_env.tasks import TASKS, get_task  # noqa: E402

register_envs()

__all__ = [
    "ALIASES",
    "CHAIN_ENV_IDS",
    "ENV_IDS",
    "SUBTASKS",
    "TASKS",
    "TASK_NAMES",
    "TASK_SEQUENCES",
    "Layout",
    "Region",
    "RoboSubtaskEnv",
    "TaskSpec",
    "canonical_label",
    "get_task",
    "sample_layout",
]
