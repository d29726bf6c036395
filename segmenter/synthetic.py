"""Synthetic feature sequences in the MS-TCN layout, generated from a task grammar.

Each video walks one task's sub-task sequence with durations drawn from the ranges observed in the
authors' held-out demonstrations. Features live in a low-dimensional latent space per stream (RGB, flow):
a class embedding of class-dependent strength per stream, blurred across boundaries, plus temporally
smooth noise and a slow per-video drift; each latent is lifted to 1024 channels by a fixed random
projection with small i.i.d. noise. A frame-wise classifier therefore confuses classes, and temporal
context (and the grammar) is needed to segment well. This is development data only: figures on it say
nothing about rendered demonstrations.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from robosubtask_io import save_npy, write_text

#: Sub-task duration ranges in seconds (the authors' held-out samples, canonical names).
DEFAULT_DURATIONS_S: dict[str, tuple[float, float]] = {
    "reach": (2.5, 5.5),
    "pick": (1.0, 4.0),
    "move": (2.0, 4.0),
    "pour": (3.5, 4.5),
    "place": (1.3, 2.2),
    "give": (4.5, 5.5),
    "wipe": (3.5, 4.5),
    "retract": (2.4, 5.0),
}


@dataclass(frozen=True)
class SynthConfig:
    """Knobs of the generator; the defaults give a frame-wise linear accuracy well below 100 %."""

    fps: float = 30.0
    stream_dim: int = 1024
    latent_dim: int = 12
    noise: float = 1.1  # std of the smooth latent noise, relative to unit class embeddings
    smooth_s: float = 0.4  # correlation time of that noise
    drift: float = 0.6  # std of the per-video slow drift
    blur_s: float = 0.3  # half-width of the linear blend across a boundary
    iid_noise: float = 0.3  # per-channel white noise after the projection


def _smooth_noise(rng: np.random.Generator, dim: int, length: int, corr_frames: float) -> np.ndarray:
    """Unit-variance AR(1) noise of shape (dim, length) with correlation time ``corr_frames``."""
    a = float(np.exp(-1.0 / max(corr_frames, 1e-3)))
    out = np.empty((dim, length))
    out[:, 0] = rng.standard_normal(dim)
    scale = np.sqrt(1.0 - a * a)
    shocks = rng.standard_normal((dim, length))
    for t in range(1, length):
        out[:, t] = a * out[:, t - 1] + scale * shocks[:, t]
    return out


class SyntheticGenerator:
    """Video generator for a fixed label vocabulary; embeddings and projections come from ``seed``."""

    def __init__(self, labels: Sequence[str], config: SynthConfig | None = None, seed: int = 0) -> None:
        if not labels:
            raise ValueError("SyntheticGenerator needs at least one label")
        self.labels = list(labels)
        self.config = config or SynthConfig()
        rng = np.random.default_rng(seed)
        c, k, d = len(self.labels), self.config.latent_dim, self.config.stream_dim
        self.embed = rng.standard_normal((2, c, k)) / np.sqrt(k) * 2.0
        # Each class is strong in one stream and weak in the other, so fusing the streams pays off.
        strong = rng.integers(0, 2, size=c)
        self.gain = np.where(np.arange(2)[:, None] == strong[None, :], 1.0, 0.35)
        self.proj = rng.standard_normal((2, d, k)) / np.sqrt(k)

    def video(
        self,
        sequence: Sequence[str],
        durations_s: Mapping[str, tuple[float, float]],
        rng: np.random.Generator,
    ):
        """Features (2 * stream_dim, T) float32 and frame label names for one walk through ``sequence``."""
        cfg = self.config
        index = {name: i for i, name in enumerate(self.labels)}
        frames: list[int] = []
        for name in sequence:
            if name not in index:
                raise ValueError(f"sub-task {name!r} is not among the labels {self.labels}")
            if name not in durations_s:
                raise ValueError(f"no duration range for sub-task {name!r}")
            lo, hi = durations_s[name]
            n = max(1, round(rng.uniform(lo, hi) * cfg.fps))
            frames.extend([index[name]] * n)
        lab = np.asarray(frames)
        length = lab.size
        k = cfg.latent_dim
        streams = []
        blur = max(1, round(cfg.blur_s * cfg.fps))
        kernel = np.ones(2 * blur + 1) / (2 * blur + 1)
        for s in range(2):
            clean = (self.embed[s][lab] * self.gain[s][lab][:, None]).T  # (k, T)
            padded = np.pad(clean, ((0, 0), (blur, blur)), mode="edge")
            clean = np.stack([np.convolve(row, kernel, mode="valid") for row in padded])
            z = clean + cfg.noise * _smooth_noise(rng, k, length, cfg.smooth_s * cfg.fps)
            z += cfg.drift * _smooth_noise(rng, k, length, 4.0 * cfg.fps)
            x = self.proj[s] @ z + cfg.iid_noise * rng.standard_normal((cfg.stream_dim, length))
            streams.append(x)
        return np.concatenate(streams).astype(np.float32), [self.labels[i] for i in lab]


def write_synthetic_dataset(
    out: str | Path,
    labels: Sequence[str],
    task_sequences: Mapping[str, Sequence[str]],
    per_task: int,
    seed: int = 0,
    durations_s: Mapping[str, tuple[float, float]] | None = None,
    config: SynthConfig | None = None,
    two_stream: bool = False,
    fractions: tuple[float, float, float] = (0.6, 0.2, 0.2),
) -> dict[str, int]:
    """Write a dataset in the MS-TCN layout to ``out``; return the number of videos per split.

    Splits ``train``/``val``/``test`` (split 1) are stratified by task with the given ``fractions``.
    With ``two_stream`` the features go to ``features_rgb/`` and ``features_flow/`` instead of ``features/``.

    Raises:
        ValueError: if ``per_task`` < 3 or the fractions do not sum to 1.
    """
    if per_task < 3:
        raise ValueError(f"per_task must be at least 3 (one video per split), got {per_task}")
    if abs(sum(fractions) - 1.0) > 1e-6 or min(fractions) <= 0:
        raise ValueError(f"split fractions must be positive and sum to 1, got {fractions}")
    durations_s = dict(durations_s or DEFAULT_DURATIONS_S)
    out = Path(out)
    folders = ["features_rgb", "features_flow"] if two_stream else ["features"]
    for sub in [*folders, "groundTruth", "splits"]:
        (out / sub).mkdir(parents=True, exist_ok=True)
    gen = SyntheticGenerator(labels, config, seed)
    rng = np.random.default_rng(seed + 1)
    splits: dict[str, list[str]] = {"train": [], "val": [], "test": []}
    dim = gen.config.stream_dim
    for task, sequence in task_sequences.items():
        n_val = max(1, round(per_task * fractions[1]))
        n_test = max(1, round(per_task * fractions[2]))
        order = rng.permutation(per_task)
        for j in range(per_task):
            stem = f"{task}_{j:03d}"
            feats, names = gen.video(sequence, durations_s, rng)
            if two_stream:
                save_npy(out / "features_rgb" / f"{stem}.npy", feats[:dim])
                save_npy(out / "features_flow" / f"{stem}.npy", feats[dim:])
            else:
                save_npy(out / "features" / f"{stem}.npy", feats)
            write_text(out / "groundTruth" / f"{stem}.txt", "\n".join(names) + "\n")
            rank = int(np.flatnonzero(order == j)[0])
            split = "test" if rank < n_test else "val" if rank < n_test + n_val else "train"
            splits[split].append(f"{stem}.txt")
    write_text(out / "mapping.txt", "".join(f"{i} {name}\n" for i, name in enumerate(labels)))
    for split, names in splits.items():
        write_text(out / "splits" / f"{split}.split1.bundle", "\n".join(names) + "\n")
    return {k: len(v) for k, v in splits.items()}
