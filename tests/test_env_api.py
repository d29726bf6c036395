"""The Gymnasium contract: registration, spaces, determinism, vectorisation, bad input, physics blow-ups."""

from __future__ import annotations

import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import robosubtask_env
from robosubtask_env.env import RoboSubtaskEnv

IDS = list(robosubtask_env.ENV_IDS)


def flatten(obs: dict) -> np.ndarray:
    """All arrays of a (nested) observation dict, in key order, as one vector."""
    return np.concatenate(
        [flatten(v) if isinstance(v, dict) else np.ravel(v) for _, v in sorted(obs.items())]
    )


@pytest.mark.parametrize("env_id", IDS)
def test_check_env_passes(env_id: str) -> None:
    env = gym.make(env_id)
    check_env(env.unwrapped, skip_render_check=True)
    assert env.spec.max_episode_steps == env.unwrapped.spec_task.max_episode_steps


def test_check_env_with_camera_observations() -> None:
    env = RoboSubtaskEnv("pick_place", obs_mode="rgbd", camera_size=(64, 48), render_mode="rgb_array")
    check_env(env, skip_render_check=True)
    obs, _ = env.reset(seed=0)
    assert obs["images"]["wrist_rgb"].shape == (48, 64, 3)
    depth = obs["images"]["wrist_depth"]
    assert depth.shape == (48, 64, 1) and np.all(depth > 0) and np.isfinite(depth).all()
    assert env.render().shape == (360, 480, 3)
    depth_env = RoboSubtaskEnv("pick_place", render_mode="depth_array", render_size=(64, 48))
    depth_env.reset(seed=0)
    depth = depth_env.render()
    # the overview camera stands about 3 m from the table (2.9 m to the workspace centre)
    assert depth.shape == (48, 64) and depth.dtype == np.float32 and 0.3 < float(np.median(depth)) < 5.0


def rollout(env: gym.Env, seed: int, steps: int) -> list[np.ndarray]:
    obs, _ = env.reset(seed=seed)
    out = [flatten(obs)]
    rng = np.random.default_rng(seed)
    for _ in range(steps):
        obs, *_ = env.step(env.action_space.sample() * 0 + rng.uniform(-0.5, 0.5, env.action_space.shape))
        out.append(flatten(obs))
    return out


def test_same_seed_is_bit_identical_even_after_other_episodes() -> None:
    env = RoboSubtaskEnv("pick_pour")
    first = rollout(env, seed=7, steps=200)
    rollout(env, seed=3, steps=50)  # an unrelated episode in between
    second = rollout(env, seed=7, steps=200)
    fresh = rollout(RoboSubtaskEnv("pick_pour"), seed=7, steps=200)
    for a, b, c in zip(first, second, fresh, strict=True):
        assert np.array_equal(a, b) and np.array_equal(a, c)
    other = rollout(env, seed=8, steps=1)
    assert not np.array_equal(first[0], other[0])  # the layout really depends on the seed


def test_reset_restores_hand_over_weld_and_dirt_flags() -> None:
    env = RoboSubtaskEnv("pick_give")
    env.reset(seed=0)
    env.data.eq_active[env.index.weld_eq] = 1
    env.model.eq_data[env.index.weld_eq, 3:6] = 0.3
    env.reset(seed=0)
    assert env.data.eq_active[env.index.weld_eq] == 0
    clean = RoboSubtaskEnv("cleaning")
    clean.reset(seed=0)
    clean.data.userdata[:] = 1.0
    _, info = clean.reset(seed=0)
    assert info["fraction_cleared"] == 0.0


def test_pickle_round_trip_continues_identically() -> None:
    env = RoboSubtaskEnv("cleaning")
    env.reset(seed=2)
    for _ in range(5):
        env.step(np.full(7, 0.3))
    clone = pickle.loads(pickle.dumps(env))
    action = np.array([0.2, -0.1, 0.1, 0.0, 0.1, 0.0, 1.0])
    a = flatten(env.step(action)[0])
    b = flatten(clone.step(action)[0])
    assert np.array_equal(a, b)


def test_async_vector_env() -> None:
    envs = gym.make_vec("RoboSubtask/PickPlace-v0", num_envs=2, vectorization_mode="async")
    try:
        obs, _ = envs.reset(seed=[0, 1])
        assert obs["robot"]["qpos"].shape == (2, 7)
        assert not np.array_equal(obs["objects"]["object"][0], obs["objects"]["object"][1])
        obs, reward, term, trunc, info = envs.step(np.zeros((2, 7), dtype=np.float32))
        assert reward.shape == (2,) and "success" in info
    finally:
        envs.close()


@pytest.mark.parametrize(
    ("action", "message"),
    [
        (np.zeros(6), "shape"),
        (np.array([0, 0, np.nan, 0, 0, 0, 0.0]), "non-finite"),
        (np.full(7, np.inf), "non-finite"),
    ],
)
def test_bad_actions_raise_clear_errors(action: np.ndarray, message: str) -> None:
    env = RoboSubtaskEnv("pick_place")
    env.reset(seed=0)
    with pytest.raises(ValueError, match=message):
        env.step(action)


def test_out_of_range_actions_are_clipped() -> None:
    env = RoboSubtaskEnv("pick_place")
    env.reset(seed=0)
    start = env.target_pose[0]
    env.step(np.array([100.0, 0, 0, 0, 0, 0, 5.0]))
    moved = env.target_pose[0] - start
    assert np.isclose(moved[0], 0.05) and np.allclose(moved[1:], 0.0)
    assert env.gripper_command == 1.0


def test_zero_quaternion_and_unknown_options_raise() -> None:
    env = RoboSubtaskEnv("pick_place", action_mode="ee_abs")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="zero quaternion"):
        env.step(np.array([0.5, 0, 0.3, 0, 0, 0, 0, 0.0]))
    for kwargs, text in [
        ({"task": "juggle"}, "unknown task"),
        ({"action_mode": "torque"}, "action_mode"),
        ({"obs_mode": "lidar"}, "obs_mode"),
        ({"cameras": ("nope",)}, "camera"),
    ]:
        with pytest.raises(ValueError, match=text):
            RoboSubtaskEnv(**{"task": "pick_place", **kwargs})


def test_joint_mode_respects_speed_limits() -> None:
    env = RoboSubtaskEnv("pick_place", action_mode="joint")
    obs, _ = env.reset(seed=0)
    target = obs["robot"]["qpos"] + np.array([1.0, -0.8, 1.0, 0.8, -1.0, 0.9, -1.0])
    speeds = []
    for _ in range(20):
        obs, *_ = env.step(np.concatenate([target, [0.0]]))
        speeds.append(np.abs(obs["robot"]["qvel"]))
    limits = robosubtask_env.gen3.VELOCITY_LIMITS
    assert np.all(np.max(speeds, axis=0) <= limits * 1.1)
    assert np.max(np.abs(obs["robot"]["qpos"] - target)) < 0.05


def test_ee_delta_tracks_with_ik() -> None:
    env = RoboSubtaskEnv("pick_place")
    obs, _ = env.reset(seed=0)
    start = obs["robot"]["ee_pos"].copy()
    for _ in range(10):
        obs, *_ = env.step(np.array([0, -0.4, -0.3, 0, 0, 0, 0.0]))  # over the (non-colliding) target disc
    for _ in range(10):
        obs, *_ = env.step(np.zeros(7))
    assert np.allclose(obs["robot"]["ee_pos"] - start, [0, -0.2, -0.15], atol=0.003)


def test_physics_blow_up_truncates_instead_of_crashing() -> None:
    env = RoboSubtaskEnv("pick_place")
    env.reset(seed=0)
    env.data.qvel[:] = np.nan
    obs, reward, terminated, truncated, info = env.step(np.zeros(7))
    assert truncated and not terminated
    assert "physics_error" in info and not info["physics"]["ok"]
    assert env.observation_space.contains(obs)
