"""Rewards for learning (robosubtask_env.rewards): sparse unchanged, staged paid per sub-task in order along the
skill library's rollout, dense shaping on top, random policies near 0, through gym.make, dm_env and pickling."""

from __future__ import annotations

import dataclasses
import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import robosubtask_env
from robosubtask_env import dm
from robosubtask_env.env import RoboSubtaskEnv
from robosubtask_env.rewards import (
    REWARD_TYPES,
    SHAPING_SHARE,
    Shaping,
    Stage,
    StagedReward,
    concat_stages,
    make_tracker,
    prefix_measures,
)
from robosubtask_env.subtasks import TASK_SEQUENCES
from robosubtask_env.tasks import PICK_PLACE, TASKS
from skills.executor import execute_plan
from skills.library import default_library


class RecordingEnv(RoboSubtaskEnv):
    """The env, keeping every step's action, reward, flags and stage count (the executor sees a plain env)."""

    def reset(self, **kwargs):
        self.actions, self.rewards, self.ends, self.stages = [], [], [], []
        return super().reset(**kwargs)

    def step(self, action):
        obs, reward, terminated, truncated, info = super().step(action)
        self.actions.append(np.array(action))
        self.rewards.append(reward)
        self.ends.append((terminated, truncated))
        self.stages.append(info.get("stages_done"))
        return obs, reward, terminated, truncated, info


@pytest.fixture(scope="module")
def library():
    return default_library()


def scripted(task: str, reward_type: str, library, seed: int = 11) -> tuple[RecordingEnv, object]:
    env = RecordingEnv(task, action_mode="ee_abs", reward_type=reward_type)
    result = execute_plan(env, TASK_SEQUENCES[task], seed=seed, library=library, perception="ground_truth")
    return env, result


@pytest.mark.parametrize("reward_type", REWARD_TYPES)
@pytest.mark.parametrize("env_id", list(robosubtask_env.ENV_IDS))
def test_check_env_in_every_mode(env_id: str, reward_type: str) -> None:
    env = gym.make(env_id, reward_type=reward_type)
    check_env(env.unwrapped, skip_render_check=True)
    assert env.unwrapped.reward_type == reward_type
    env.close()


def test_sparse_is_the_default_and_staged_leaves_observations_bit_identical() -> None:
    envs = {rt: RoboSubtaskEnv("pick_pour", reward_type=rt) for rt in REWARD_TYPES}
    assert RoboSubtaskEnv("pick_pour").reward_type == "sparse"
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (25, 7))
    traces = {}
    for rt, env in envs.items():
        obs, info = env.reset(seed=4)
        trace = [obs["robot"]["qpos"].tobytes(), obs["objects"]["source"].tobytes()]
        assert ("stages_done" in info) == (rt != "sparse")
        for a in actions:
            obs, reward, _, _, info = env.step(a)
            trace += [obs["robot"]["qpos"].tobytes(), obs["objects"]["source"].tobytes()]
            if rt == "sparse":
                assert reward == float(info["success"]) and "stages_done" not in info
        traces[rt] = trace
    assert traces["sparse"] == traces["staged"] == traces["dense"]


@pytest.mark.parametrize("task", sorted(TASK_SEQUENCES))
def test_staged_reward_rises_through_every_subtask_in_order(task: str, library) -> None:
    env, result = scripted(task, "staged", library)
    assert result.success, result.failure
    rewards, stages = np.array(env.rewards), np.array(env.stages)
    labels = result.step_labels
    assert len(labels) == len(rewards) == result.control_steps
    paid_at = np.flatnonzero(rewards)
    weights = StagedReward(env.spec_task.rewards.stages).weights
    # one payment per sub-task, one stage at a time, each while the executor runs that very sub-task
    assert len(paid_at) == len(TASK_SEQUENCES[task])
    assert list(stages[paid_at]) == list(range(1, len(paid_at) + 1))
    assert [labels[i] for i in paid_at] == list(TASK_SEQUENCES[task])
    assert np.allclose(rewards[paid_at], weights)
    assert np.all(rewards >= 0) and np.all(np.diff(stages) >= 0)
    # the last payment is the step that succeeds and ends the episode; the total is the maximum, 1
    assert paid_at[-1] == len(rewards) - 1 and env.ends[-1] == (True, False)
    assert sum(rewards) == pytest.approx(1.0, abs=1e-12)
    env.close()


@pytest.mark.parametrize("task", ["pick_place", "cleaning"])
def test_dense_reward_is_staged_plus_telescoping_shaping(task: str, library) -> None:
    staged_env, _ = scripted(task, "staged", library)
    dense_env, result = scripted(task, "dense", library)
    assert result.success
    staged, dense = np.array(staged_env.rewards), np.array(dense_env.rewards)
    assert len(staged) == len(dense) and not np.allclose(staged, dense)
    shaping = dense - staged
    # potential-based: the shaping sums to -Psi_0 (the episode ends with every stage paid, potential 0)
    first = dense_env.spec_task.rewards.stages[0]
    tracker = StagedReward(dense_env.spec_task.rewards.stages, "dense")
    _, info = dense_env.reset(seed=11)
    psi0 = SHAPING_SHARE * tracker.weights[0] * first.shaping.progress(dense_env._measures(info))
    assert shaping.sum() == pytest.approx(-psi0, abs=1e-9)
    # while the robot approaches its first goal the shaping pays, before any stage is
    first_paid = int(np.flatnonzero(staged)[0])
    assert shaping[:first_paid].sum() > 0.0 and np.count_nonzero(shaping[:first_paid]) == first_paid
    assert dense.sum() == pytest.approx(1.0 - psi0, abs=1e-9)


def test_random_policy_episodes_stay_near_zero() -> None:
    returns = []
    for env_id in robosubtask_env.ENV_IDS:
        env = gym.make(env_id, reward_type="staged")
        for seed in (0, 1):
            env.reset(seed=seed)
            env.action_space.seed(seed)
            total, done, info = 0.0, False, {}
            while not done:
                _, reward, terminated, truncated, info = env.step(env.action_space.sample())
                total += reward
                done = terminated or truncated
            assert not info["success"] and info["stages_done"] < len(env.unwrapped.spec_task.subtasks) - 1
            returns.append(total)
        env.close()
    assert max(returns) < 0.5 and float(np.mean(returns)) < 0.1, returns


def test_dm_env_passes_the_staged_reward_through(library) -> None:
    gym_env, result = scripted("pick_give", "staged", library, seed=3)
    assert result.success
    env = dm.load("pick_give", seed=3, action_mode="ee_abs", reward_type="staged")
    first = env.reset()
    assert first.first()
    rewards, last = [], None
    for action in gym_env.actions:
        last = env.step(action)
        rewards.append(last.reward)
    assert rewards == gym_env.rewards and sum(rewards) == pytest.approx(1.0)
    assert last.last() and last.discount == 0.0
    env.close()


def test_pickled_env_keeps_its_reward_progress(library) -> None:
    env, result = scripted("pick_place", "staged", library, seed=2)
    half = int(np.flatnonzero(env.rewards)[2]) + 1  # just after the third stage was paid
    replay = RoboSubtaskEnv("pick_place", action_mode="ee_abs", reward_type="staged")
    replay.reset(seed=2)
    for action in env.actions[:half]:
        replay.step(action)
    clone = pickle.loads(pickle.dumps(replay))
    rest = [clone.step(a)[1] for a in env.actions[half:]]
    assert clone._reward.paid == len(TASK_SEQUENCES["pick_place"])
    assert rest == env.rewards[half:]


def test_stage_order_and_the_final_stage() -> None:
    stages = (
        Stage("reach", "a", Shaping("d", 0.1)),
        Stage("pick", "b"),
        Stage("retract", "success", final=True),
    )
    tracker = StagedReward(stages, "staged")
    state = {"a": False, "b": True, "success": False, "d": 1.0}
    tracker.reset(state)
    assert tracker.step(state, False) == 0.0  # b holds, but a came first and has not been paid
    assert tracker.step({**state, "a": True}, False) == pytest.approx(2 / 3)  # a, then b, on one step
    assert tracker.step({**state, "success": True}, True) == pytest.approx(1 / 3)
    assert tracker.earned == 1.0 and tracker.next_stage is None
    # success pays every stage not paid yet (the predicates judge success), never more than the total
    fresh = StagedReward(stages, "staged")
    fresh.reset(state)
    assert fresh.step({"a": False, "b": False, "success": True, "d": 1.0}, True) == 1.0
    assert fresh.step({"a": True, "b": True, "success": True, "d": 1.0}, True) == 0.0
    # sparse is the success flag; dense adds the next stage's potential difference
    assert make_tracker(PICK_PLACE.rewards, "sparse", "pick_place") is None
    dense = StagedReward(stages, "dense")
    dense.reset({**state, "d": 0.3})
    gain = dense.step({**state, "d": 0.1}, False)
    assert gain == pytest.approx(SHAPING_SHARE / 3 * (np.tanh(3.0) - np.tanh(1.0)))


def test_a_chain_pays_per_task() -> None:
    pick, give = TASKS["pick_place"].rewards.stages, TASKS["pick_give"].rewards.stages
    stages, weights = concat_stages([("0", pick), ("1", give)])
    assert len(stages) == len(pick) + len(give) and stages[-1].done == "1/success"
    assert sum(weights[: len(pick)]) == pytest.approx(0.5) and sum(weights) == pytest.approx(1.0)
    tracker = StagedReward(stages, "staged", weights)
    measures = {
        **prefix_measures({s.done: False for s in pick}, "0"),
        **prefix_measures({s.done: False for s in give}, "1"),
    }
    assert set(measures) == {s.done for s in stages}
    tracker.reset(measures)
    # the first task's success pays its remaining stages (half the chain), not the second task's
    assert tracker.step({**measures, "0/success": True}, False) == pytest.approx(0.5)
    assert tracker.paid == len(pick)
    assert tracker.step({**measures, "0/success": True, "1/reached": True}, False) == pytest.approx(0.125)


def test_bad_reward_arguments_are_named() -> None:
    with pytest.raises(ValueError, match="unknown reward_type 'shaped'"):
        RoboSubtaskEnv("pick_place", reward_type="shaped")
    bare = dataclasses.replace(PICK_PLACE, rewards=None)
    RoboSubtaskEnv(bare)  # sparse needs no stages
    with pytest.raises(ValueError, match="declares no reward stages"):
        RoboSubtaskEnv(bare, reward_type="staged")
    with pytest.raises(ValueError, match="do not follow its sub-tasks"):
        dataclasses.replace(
            PICK_PLACE, rewards=dataclasses.replace(PICK_PLACE.rewards, stages=PICK_PLACE.rewards.stages[1:])
        )
