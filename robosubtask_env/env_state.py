"""What a pickled :class:`~robosubtask_env.env.RoboSubtaskEnv` carries: enough to go on bit-identically.

A pickle holds the constructor's arguments, MuJoCo's integration state, the weld data, the RNG, the controller's
targets and joint reference, the reward tracker and the episode's layout, visual variation and spec; unpickling
builds a fresh env from the arguments and puts all of that back (``pickle`` and ``copy.deepcopy`` go through it).
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

#: Controller state beyond MuJoCo's and the joint reference's that a pickled env carries over.
REFERENCE_ATTRS = ("_target_pos", "_target_quat", "_gripper_cmd", "_hand_start")
#: The part of MuJoCo's state that determines the next steps (positions, velocities, actuation, mocap, time).
STATE_KIND = mujoco.mjtState.mjSTATE_INTEGRATION


def env_state(env: Any) -> dict[str, Any]:
    """The picklable state of ``env``, a ``RoboSubtaskEnv`` (its ``__getstate__``; typed ``Any``: env.py imports
    this module)."""
    state = np.empty(mujoco.mj_stateSize(env.model, STATE_KIND))
    mujoco.mj_getState(env.model, env.data, state, STATE_KIND)
    return {
        "kwargs": env._init_kwargs,
        "state": state,
        "eq_data": env.model.eq_data.copy(),
        "rng": env._np_random.bit_generator.state if env._np_random is not None else None,
        "refs": {name: getattr(env, name) for name in REFERENCE_ATTRS},
        "joint_reference": (env.reference.q.copy(), env.reference.qd.copy()),
        "reward": env._reward,
        "layout": env._layout,
        "scene_variation": env.scene_variation,
        "episode_spec": None if env.spec_task is env.scene_spec else env.spec_task,
    }


def restore_env(env: Any, state: dict[str, Any]) -> None:
    """Put ``state`` (from :func:`env_state`) back into ``env``, freshly built from ``state["kwargs"]``."""
    env.model.eq_data[:] = state["eq_data"]
    env.scene_variation = state.get("scene_variation")
    if env.scene_variation is not None:
        env._clutter.apply(env.model, env.data, env.scene_variation)
    mujoco.mj_setState(env.model, env.data, state["state"], STATE_KIND)
    mujoco.mj_forward(env.model, env.data)
    if state["rng"] is not None:
        env._np_random = np.random.Generator(np.random.PCG64())
        env._np_random.bit_generator.state = state["rng"]
    for name, value in state["refs"].items():
        setattr(env, name, value)
    env._layout = state["layout"]
    if state.get("episode_spec") is not None:
        env.spec_task = state["episode_spec"]
    env._reward = state.get("reward")
    env.reference.restore(*state["joint_reference"])
