"""Training the frame encoder on frames sampled from a dataset's training split, supervised by frame labels.

``sample_frames`` reads ``per_video`` frames of every video of a split at evenly spaced positions (a seeded
offset per video) with their labels. ``train_encoder`` fits :class:`FrameEncoder` + a linear head with the
class-weighted cross-entropy on augmented copies (``segmenter.extract.augment``: other views, light,
colours, clutter), AdamW with a one-epoch warm-up then cosine decay, and keeps the last epoch. Validation
splits are only scored (frame accuracy without augmentation, through the inference path), never used to
choose weights. Seeded: same seed and thread count, same weights.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import cv2
import numpy as np
import torch
import torch.nn.functional as F

from segmenter.data import read_bundle, read_ground_truth, read_mapping, split_path
from segmenter.extract.augment import augment
from segmenter.extract.encoder import FrameEncoder, normalise, resize_frames
from segmenter.extract.video import read_video

#: Stored training frames are downscaled to this (the augmentation resamples them to the input size).
STORE_WIDTH = 80
STORE_HEIGHT = 60


@dataclass(frozen=True)
class EncoderConfig:
    """Settings of one encoder training run."""

    per_video: int = 40
    epochs: int = 20
    batch_size: int = 128
    lr: float = 2e-3
    weight_decay: float = 1e-4
    seed: int = 0
    #: Coloured clutter patches per training image, at most (0: none).
    clutter: int = 0


def sample_frames(
    data: str | Path, split: str, per_video: int, seed: int, store: bool = True
) -> tuple[np.ndarray, np.ndarray]:
    """``per_video`` frames of every video of ``data``'s ``split`` and their label indices.

    With ``store`` the frames are (N, 3, STORE_HEIGHT, STORE_WIDTH) uint8 (for augmentation); without, they
    are the encoder's inputs as :func:`resize_frames` makes them at inference.

    Raises:
        FileNotFoundError / ValueError: for a missing split, video or ground truth, or a label count that
            differs from the frame count.
    """
    if per_video < 1:
        raise ValueError(f"per_video must be >= 1, got {per_video}")
    data = Path(data)
    classes = read_mapping(data / "mapping.txt")
    index = {name: i for i, name in enumerate(classes)}
    rng = np.random.default_rng(seed)
    frames_out, labels_out = [], []
    for name in read_bundle(split_path(data, split)):
        stem = Path(name).stem
        frames = read_video(data / "videos" / f"{stem}.mp4")
        labels = read_ground_truth(data / "groundTruth" / f"{stem}.txt")
        if len(labels) != len(frames):
            raise ValueError(f"{stem}: {len(frames)} frames but {len(labels)} labels")
        k = min(per_video, len(frames))
        pos = np.floor((np.arange(k) + rng.random()) * len(frames) / k).astype(int)
        picked = frames[pos]
        if store:
            size = (STORE_WIDTH, STORE_HEIGHT)
            small = np.stack([cv2.resize(f, size, interpolation=cv2.INTER_AREA) for f in picked])
            frames_out.append(small.transpose(0, 3, 1, 2))
        else:
            frames_out.append(resize_frames(picked))
        try:
            labels_out.append(np.array([index[labels[p]] for p in pos], dtype=np.int64))
        except KeyError as exc:
            raise ValueError(f"{stem}: label {exc.args[0]!r} is not in {data / 'mapping.txt'}") from exc
    return np.ascontiguousarray(np.concatenate(frames_out)), np.concatenate(labels_out)


def frame_accuracy(model: FrameEncoder, inputs: np.ndarray, labels: np.ndarray, batch: int = 512) -> float:
    """Percent of frames (encoder inputs, no augmentation) whose head argmax is the label."""
    model.eval()
    right = 0
    with torch.inference_mode():
        for i in range(0, len(inputs), batch):
            logits = model(normalise(torch.from_numpy(inputs[i : i + batch])))
            right += int((logits.argmax(1).numpy() == labels[i : i + batch]).sum())
    return 100.0 * right / len(labels)


def train_encoder(
    frames: np.ndarray,
    labels: np.ndarray,
    num_classes: int,
    config: EncoderConfig,
    monitor: dict[str, tuple[np.ndarray, np.ndarray]] | None = None,
    log=print,
) -> tuple[FrameEncoder, dict]:
    """Fit the encoder on stored frames; returns it (eval mode) and an info dict (config, history, seconds).

    Raises:
        ValueError: for empty data or labels outside ``0..num_classes-1``.
    """
    if len(frames) == 0 or len(frames) != len(labels):
        raise ValueError(
            f"need as many labels as frames (> 0), got {len(frames)} frames, {len(labels)} labels"
        )
    if labels.min() < 0 or labels.max() >= num_classes:
        raise ValueError(f"labels must lie in 0..{num_classes - 1}")
    torch.manual_seed(config.seed)
    gen = torch.Generator().manual_seed(config.seed)
    model = FrameEncoder(num_classes=num_classes)
    counts = np.bincount(labels, minlength=num_classes).astype(np.float64)
    weights = torch.tensor(len(labels) / (num_classes * np.maximum(counts, 1)), dtype=torch.float32)
    opt = torch.optim.AdamW(model.parameters(), lr=config.lr, weight_decay=config.weight_decay)
    steps_per_epoch = math.ceil(len(frames) / config.batch_size)
    total = steps_per_epoch * config.epochs

    def lr_at(step: int) -> float:
        if step < steps_per_epoch:
            return config.lr * (step + 1) / steps_per_epoch
        return (
            config.lr
            * 0.5
            * (1 + math.cos(math.pi * (step - steps_per_epoch) / max(1, total - steps_per_epoch)))
        )

    data = torch.from_numpy(frames)
    target = torch.from_numpy(labels)
    history = []
    start = time.perf_counter()
    step = 0
    for epoch in range(1, config.epochs + 1):
        model.train()
        order = torch.randperm(len(frames), generator=gen)
        loss_sum, right = 0.0, 0
        for i in range(0, len(frames), config.batch_size):
            idx = order[i : i + config.batch_size]
            for group in opt.param_groups:
                group["lr"] = lr_at(step)
            logits = model(augment(data[idx], gen, config.clutter))
            loss = F.cross_entropy(logits, target[idx], weight=weights)
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            step += 1
            loss_sum += float(loss.detach()) * len(idx)
            right += int((logits.argmax(1) == target[idx]).sum())
        row = {
            "epoch": epoch,
            "loss": round(loss_sum / len(frames), 4),
            "train_aug_acc": round(100.0 * right / len(frames), 2),
        }
        for name, (inputs, truth) in (monitor or {}).items():
            row[f"{name}_acc"] = round(frame_accuracy(model, inputs, truth), 2)
        row["seconds"] = round(time.perf_counter() - start, 1)
        history.append(row)
        log(" ".join(f"{k} {v}" for k, v in row.items()))
    info = {"config": asdict(config), "frames": len(frames), "history": history}
    return model.eval(), info
