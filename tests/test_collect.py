"""``robosubtask collect``: the skill library's executions as a Minari dataset that loads back, replays and is
labelled by the executor's own steps; failed episodes kept and flagged; bad ids refused before any work."""

from __future__ import annotations

import numpy as np
import pytest

minari = pytest.importorskip("minari")

from robosubtask_cli.main import main  # noqa: E402
from robosubtask_cli.minari_dataset import (  # noqa: E402
    NO_SUBTASK,
    CollectJob,
    datasets_root,
    record_episode,
    write_dataset,
)
from robosubtask_env.env import RoboSubtaskEnv  # noqa: E402
from robosubtask_env.subtasks import SUBTASKS, TASK_SEQUENCES  # noqa: E402
from skills.executor import execute_plan  # noqa: E402
from skills.primitives import SkillFailure  # noqa: E402
from skills.primitives.grasping import Pick  # noqa: E402

DATASET = "robosubtask/pick_place/expert-v0"
COLLECT = ["collect", "--task", "pick_place", "--episodes", "2", "--perception", "ground_truth", "--quiet"]


@pytest.fixture(scope="module")
def root(tmp_path_factory):
    """A datasets root holding one 2-episode pick & place dataset (state obs, staged reward, seeds 3, 4)."""
    folder = tmp_path_factory.mktemp("minari")
    assert main([*COLLECT, "--root", str(folder), "--reward-type", "staged", "--seed", "3"]) == 0
    return folder


@pytest.fixture()
def dataset(root):
    with datasets_root(root):
        yield minari.load_dataset(DATASET)


def flat(obs: dict, t: int | slice = slice(None)) -> np.ndarray:
    """The state observation (robot and objects) at ``t`` as one array, keys in order."""
    parts = [np.atleast_2d(obs[g][k][t]) for g in ("robot", "objects") for k in sorted(obs[g])]
    return np.concatenate(parts, axis=-1)


def test_dataset_loads_back_with_the_right_shapes_and_metadata(dataset) -> None:
    assert dataset.total_episodes == 2
    spec = dataset.spec.env_spec
    assert spec.id == "RoboSubtask/PickPlace-v0" and spec.max_episode_steps == 500
    assert spec.kwargs == {
        "task": "pick_place",
        "action_mode": "ee_abs",
        "obs_mode": "state",
        "reward_type": "staged",
    }
    meta = dataset.storage.metadata
    assert meta["failed_episode_ids"] == [] and meta["unrecorded"] == []
    assert meta["subtask_labels"] == list(SUBTASKS) and meta["robosubtask"]["seeds"] == [3, 4]
    seeds = [m["seed"] for m in dataset.storage.get_episode_metadata(range(2))]
    assert seeds == [3, 4]
    for ep in dataset.iterate_episodes():
        n = len(ep.actions)
        assert ep.actions.shape == (n, 8) and ep.actions.dtype == np.float64
        assert ep.observations["robot"]["qpos"].shape == (n + 1, 7)
        assert ep.observations["objects"]["object"].shape == (n + 1, 7)
        assert ep.rewards.shape == ep.terminations.shape == ep.truncations.shape == (n,)
        assert ep.infos["success"].shape == (n + 1,) and ep.infos["subtask"].shape == (n + 1,)
        # a success ends the episode, with the staged reward's whole 1 paid over it
        assert ep.terminations[-1] and not ep.terminations[:-1].any() and not ep.truncations.any()
        assert ep.infos["success"][-1] and not ep.infos["success"][:-1].any()
        assert ep.rewards.sum() == pytest.approx(1.0) and ep.infos["stages_done"][-1] == 5


def test_actions_replayed_from_the_seed_reproduce_the_observations(dataset) -> None:
    env = dataset.recover_environment()
    assert env.unwrapped.reward_type == "staged"
    for ep, meta in zip(
        dataset.iterate_episodes(), dataset.storage.get_episode_metadata(range(2)), strict=True
    ):
        obs, _ = env.reset(seed=meta["seed"])
        replayed, rewards = [flat(obs, None)], []
        for action in ep.actions:
            obs, reward, terminated, truncated, _ = env.step(action)
            replayed.append(flat(obs, None))
            rewards.append(reward)
        assert terminated and not truncated
        np.testing.assert_allclose(np.concatenate(replayed), flat(ep.observations), rtol=0, atol=1e-9)
        np.testing.assert_array_equal(rewards, ep.rewards)
    env.close()


def test_the_step_labels_are_the_executors(dataset) -> None:
    env = RoboSubtaskEnv("pick_place", action_mode="ee_abs", reward_type="staged")
    for ep, seed in zip(dataset.iterate_episodes(), (3, 4), strict=True):
        result = execute_plan(env, TASK_SEQUENCES["pick_place"], seed=seed, perception="ground_truth")
        labels = ep.infos["subtask"]
        assert labels[0] == NO_SUBTASK
        assert [SUBTASKS[i] for i in labels[1:]] == result.step_labels
        assert [
            s for i, s in enumerate(result.step_labels) if s != result.step_labels[i - 1] or i == 0
        ] == list(TASK_SEQUENCES["pick_place"])
    env.close()


def test_a_failed_episode_is_kept_and_flagged(tmp_path, monkeypatch) -> None:
    def refuse(self, ctx, binding):
        ctx.wait(3)
        raise SkillFailure("test: the grasp is refused")

    monkeypatch.setattr(Pick, "run", refuse)
    rows = [record_episode(CollectJob("pick_give", seed, perception="ground_truth")) for seed in (0, 1)]
    assert [r["success"] for r in rows] == [False, False] and all(r["files"] for r in rows)
    dataset, unrecorded = write_dataset(
        rows, "robosubtask/pick_give/failed-v0", tmp_path, {"task": "pick_give", "perception": "ground_truth"}
    )
    assert unrecorded == [] and dataset.storage.metadata["failed_episode_ids"] == [0, 1]
    for ep, row in zip(dataset.iterate_episodes(), rows, strict=True):
        assert len(ep.actions) == row["control_steps"]
        assert ep.truncations[-1] and not ep.terminations.any() and not ep.infos["success"].any()
        assert {SUBTASKS[i] for i in ep.infos["subtask"][1:]} == {"reach", "pick"}


def test_rgb_observations_are_recorded_as_images(tmp_path) -> None:
    args = ["collect", "--task", "pick_give", "--episodes", "1", "--perception", "ground_truth", "--quiet"]
    assert main([*args, "--obs-mode", "rgb", "--root", str(tmp_path)]) == 0
    with datasets_root(tmp_path):
        dataset = minari.load_dataset("robosubtask/pick_give/expert-v0")
    ep = next(iter(dataset.iterate_episodes()))
    images = ep.observations["images"]["wrist_rgb"]
    assert images.shape == (len(ep.actions) + 1, 128, 128, 3) and images.dtype == np.uint8
    assert images.std() > 5  # a real wrist view, not a blank frame


def test_bad_or_existing_dataset_ids_are_refused_before_any_episode(root, tmp_path, capsys) -> None:
    assert main([*COLLECT, "--root", str(tmp_path), "--dataset-id", "pick place"]) == 2
    assert "is not a Minari dataset id" in capsys.readouterr().err
    assert main([*COLLECT, "--root", str(root)]) == 2
    assert "already exists" in capsys.readouterr().err
    assert main([*COLLECT, "--root", str(tmp_path), "--episodes", "0"]) == 2
    assert list(tmp_path.iterdir()) == []  # nothing was written


def episodes_of(
    root, dataset_id: str = DATASET
) -> list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
    with datasets_root(root):
        dataset = minari.load_dataset(dataset_id)
    return [
        (flat(e.observations), e.actions, e.rewards, e.infos["subtask"]) for e in dataset.iterate_episodes()
    ]


def test_worker_processes_record_the_same_dataset(root, tmp_path) -> None:
    args = [*COLLECT, "--root", str(tmp_path), "--reward-type", "staged", "--seed", "3", "--workers", "2"]
    assert main(args) == 0
    for mine, theirs in zip(episodes_of(tmp_path), episodes_of(root), strict=True):
        for a, b in zip(mine, theirs, strict=True):
            np.testing.assert_array_equal(a, b)
