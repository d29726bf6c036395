"""The skill library's executions recorded as a Minari dataset (``robosubtask collect``).

Each episode runs in a job (a worker process with ``--workers``/``--backend ray``): the task's registered
Gymnasium env (``gym.make`` with ``action_mode="ee_abs"``, the chosen ``obs_mode`` and ``reward_type``) is
wrapped in ``minari.DataCollector`` and the executor (:func:`skills.executor.execute_plan`) runs the task's
sub-task sequence *through* that wrapper, so every control step it takes is recorded: observations, actions,
rewards, terminations, truncations and a fixed set of infos (:func:`recorded_info`): ``success``, the task's
predicates, ``physics_ok``, ``stages_done`` (staged/dense rewards) and ``subtask``, the index in
:data:`~robosubtask_env.subtasks.SUBTASKS` of the skill that issued the step (``-1`` on the reset
observation; ``infos["subtask"][t + 1]`` labels ``actions[t]``). Nothing steps the env past
``terminated``/``truncated``; an execution that fails before is ended by the collector as truncated and kept.

A job records its episode into a one-episode dataset of its own (in a private temporary folder) and returns the
dataset's files, so it works wherever the job ran; the parent combines the parts in episode order with
``minari.combine_datasets`` inside a temporary folder of the datasets root and moves the finished dataset into
place, so a crash leaves no half-written dataset. Dataset-level metadata: ``failed_episode_ids`` (kept and
flagged, not dropped), ``subtask_labels``, ``unrecorded`` (seeds that made no step or raised, with the
cause) and ``robosubtask`` (task, perception, obs mode, reward type, seeds).

Actions are stored as float64, as the skills sent them: the dataset's action space is the env's Box with a
float64 dtype, so replaying them reproduces the episode exactly. Images (``obs_mode="rgb"``) are uint8 Box
observations inside the Dict space; the final dataset stores them JPEG-encoded (Minari's default; lossy).
"""

from __future__ import annotations

import contextlib
import os
import tempfile
import time
import warnings
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from robosubtask_env.registration import ENV_IDS
from robosubtask_env.subtasks import SUBTASKS, TASK_SEQUENCES

__all__ = [
    "NO_SUBTASK",
    "CollectJob",
    "check_dataset_id",
    "datasets_root",
    "record_episode",
    "recorded_info",
    "write_dataset",
]

#: ``infos["subtask"]`` of the reset observation, which no skill's action produced.
NO_SUBTASK = -1
#: Id of each job's one-episode dataset inside its private folder.
PART_ID = "part-v0"
#: Who made the data, for Minari's metadata.
ALGORITHM = "RoboSubtask skill library (DMP skills, mink IK), the task's ground-truth sub-task plan"
#: env info keys left out of the recording: ``physics`` is a nested health report (``physics_ok`` stands for
#: it) and ``physics_error`` exists only on a blow-up, while Minari needs the same keys on every step.
DROPPED_INFO = ("physics", "physics_error")
#: Task name -> its Gymnasium id.
TASK_ENV_IDS = {task: env_id for env_id, task in ENV_IDS.items()}


@dataclass(frozen=True)
class CollectJob:
    """One episode to record: the task, its reset seed, and the env's and the executor's options."""

    task: str
    seed: int
    obs_mode: str = "state"
    perception: str = "camera"
    reward_type: str = "sparse"


@contextlib.contextmanager
def datasets_root(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Point Minari (``MINARI_DATASETS_PATH``) at ``path`` for the duration of the block."""
    before = os.environ.get("MINARI_DATASETS_PATH")
    os.environ["MINARI_DATASETS_PATH"] = str(path)
    try:
        yield Path(path)
    finally:
        if before is None:
            os.environ.pop("MINARI_DATASETS_PATH", None)
        else:
            os.environ["MINARI_DATASETS_PATH"] = before


def check_dataset_id(dataset_id: str, root: str | os.PathLike[str]) -> Path:
    """Where ``dataset_id`` will live under ``root``.

    Raises:
        ValueError: a malformed id (Minari's ``(namespace/)name-vN``) or one that already exists there.
    """
    from minari.dataset.minari_dataset import parse_dataset_id

    try:
        parse_dataset_id(dataset_id)
    except ValueError:
        raise ValueError(
            f"--dataset-id {dataset_id!r} is not a Minari dataset id: expected (namespace/)name-v<version>, "
            "e.g. robosubtask/pick_place/expert-v0"
        ) from None
    target = Path(root) / dataset_id
    if target.exists():
        raise ValueError(
            f"dataset {dataset_id!r} already exists in {root} ({target}); delete it or pick another version"
        )
    return target


def recorded_info(info: dict[str, Any], subtask: int) -> dict[str, Any]:
    """The fixed info record of one step (see the module doc)."""
    record = {key: value for key, value in info.items() if key not in DROPPED_INFO}
    record["physics_ok"] = bool(info["physics"]["ok"])
    record["subtask"] = np.int64(subtask)
    return record


def _labelled_steps(current: list[int]) -> type:
    """A ``StepDataCallback`` class that records :func:`recorded_info` with the label in ``current[0]``."""
    from minari import StepDataCallback

    class LabelledSteps(StepDataCallback):
        def __call__(self, env, obs, info, action=None, rew=None, terminated=None, truncated=None):
            data = super().__call__(env, obs, info, action, rew, terminated, truncated)
            data["info"] = recorded_info(info, NO_SUBTASK if action is None else current[0])
            return data

    return LabelledSteps


def _float64_box(space: Any) -> Any:
    from gymnasium import spaces

    return spaces.Box(space.low.astype(np.float64), space.high.astype(np.float64), dtype=np.float64)


def record_episode(job: CollectJob) -> dict[str, Any]:
    """Record one episode (module level: it runs in worker processes); returns its row and the files of its
    one-episode dataset (``files``: relative path -> bytes; empty if the execution made no step or raised)."""
    t0 = time.process_time()
    row: dict[str, Any] = {"seed": job.seed, "files": {}, "error": None}
    try:
        with tempfile.TemporaryDirectory(prefix="robosubtask-collect-") as tmp, datasets_root(tmp):
            row.update(_run_and_record(job, Path(tmp)))
    except Exception as exc:  # reported in the episode's row; the other episodes go on
        row["error"] = f"{type(exc).__name__}: {exc}"
    row["cpu_s"] = time.process_time() - t0
    return row


def _run_and_record(job: CollectJob, tmp: Path) -> dict[str, Any]:
    import gymnasium as gym
    from minari import DataCollector

    from skills.executor import execute_plan

    env = gym.make(
        TASK_ENV_IDS[job.task], action_mode="ee_abs", obs_mode=job.obs_mode, reward_type=job.reward_type
    )
    current = [NO_SUBTASK]
    collector = DataCollector(
        env,
        step_data_callback=_labelled_steps(current),
        record_infos=True,
        action_space=_float64_box(env.action_space),
        jpeg_encoding=False,  # lossless in the part; the combined dataset encodes once
    )
    try:
        result = execute_plan(
            collector,
            TASK_SEQUENCES[job.task],
            seed=job.seed,
            perception=job.perception,
            before_step=lambda skill: current.__setitem__(0, SUBTASKS.index(skill)),
        )
        files: dict[str, bytes] = {}
        if result.control_steps:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # Minari's reminders of optional metadata
                collector.create_dataset(PART_ID, algorithm_name=ALGORITHM, author="robosubtask")
            files = {
                str(p.relative_to(tmp)): p.read_bytes() for p in (tmp / PART_ID).rglob("*") if p.is_file()
            }
    finally:
        collector.close()
    return {
        "success": result.success,
        "failure": result.failure,
        "control_steps": result.control_steps,
        "labels": result.step_labels,
        "files": files,
    }


def write_dataset(
    rows: Sequence[dict[str, Any]], dataset_id: str, root: str | os.PathLike[str], about: dict[str, Any]
) -> tuple[Any, list[dict[str, Any]]]:
    """Combine the recorded episodes of ``rows`` (in order) into ``dataset_id`` under ``root``.

    Returns the loaded dataset and the dataset-level ``unrecorded`` list. ``about`` goes into the metadata's
    ``robosubtask`` entry.

    Raises:
        ValueError: no episode was recorded, or the id appeared in ``root`` meanwhile.
    """
    import minari
    import minari.namespace
    from minari import EpisodeMetadataCallback, MinariDataset

    recorded = [r for r in rows if r["files"]]
    unrecorded = [
        {"seed": r["seed"], "cause": r["error"] or f"the execution made no step: {r.get('failure')}"}
        for r in rows
        if not r["files"]
    ]
    if not recorded:
        raise ValueError(f"no episode was recorded: {unrecorded}")
    root = Path(root)
    root.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=root, prefix=".collect-") as tmp:
        parts = []
        for i, row in enumerate(recorded):
            for rel, data in row["files"].items():
                path = Path(tmp, "parts", str(i), rel)
                path.parent.mkdir(parents=True, exist_ok=True)
                path.write_bytes(data)
            parts.append(MinariDataset(Path(tmp, "parts", str(i), PART_ID, "data")))
        out = Path(tmp, "out")
        (out / dataset_id).parent.mkdir(parents=True, exist_ok=True)
        with datasets_root(out):
            dataset = minari.combine_datasets(parts, dataset_id)
            # combine_datasets (0.5.4) drops each episode's seed and reward statistics: put them back
            stats = dataset.storage.apply(EpisodeMetadataCallback())
            dataset.storage.update_episode_metadata(
                [{**stat, "seed": row["seed"]} for stat, row in zip(stats, recorded, strict=True)]
            )
            dataset.storage.update_metadata(
                {
                    "combined_datasets": [],  # the parts were this command's private intermediates
                    "algorithm_name": ALGORITHM,
                    "description": f"RoboSubtask {about['task']}: the skill library executing the task's "
                    f"sub-task plan with {about['perception']} perception; failed episodes are kept "
                    "(failed_episode_ids).",
                    "failed_episode_ids": [i for i, r in enumerate(recorded) if not r["success"]],
                    "subtask_labels": list(SUBTASKS),
                    "unrecorded": unrecorded,
                    "robosubtask": about,
                }
            )
        with datasets_root(root):
            target = check_dataset_id(dataset_id, root)
            namespace = dataset_id.rsplit("/", 1)[0] if "/" in dataset_id else None
            if namespace is not None and namespace not in minari.namespace.list_local_namespaces():
                minari.namespace.create_namespace(namespace)
            target.parent.mkdir(parents=True, exist_ok=True)
            os.replace(out / dataset_id, target)
            return minari.load_dataset(dataset_id), unrecorded
