"""Rewards of a chain episode: each task of the chain pays its own stages, 1 / len(chain) per task, measured on
the instances that task names.

The stages are the single tasks' own (``REWARDS`` next to each single-task spec), concatenated by
:func:`~robosubtask_env.rewards.concat_stages` under the task's index (``"0/reached"``, ``"1/placed"``, ...).
Their measures come from two places, neither a copy of a single task's code:

- the single task's own ``measure`` (the reach, the object carried over its target, the distances to go), run
  on a role-renamed view of the scene's :class:`~robosubtask_env.scene.SceneIndex` (:func:`task_view`, built
  once per episode at reset): the single task's roles (``object``, ``source``, ``target``, ``place``, ``dirt``,
  ``mop``) are the chain task's instances, its dirt spots that patch's, its particles that bottle's;
- the chain judge's verdict on each task (``info["tasks"][i]``: ``grasped``, ``placed``, ``poured``,
  ``fraction_in_target``, ``held_by_human``, ``cleaned``, ``fraction_cleared``), read off the predicates
  (:func:`task_verdicts`), not recomputed.

Each task's final stage (its ``retract``) is its effect as the judge judges it with the arm back at its ready
pose (what the single task's ``success`` asks); the last task's is the chain's own ``success`` (every effect,
no side effect, the arm retracted). So the staged return is 1 exactly on the chain's success, a chain of two
whose first task is done (and the arm retracted) has earned 1/2, and no stage of a task is paid before every
stage of the task before it.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import Any

import mujoco
import numpy as np

from robosubtask_env.chain import Chain, ChainTask, SceneInstances, task_roles
from robosubtask_env.rewards import Measure, RewardSpec, concat_stages
from robosubtask_env.scene import SceneIndex
from robosubtask_env.task import TaskSpec

#: The key naming a judged task (``info["tasks"][i]``): no measure, nor are its arguments (instance names).
_TASK_NAME_KEY = "task"


def task_view(index: SceneIndex, model: mujoco.MjModel, task: ChainTask, spec: TaskSpec) -> SceneIndex:
    """The chain scene's ``index`` as the single task ``spec`` sees it for ``task``: its roles' bodies, geoms,
    poses and markers are the task's instances', its dirt spots the named patch's, its particles the named
    bottle's, its hand-over weld the named object's; the arm's ids are the scene's."""
    roles = {*spec.objects, *spec.markers}  # those the chain has no counterpart of (a distractor) stay out
    names = {r: n for r, n in task_roles(task, SceneInstances.of(index.spec).mop).items() if r in roles}
    objects = {role: name for role, name in names.items() if name in index.bodies}
    view: dict[str, Any] = {
        "spec": spec,
        "bodies": {role: index.bodies[name] for role, name in objects.items()},
        "geoms": {role: index.geoms[name] for role, name in objects.items()},
        "free_qpos": {role: index.free_qpos[name] for role, name in objects.items()},
        "markers": {role: index.markers[name] for role, name in names.items() if name in index.markers},
        "particle_sets": {r: index.particle_sets[n] for r, n in objects.items() if n in index.particle_sets},
        "hand_welds": {r: index.hand_welds[n] for r, n in objects.items() if n in index.hand_welds},
    }
    particles = np.concatenate([np.zeros(0, dtype=int), *view["particle_sets"].values()])
    view["particles"] = particles
    view["particle_qpos"] = model.jnt_qposadr[model.body_jntadr[particles]].copy()
    view["weld_eq"] = next(iter(view["hand_welds"].values()), -1)
    patch = next((p for p in index.spec.dirt_sets() if p.role == names.get("dirt")), None)
    view["dirt_mocap"] = (
        index.dirt_mocap[patch.start : patch.start + patch.count] if patch else np.zeros(0, int)
    )
    return replace(index, **view)


@dataclass(frozen=True)
class ChainMeasure:
    """The ``measure`` of a chain episode: each task's single-task ``measure`` on its view, under its prefix.

    Attributes:
        parts: per task, (prefix, the single task's measure, its view of the scene).
    """

    parts: tuple[tuple[str, Measure, SceneIndex], ...]

    def __call__(self, index: SceneIndex, model: mujoco.MjModel, data: mujoco.MjData) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for prefix, measure, view in self.parts:
            for key, value in measure(view, model, data).items():
                out[f"{prefix}/{key}"] = value
        return out


def task_verdicts(predicates: Mapping[str, Any]) -> dict[str, float | bool]:
    """The chain judge's predicates per task under the task's prefix (``"0/placed"``, ...), and each task's
    final ``"<i>/success"``: its effect with the arm retracted, the last task's the chain's ``success``."""
    tasks = predicates["tasks"]
    out: dict[str, float | bool] = {}
    for i, judged in enumerate(tasks):
        out.update(
            {f"{i}/{k}": v for k, v in judged.items() if k != _TASK_NAME_KEY and not isinstance(v, str)}
        )
        out[f"{i}/success"] = bool(judged["done"]) and bool(predicates["retracted"])
    out[f"{len(tasks) - 1}/success"] = bool(predicates["success"])
    return out


def chain_rewards(
    chain: Chain, index: SceneIndex, model: mujoco.MjModel, specs: Mapping[str, TaskSpec]
) -> RewardSpec:
    """The reward stages of ``chain`` (see the module docstring), from the single-task ``specs`` by name.

    Raises:
        ValueError: a task of the chain whose single-task spec declares no reward stages.
    """
    parts = []
    for i, task in enumerate(chain.tasks):
        rewards = specs[task.task].rewards
        if rewards is None:
            raise ValueError(f"task {i} ({task}): {task.task} declares no reward stages")
        parts.append((str(i), rewards, task_view(index, model, task, specs[task.task])))
    stages, weights = concat_stages([(prefix, rewards.stages) for prefix, rewards, _ in parts])
    measure = ChainMeasure(tuple((prefix, rewards.measure, view) for prefix, rewards, view in parts))
    return RewardSpec(stages, measure, weights=weights, from_predicates=task_verdicts)


__all__ = ["ChainMeasure", "chain_rewards", "task_verdicts", "task_view"]
