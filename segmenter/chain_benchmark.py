"""Measurements of chain grammar decoding (:mod:`segmenter.chain_decode`): its CPU cost, how well it reads
synthetic chains at rising noise, how its margin separates right from wrong readings, and what a checkpoint
reads from real chain videos. Rows are plain dicts, for a table and JSON."""

from __future__ import annotations

import json
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .chain_decode import LOW_CHAIN_MARGIN_PER_FRAME, MAX_CHAIN_TASKS, decode_chain
from .synthetic_probs import chain_truth, noisy_log_probs

if TYPE_CHECKING:
    from .inference import Segmenter

#: Synthetic steps last from this many times their minimum duration (the minimum durations are 0.75 x a
#: low percentile of the training segments, segmenter.decode) up to :data:`STEP_SPAN` times more.
STEP_FROM, STEP_SPAN = 1.0 / 0.75, 2.0
#: Frame rate of a chain video whose chain file does not say (the generator's).
DEFAULT_FPS = 30.0


def time_decoding(
    tasks: Mapping[str, Sequence[int]],
    durations: np.ndarray,
    frames: int,
    max_tasks: int,
    repeats: int,
    seed: int = 0,
) -> dict:
    """Median and largest CPU seconds of :func:`decode_chain` on ``frames`` random frame probabilities."""
    rng = np.random.default_rng(seed)
    n_classes = durations.size
    seconds = []
    for _ in range(repeats):
        lp = np.log(rng.dirichlet(np.ones(n_classes), size=frames))
        start = time.process_time()
        decode_chain(lp, tasks, durations, max_tasks=max_tasks)
        seconds.append(time.process_time() - start)
    states = max_tasks * int(sum(durations[np.asarray(s)].sum() for s in tasks.values()))
    return {
        "frames": frames,
        "max_tasks": max_tasks,
        "states": states,
        "median_cpu_s": round(float(np.median(seconds)), 4),
        "max_cpu_s": round(max(seconds), 4),
    }


def synthetic_readings(
    tasks: Mapping[str, Sequence[int]],
    durations: np.ndarray,
    noise: float,
    bursts_per_task: int,
    chains: int,
    seed: int = 0,
    burst_frames: int = 30,
) -> list[dict]:
    """Decode ``chains`` random chains of 1-4 tasks from noisy synthetic probabilities, with
    ``bursts_per_task`` wrong-label bursts of ``burst_frames`` frames per task; one dict per reading."""
    names = list(tasks)
    lo = np.ceil(STEP_FROM * durations).astype(np.int64)
    out = []
    for k in range(chains):
        rng = np.random.default_rng([seed, k])
        chain = [
            names[i] for i in rng.integers(0, len(names), size=int(rng.integers(1, MAX_CHAIN_TASKS + 1)))
        ]
        truth, _ = chain_truth(tasks, chain, rng, (lo, np.ceil(STEP_SPAN * lo).astype(np.int64)))
        lp = noisy_log_probs(truth, durations.size, noise, rng, bursts_per_task * len(chain), burst_frames)
        found = decode_chain(lp, tasks, durations)
        out.append(
            {
                "truth": chain,
                "tasks": list(found.tasks),
                "right": list(found.tasks) == chain,
                "frame_accuracy": float(np.mean(found.labels == truth)),
                "margin_per_frame": found.margin_per_frame,
            }
        )
    return out


def summarise(readings: Sequence[dict], threshold: float = LOW_CHAIN_MARGIN_PER_FRAME) -> dict:
    """Chain and frame accuracy, and how often the low-confidence flag is up on right and wrong readings."""
    right = [r for r in readings if r["right"]]
    wrong = [r for r in readings if not r["right"]]

    def flagged(rows: Sequence[dict]) -> float | None:
        return round(float(np.mean([r["margin_per_frame"] < threshold for r in rows])), 3) if rows else None

    def median_margin(rows: Sequence[dict]) -> float | None:
        return round(float(np.median([r["margin_per_frame"] for r in rows])), 4) if rows else None

    return {
        "readings": len(readings),
        "chain_accuracy": round(len(right) / max(1, len(readings)), 3),
        "frame_accuracy": round(float(np.mean([r["frame_accuracy"] for r in readings])), 4),
        "median_margin_right": median_margin(right),
        "median_margin_wrong": median_margin(wrong),
        "flagged_right": flagged(right),
        "flagged_wrong": flagged(wrong),
    }


def threshold_sweep(readings: Sequence[dict], thresholds: Sequence[float]) -> list[dict]:
    """For each threshold: the share of right and of wrong readings it flags as low-confidence."""
    return [
        {"threshold": t, **{k: v for k, v in summarise(readings, t).items() if "flagged" in k}}
        for t in thresholds
    ]


def real_readings(
    segmenter: Segmenter, data: Path, chains_dir: Path, max_tasks: int = MAX_CHAIN_TASKS
) -> list[dict]:
    """Read every chain video of a dataset (``features/<id>.npy``, ``groundTruth/<id>.txt`` and its chain
    file ``<chains_dir>/<id>.json``) with :meth:`Segmenter.segment_chain`; one dict per video, with the
    CPU seconds of the reading (forward pass, decoding, input check; all threads).

    Raises:
        FileNotFoundError: if no video of ``data`` has a chain file.
    """
    out = []
    for chain_file in sorted(chains_dir.glob("*.json")):
        feature = data / "features" / f"{chain_file.stem}.npy"
        if not feature.exists():
            continue
        info = json.loads(chain_file.read_text())
        truth, fps = [t["task"] for t in info["tasks"]], float(info.get("fps", DEFAULT_FPS))
        labels = (data / "groundTruth" / f"{chain_file.stem}.txt").read_text().split()
        features = np.load(feature)
        start = time.process_time()
        res = segmenter.segment_chain(features, name=chain_file.stem, max_tasks=max_tasks)
        cpu_s = time.process_time() - start
        n = min(len(labels), len(res.frame_labels))
        out.append(
            {
                "video": chain_file.stem,
                "truth": truth,
                "tasks": list(res.tasks),
                "right": list(res.tasks) == truth,
                "runner_up": None if res.runner_up is None else list(res.runner_up),
                "frame_accuracy": float(np.mean([a == b for a, b in zip(labels[:n], res.frame_labels[:n])])),
                "margin_per_frame": res.margin_per_frame,
                "low_confidence": res.low_confidence,
                "agreement": res.agreement,
                "seconds": round(features.shape[1] / fps, 1),
                "cpu_s": round(cpu_s, 3),
            }
        )
    if not out:
        raise FileNotFoundError(f"no video of {data} has features and a chain file in {chains_dir}")
    return out
