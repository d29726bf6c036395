"""Rewards of RoboSubtask/Chain-v0 (robosubtask_env.tasks.chain_rewards): staged and dense pay per task of the
chain, on the instances it names, in order; the total is 1 exactly on the chain's success; sparse unchanged."""

from __future__ import annotations

import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import robosubtask_env  # noqa: F401  (registers the ids)
from robosubtask_env.env import RoboSubtaskEnv
from robosubtask_env.placement import set_free_pose
from robosubtask_env.rewards import SHAPING_SHARE, StagedReward
from robosubtask_env.subtasks import TASK_SEQUENCES
from robosubtask_env.tasks import TASKS
from robosubtask_env.tasks.chain_rewards import task_view

#: Task 1 moves the syrup onto the pink coaster, task 2 cleans the left patch (both set by the test as oracle).
CHAIN = "pick_place(syrup, pink_coaster); cleaning(dirt_left)"
STAGES_1 = len(TASK_SEQUENCES["pick_place"])
HOLD = np.zeros(7, dtype=np.float32)  # ee_delta: keep the pinch-site target, gripper open


@pytest.fixture(scope="module")
def staged() -> RoboSubtaskEnv:
    env = gym.make("RoboSubtask/Chain-v0", reward_type="staged")  # the scene spec has no stages: no error
    yield env.unwrapped
    env.close()


@pytest.fixture(scope="module")
def dense() -> RoboSubtaskEnv:
    env = RoboSubtaskEnv("chain", reward_type="dense")
    yield env
    env.close()


def _place_syrup(env: RoboSubtaskEnv) -> None:
    """Oracle: the syrup stood on the pink coaster (the first task's effect)."""
    adr = env.index.free_qpos["syrup"]
    xy = env.data.mocap_pos[env.index.markers["pink_coaster"]][:2]
    set_free_pose(env.data, adr, np.array([xy[0], xy[1], 0.0]), env.data.qpos[adr + 3 : adr + 7].copy())
    env.data.qvel[:] = 0.0


def _clear(env: RoboSubtaskEnv, patch: str) -> None:
    """Oracle: every spot of ``patch`` cleared."""
    spots = next(p for p in env.scene_spec.dirt_sets() if p.role == patch)
    env.data.userdata[spots.start : spots.start + spots.count] = 1.0


def _hold(env: RoboSubtaskEnv, steps: int) -> tuple[list[float], dict, bool]:
    rewards, info, terminated = [], {}, False
    for _ in range(steps):
        _, reward, terminated, truncated, info = env.step(HOLD)
        rewards.append(reward)
        assert not truncated
        if terminated:
            break
    return rewards, info, terminated


@pytest.mark.parametrize("reward_type", ["staged", "dense"])
def test_check_env(reward_type: str, staged: RoboSubtaskEnv, dense: RoboSubtaskEnv) -> None:
    env = staged if reward_type == "staged" else dense
    check_env(env, skip_render_check=True)
    _, info = env.reset(seed=0)
    assert env.reward_type == reward_type and info["stages_done"] == 0


def test_the_chain_stages_are_its_tasks_stages_one_share_per_task(staged: RoboSubtaskEnv) -> None:
    _, info = staged.reset(
        seed=1,
        options={
            "chain": "pick_pour(teal_bottle, yellow_bowl, white_coaster); "
            "pick_give(box); cleaning(dirt_right)"
        },
    )
    rewards = staged.spec_task.rewards
    singles = [TASKS[t].rewards.stages for t in ("pick_pour", "pick_give", "cleaning")]
    assert tuple(s.label for s in rewards.stages) == staged.spec_task.subtasks
    assert [s.done for s in rewards.stages] == [f"{i}/{s.done}" for i, st in enumerate(singles) for s in st]
    shares = np.split(np.array(rewards.weights), np.cumsum([len(s) for s in singles])[:-1])
    assert [sum(w) for w in shares] == pytest.approx([1 / 3] * 3)
    # every key a stage reads is measured, and the measures are those of the named instances
    measures = staged._measures(info)
    for stage in rewards.stages:
        assert stage.done in measures and (stage.shaping is None or stage.shaping.key in measures)
    pinch = staged.data.site_xpos[staged.index.pinch_site]
    teal, bowl = (staged.data.xpos[staged.index.bodies[n]] for n in ("teal_bottle", "yellow_bowl"))
    assert measures["0/source_to_cup"] == pytest.approx(np.hypot(*(teal - bowl)[:2]))
    box = staged.data.xpos[staged.index.bodies["box"]]  # the body origin: its base, as the measure reads
    assert measures["1/pinch_to_object"] == pytest.approx(np.linalg.norm(pinch - box))
    spots = next(p for p in staged.scene_spec.dirt_sets() if p.role == "dirt_right")
    head = staged.data.geom_xpos[staged.model.geom("mop_head").id]
    spot_ids = staged.index.dirt_mocap[spots.start : spots.start + spots.count]
    centre = staged.data.mocap_pos[spot_ids].mean(axis=0)
    assert measures["2/head_to_dirt"] == pytest.approx(np.linalg.norm(head - centre))
    assert measures["0/fraction_in_target"] == info["tasks"][0]["fraction_in_target"] == 0.0


def test_a_view_maps_the_single_tasks_roles_to_the_named_instances(staged: RoboSubtaskEnv) -> None:
    staged.reset(
        seed=2, options={"chain": "pick_pour(green_bottle, red_cup, blue_coaster); pick_give(syrup)"}
    )
    index, (pour, give) = staged.index, staged.spec_task.rewards.measure.parts
    view = pour[2]
    assert view.spec is TASKS["pick_pour"]
    assert {r: view.bodies[r] for r in ("source", "target")} == {
        "source": index.bodies["green_bottle"],
        "target": index.bodies["red_cup"],
    }
    assert view.markers == {"place": index.markers["blue_coaster"]}
    assert np.array_equal(view.particles, index.particle_sets["green_bottle"])
    assert give[2].weld_eq == index.hand_welds["syrup"]
    assert give[2].bodies == {"object": index.bodies["syrup"]}
    assert give[2].particles.size == 0 and give[2].dirt_mocap.size == 0
    staged.reset(seed=2, options={"chain": "cleaning(dirt_right)"})
    patch = next(p for p in staged.scene_spec.dirt_sets() if p.role == "dirt_right")
    clean = task_view(index, staged.model, staged.spec_task.evaluate.chain.tasks[0], TASKS["cleaning"])
    assert clean.bodies == {"mop": index.bodies["mop"]}
    assert clean.markers == {"dirt": index.markers["dirt_right"]}
    assert np.array_equal(clean.dirt_mocap, index.dirt_mocap[patch.start : patch.start + patch.count])


def test_task_one_done_pays_half_and_the_chains_success_the_rest(staged: RoboSubtaskEnv) -> None:
    _, info = staged.reset(seed=3, options={"chain": CHAIN})
    assert info["retracted"] and info["stages_done"] == 0  # the arm starts at its ready pose
    rewards, info, _ = _hold(staged, 3)
    assert rewards == [0.0, 0.0, 0.0]
    _place_syrup(staged)
    rewards, info, terminated = _hold(staged, 10)
    assert info["tasks"][0]["done"] and not terminated and not info["success"]
    assert sum(rewards) == pytest.approx(0.5, abs=1e-12) and info["stages_done"] == STAGES_1
    _clear(staged, "dirt_left")
    more, info, terminated = _hold(staged, 3)
    assert terminated and info["success"] and more == [pytest.approx(0.5)]
    assert sum(rewards + more) == 1.0  # exactly: the tracker's total is a whole number of tasks


def test_task_two_is_not_paid_before_task_one(staged: RoboSubtaskEnv) -> None:
    staged.reset(seed=3, options={"chain": CHAIN})
    _clear(staged, "dirt_left")  # the second task's effect first
    rewards, info, terminated = _hold(staged, 5)
    assert info["tasks"][1]["done"] and not terminated and sum(rewards) == 0.0 and info["stages_done"] == 0
    _place_syrup(staged)  # then the first: the chain succeeds, every stage is paid at once
    rewards, info, terminated = _hold(staged, 10)
    assert terminated and info["success"] and sum(rewards) == 1.0


def test_a_side_effect_keeps_the_last_stage_unpaid(staged: RoboSubtaskEnv) -> None:
    staged.reset(seed=3, options={"chain": CHAIN})
    _place_syrup(staged)
    _clear(staged, "dirt_right")  # the patch no task cleans
    _clear(staged, "dirt_left")
    rewards, info, terminated = _hold(staged, 10)
    assert info["tasks_done"] and not info["no_side_effects"] and not terminated
    assert sum(rewards) == pytest.approx(0.5) and info["stages_done"] == STAGES_1


def test_dense_is_staged_plus_telescoping_shaping(staged: RoboSubtaskEnv, dense: RoboSubtaskEnv) -> None:
    totals = {}
    for env in (staged, dense):
        _, info = env.reset(seed=3, options={"chain": CHAIN})
        first = env.spec_task.rewards.stages[0]
        weight = StagedReward(env.spec_task.rewards.stages, weights=env.spec_task.rewards.weights).weights[0]
        psi0 = SHAPING_SHARE * weight * first.shaping.progress(env._measures(info))
        _place_syrup(env)
        a, _, _ = _hold(env, 10)
        _clear(env, "dirt_left")
        b, info, terminated = _hold(env, 3)
        assert terminated and info["success"]
        totals[env.reward_type] = (a + b, psi0)
    staged_r, _ = totals["staged"]
    dense_r, psi0 = totals["dense"]
    assert weight == pytest.approx(0.5 / STAGES_1) and psi0 > 0.0
    assert not np.allclose(staged_r, dense_r)
    assert sum(dense_r) == pytest.approx(1.0 - psi0, abs=1e-9)  # every stage paid: the potential ends at 0


def test_pickled_env_keeps_the_chains_reward_progress(staged: RoboSubtaskEnv) -> None:
    staged.reset(seed=3, options={"chain": CHAIN})
    _place_syrup(staged)
    _hold(staged, 10)
    clone = pickle.loads(pickle.dumps(staged))
    assert clone._reward.paid == STAGES_1 and clone._reward.earned == pytest.approx(0.5)
    _clear(clone, "dirt_left")
    rewards, info, terminated = _hold(clone, 3)
    assert terminated and info["success"] and sum(rewards) == pytest.approx(0.5)
    clone.close()


def test_random_policy_episodes_stay_near_zero(staged: RoboSubtaskEnv) -> None:
    returns = []
    for seed in (1, 2):  # pick_place(green_bottle, blue_coaster); pick_give(syrup), and a cleaning and a pour
        staged.reset(seed=seed, options={"chain_length": 2})
        staged.action_space.seed(seed)
        total, info = 0.0, {}
        for _ in range(staged.spec_task.max_episode_steps):
            _, reward, terminated, truncated, info = staged.step(staged.action_space.sample())
            total += reward
            if terminated or truncated:
                break
        assert not info["success"]
        returns.append(total)
    assert max(returns) < 0.25, returns


def test_sparse_is_unchanged(staged: RoboSubtaskEnv) -> None:
    sparse = RoboSubtaskEnv("chain")
    actions = np.random.default_rng(0).uniform(-1, 1, (20, 7)).astype(np.float32)
    traces = {}
    for env in (sparse, staged):
        obs, info = env.reset(seed=4, options={"chain": CHAIN})
        assert ("stages_done" in info) == (env is staged)
        trace = [obs["robot"]["qpos"].tobytes()]
        for a in actions:
            obs, reward, _, _, info = env.step(a)
            trace.append(obs["robot"]["qpos"].tobytes())
            if env is sparse:
                assert reward == float(info["success"]) and "stages_done" not in info
        traces[env.reward_type] = trace
    assert traces["sparse"] == traces["staged"]
    sparse.reset(seed=4, options={"chain": CHAIN})
    _place_syrup(sparse)
    _clear(sparse, "dirt_left")
    rewards, info, terminated = _hold(sparse, 10)
    assert terminated and info["success"] and rewards[-1] == 1.0 and sum(rewards) == 1.0
    sparse.close()


def test_dm_env_passes_the_chains_staged_reward_through() -> None:
    from robosubtask_env import dm

    env = dm.load("chain", seed=3, task_options={"chain": CHAIN}, reward_type="staged")
    env.reset()
    base = env.gym_env.unwrapped
    _place_syrup(base)
    rewards = [env.step(HOLD).reward for _ in range(10)]
    _clear(base, "dirt_left")
    last = env.step(HOLD)
    assert sum(rewards) == pytest.approx(0.5) and last.last() and last.reward == pytest.approx(0.5)
    env.close()


def test_bench_env_times_the_chains_reward(staged: RoboSubtaskEnv) -> None:
    from robosubtask_cli.env_bench import reward_ms

    assert 0.0 < reward_ms(staged, 10) < 50.0
    assert reward_ms(RoboSubtaskEnv("pick_give"), 10) == 0.0  # sparse: the success flag, nothing to time


def test_along_the_skill_librarys_execution_each_stage_is_paid_in_its_own_subtask() -> None:
    from skills.executor import execute_plan
    from skills.plan import Plan

    class Recording(RoboSubtaskEnv):
        def reset(self, **kwargs):
            self.rewards, self.stages, self.ends = [], [], []
            return super().reset(**kwargs)

        def step(self, action):
            obs, reward, terminated, truncated, info = super().step(action)
            self.rewards.append(reward)
            self.stages.append(info["stages_done"])
            self.ends.append((terminated, truncated))
            return obs, reward, terminated, truncated, info

    chain = "pick_place(syrup, pink_coaster); pick_give(box)"
    env = Recording("chain", action_mode="ee_abs", reward_type="staged", task_options={"chain": chain})
    # Seed 3: a plan of the chain env's task without its chain is a free layout too (carried at the single tasks'
    # safe height, the syrup knocked the teal bottle over on this layout).
    env.reset(seed=3)  # the chain's spec, whose labels and bindings the executor runs
    labels = env.spec_task.subtasks
    result = execute_plan(env, Plan("chain", labels, ()), seed=3, perception="ground_truth")
    assert result.success, result.failure
    rewards = np.array(env.rewards)
    paid = np.flatnonzero(rewards)
    # one stage at a time, each while the executor runs that very sub-task, the first task's retract included
    assert [result.step_labels[i] for i in paid] == list(labels)
    assert list(np.array(env.stages)[paid]) == list(range(1, len(labels) + 1))
    assert np.allclose(rewards[paid], env.spec_task.rewards.weights)
    assert paid[-1] == len(rewards) - 1 and env.ends[-1] == (True, False) and rewards.sum() == 1.0
    env.close()
