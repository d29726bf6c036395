"""The task envs as ``dm_env.Environment``s (the interface of dm-control's suite), with a dm-control ``Physics``.

:func:`load` wraps the Gymnasium env (:class:`~robosubtask_env.env.RoboSubtaskEnv` inside a ``TimeLimit`` of the
task's ``max_episode_steps``); there is no second copy of the task logic. The mapping:

- **Observations**: the Gymnasium ``Dict`` flattened to one level with ``/``-joined keys (``robot/qpos``,
  ``robot/ee_pos``, ``objects/<role>``, ``images/wrist_rgb``, ...). A Box with finite bounds becomes a
  ``specs.BoundedArray``, an unbounded one a ``specs.Array``; dtypes and shapes are the Gymnasium ones.
- **Actions**: one ``specs.BoundedArray`` named ``action`` with the Box's shape, dtype and bounds.
- **TimeSteps**: reward = the Gymnasium reward of the env's ``reward_type`` (``sparse`` by default: 1.0 on the
  step that succeeds; ``staged`` / ``dense``: :mod:`robosubtask_env.rewards`); discount 1.0, except 0.0 on the
  ``LAST`` step of a termination (success). A time limit or a physics blow-up (Gymnasium ``truncated``) ends
  the episode with a ``LAST`` step of discount 1.0. The step after ``LAST`` resets and returns ``FIRST``, as
  does the first ``step`` of a fresh env (the action is then ignored).
- **Seeding**: the first reset uses ``seed``; later resets continue the env's random stream, so the same seed
  gives the same sequence of episodes.
- ``physics`` is a :class:`dm_control.mujoco.Physics` over the env's own ``MjModel``/``MjData`` (no copy): what
  the env steps, ``physics.data`` shows, and ``physics.render`` / ``physics.named`` work on it. Writing to it
  bypasses the env's controller state; treat it as read-mostly.
- ``info`` holds the last Gymnasium ``info`` dict (success, predicates, physics health).

dm-control is needed only by this module; ``import robosubtask_env`` does not import it.
"""

from __future__ import annotations

from typing import Any

import dm_env
import numpy as np
from dm_control import mujoco as dm_mujoco
from dm_control.mujoco import wrapper
from dm_env import specs
from gymnasium import spaces
from gymnasium.wrappers import TimeLimit

from robosubtask_env.env import RoboSubtaskEnv
from robosubtask_env.task import TaskSpec
from robosubtask_env.tasks import get_task

#: Separator of the flattened observation keys.
KEY_SEPARATOR = "/"


def _flat_spaces(space: spaces.Dict, prefix: str = "") -> dict[str, spaces.Box]:
    """``{"robot/qpos": Box, ...}`` for a nested Dict of Boxes."""
    flat: dict[str, spaces.Box] = {}
    for key, sub in space.spaces.items():
        name = f"{prefix}{key}"
        if isinstance(sub, spaces.Dict):
            flat.update(_flat_spaces(sub, name + KEY_SEPARATOR))
        elif isinstance(sub, spaces.Box):
            flat[name] = sub
        else:  # every observation of the task envs is a Box; anything else is a bug worth naming
            raise TypeError(f"observation {name!r} is a {type(sub).__name__}, expected Box or Dict")
    return flat


def _flat_values(obs: dict[str, Any], prefix: str = "") -> dict[str, np.ndarray]:
    flat: dict[str, np.ndarray] = {}
    for key, value in obs.items():
        if isinstance(value, dict):
            flat.update(_flat_values(value, f"{prefix}{key}{KEY_SEPARATOR}"))
        else:
            flat[f"{prefix}{key}"] = value
    return flat


def box_spec(box: spaces.Box, name: str) -> specs.Array:
    """``BoundedArray`` for a Box with any finite bound, else ``Array``; same shape and dtype."""
    if np.isfinite(box.low).any() or np.isfinite(box.high).any():
        return specs.BoundedArray(box.shape, box.dtype, box.low, box.high, name=name)
    return specs.Array(box.shape, box.dtype, name=name)


class RoboSubtaskDmEnv(dm_env.Environment):
    """A Gymnasium task env (already wrapped in its ``TimeLimit``) seen through ``dm_env``; see the module doc.

    Prefer :func:`load`. Args:
        gym_env: a :class:`RoboSubtaskEnv`, possibly wrapped (``TimeLimit``).
        seed: seed of the first reset (``None``: fresh entropy).
    """

    def __init__(self, gym_env: TimeLimit | RoboSubtaskEnv, seed: int | None = None) -> None:
        base = gym_env.unwrapped
        if not isinstance(base, RoboSubtaskEnv):
            raise TypeError(f"expected a RoboSubtaskEnv, got {type(base).__name__}")
        self.gym_env = gym_env
        self._seed = seed
        self._needs_reset = True
        self._seeded = False
        self._obs_spaces = _flat_spaces(base.observation_space)
        self._obs_spec = {key: box_spec(box, key) for key, box in self._obs_spaces.items()}
        self._action_spec = box_spec(base.action_space, "action")
        self.info: dict[str, Any] = {}
        #: dm-control view of the env's own model and data (shared memory, not a copy).
        self.physics = dm_mujoco.Physics(wrapper.MjData(base.data))

    @property
    def task(self) -> TaskSpec:
        return self.gym_env.unwrapped.spec_task

    def observation_spec(self) -> dict[str, specs.Array]:
        return dict(self._obs_spec)

    def action_spec(self) -> specs.BoundedArray:
        return self._action_spec

    def _flat(self, obs: dict[str, Any]) -> dict[str, np.ndarray]:
        flat = _flat_values(obs)
        return {key: flat[key] for key in self._obs_spec}

    def reset(self) -> dm_env.TimeStep:
        seed = None if self._seeded else self._seed
        obs, self.info = self.gym_env.reset(seed=seed)
        self._seeded = True
        self._needs_reset = False
        return dm_env.restart(self._flat(obs))

    def step(self, action) -> dm_env.TimeStep:
        if self._needs_reset:
            return self.reset()
        obs, reward, terminated, truncated, self.info = self.gym_env.step(action)
        observation = self._flat(obs)
        if terminated:
            self._needs_reset = True
            return dm_env.termination(reward, observation)
        if truncated:
            self._needs_reset = True
            return dm_env.truncation(reward, observation)
        return dm_env.transition(reward, observation)

    def close(self) -> None:
        self.physics.free()
        self.gym_env.close()


def load(
    task: str | TaskSpec, seed: int | None = None, max_episode_steps: int | None = None, **env_kwargs: Any
) -> RoboSubtaskDmEnv:
    """The task ``task`` as a ``dm_env.Environment``.

    Args:
        task: a task name (``pick_place``, ``pick_pour``, ``pick_give``, ``cleaning``), ``chain`` (the chain
            scene: observations ``objects/<instance>``; ``task_options`` / the chain as in the Gymnasium env) or a
            :class:`TaskSpec`.
        seed: seed of the first episode; later episodes follow from it.
        max_episode_steps: the time limit in control steps (default: the task's, as in the Gymnasium ids).
        **env_kwargs: passed to :class:`RoboSubtaskEnv` (``action_mode``, ``obs_mode``, ``reward_type``,
            ``camera_size``, ...).

    Raises:
        ValueError: unknown task, a non-positive ``max_episode_steps``, or a bad env argument.
    """
    spec = get_task(task) if isinstance(task, str) else task
    steps = spec.max_episode_steps if max_episode_steps is None else int(max_episode_steps)
    if steps < 1:
        raise ValueError(f"max_episode_steps must be at least 1, got {max_episode_steps}")
    return RoboSubtaskDmEnv(TimeLimit(RoboSubtaskEnv(task=spec, **env_kwargs), max_episode_steps=steps), seed)


__all__ = ["KEY_SEPARATOR", "RoboSubtaskDmEnv", "box_spec", "load"]
