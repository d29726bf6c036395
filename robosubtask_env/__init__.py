"""RoboSubtask simulated world: Kinova Gen3 in MuJoCo, task scenes, predicates and Gymnasium envs."""

from robosubtask_env.subtasks import ALIASES, SUBTASKS, TASK_NAMES, TASK_SEQUENCES, canonical_label

__all__ = ["ALIASES", "SUBTASKS", "TASK_NAMES", "TASK_SEQUENCES", "canonical_label"]
