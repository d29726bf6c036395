"""Training: AdamW, linear warm-up then cosine decay, gradient clipping, mixed precision on CUDA, early
stopping on the validation loss, keeping the weights with the best validation F1@50.

F1@50 saturates early on an easy validation set (every segment found while the boundaries are still
loose), so ties are broken by the validation Edit score and then the frame accuracy: of the epochs with the
best F1@50, the one that also places the boundaries best is kept, not simply the first one.
"""

from __future__ import annotations

import copy
import math
import time
from dataclasses import asdict, dataclass, field

import numpy as np
import torch

from .batching import batches, collate, normalise
from .data import Video, class_weights, feature_stats
from .losses import LossConfig, segmentation_loss
from .metrics import SegmentationScores
from .models import ModelConfig, build_model
from .postprocess import median_filter_labels
from .typicality import input_bounds


@dataclass
class TrainConfig:
    """Optimisation settings; the defaults are the paper's recipe."""

    epochs: int = 50
    batch_size: int = 8
    lr: float = 5e-4
    weight_decay: float = 1e-4
    warmup_epochs: int = 5
    grad_clip: float = 5.0
    patience: int = 5
    sample_rate: int = 1
    median_window: int = 3
    #: training batches of similar lengths (:func:`~segmenter.batching.batches` ``by_length``): for datasets
    #: mixing single tasks and chains; off by default, so single-task recipes train as before
    length_batches: bool = False
    #: stop after the first epoch that ends past this many seconds of training (``None``: no limit); the best
    #: epoch so far is kept, as on early stopping, and the payload says the budget stopped it
    max_seconds: float | None = None
    seed: int = 0
    device: str = "cpu"
    amp: bool = True  # used only on CUDA
    progress: bool = True

    def to_dict(self) -> dict:
        """Plain-dict form for checkpoints."""
        return asdict(self)


@dataclass
class TrainResult:
    """Checkpoint payload of the best epoch, the per-epoch history and the wall time."""

    payload: dict
    history: list[dict] = field(default_factory=list)
    seconds: float = 0.0


def lr_factor(step: int, warmup_steps: int, total_steps: int) -> float:
    """Learning-rate multiplier: linear warm-up to 1, then cosine decay to 0 at ``total_steps``."""
    if warmup_steps > 0 and step < warmup_steps:
        return (step + 1) / warmup_steps
    span = max(1, total_steps - warmup_steps)
    progress = min(1.0, (step - warmup_steps) / span)
    return 0.5 * (1.0 + math.cos(math.pi * progress))


def selection_key(scores: dict[str, float]) -> tuple[float, float, float]:
    """Order of validation epochs for keeping a checkpoint: F1@50, then Edit, then Acc (higher is better)."""
    return (scores["F1@50"], scores["Edit"], scores["Acc"])


def _validate(model, videos, cfg, loss_cfg, weights, forbidden, device):
    """Validation loss (mean over batches) and F1@50/Edit/Acc of post-processed predictions."""
    model.eval()
    scores = SegmentationScores()
    losses = []
    with torch.no_grad():
        for group in batches(videos, cfg.batch_size):
            x, y, m = collate(group, device)
            out = model(x, m)
            losses.append(float(segmentation_loss(out, y, m, loss_cfg, weights, forbidden)))
            pred = out[-1].argmax(dim=1).cpu().numpy()
            for i, v in enumerate(group):
                t = v.labels.shape[0]
                p = (
                    median_filter_labels(pred[i, :t], cfg.median_window)
                    if cfg.median_window > 1
                    else pred[i, :t]
                )
                scores.add(p.tolist(), v.labels.tolist())
    return float(np.mean(losses)), scores.summary()


def train_segmenter(
    train_videos: list[Video],
    val_videos: list[Video],
    classes: list[str],
    model_config: ModelConfig,
    loss_config: LossConfig,
    transition_mask: np.ndarray,
    config: TrainConfig,
) -> TrainResult:
    """Train one model and return the checkpoint payload of its best-F1@50 validation epoch.

    Raises:
        ValueError: for an empty training or validation set, or a mask that does not fit ``classes``.
    """
    if not train_videos:
        raise ValueError("the training split is empty")
    if not val_videos:
        raise ValueError("the validation split is empty")
    if transition_mask.shape != (len(classes), len(classes)):
        raise ValueError(
            f"transition mask of shape {transition_mask.shape} does not fit {len(classes)} classes"
        )
    started = time.perf_counter()
    torch.manual_seed(config.seed)
    rng = np.random.default_rng(config.seed)
    device = torch.device(config.device)
    mean, std = feature_stats(train_videos)
    train_n = [normalise(v, mean, std, config.sample_rate) for v in train_videos]
    val_n = [normalise(v, mean, std, config.sample_rate) for v in val_videos]
    weights = torch.from_numpy(class_weights(train_n, len(classes))).to(device)
    forbidden = torch.from_numpy(transition_mask.astype(np.float32)).to(device)

    model = build_model(model_config).to(device)
    opt = torch.optim.AdamW(model.parameters(), lr=config.lr, weight_decay=config.weight_decay)
    steps_per_epoch = math.ceil(len(train_n) / config.batch_size)
    total = steps_per_epoch * config.epochs
    warm = steps_per_epoch * config.warmup_epochs
    sched = torch.optim.lr_scheduler.LambdaLR(opt, lambda s: lr_factor(s, warm, total))
    use_amp = config.amp and device.type == "cuda"
    scaler = torch.amp.GradScaler("cuda", enabled=use_amp)

    best_key, best_state, best_epoch, best_scores = (-1.0,), None, -1, {}
    best_loss, stale = math.inf, 0
    stopped_by_budget = False
    history: list[dict] = []
    bar = range(config.epochs)
    if config.progress:
        from tqdm import tqdm

        bar = tqdm(bar, desc=f"train {model_config.name}", unit="epoch")
    for epoch in bar:
        model.train()
        run_loss = 0.0
        for group in batches(train_n, config.batch_size, rng, config.length_batches):
            x, y, m = collate(group, device)
            with torch.autocast(device_type=device.type, dtype=torch.float16, enabled=use_amp):
                out = model(x, m)
            loss = segmentation_loss(out, y, m, loss_config, weights, forbidden)
            opt.zero_grad(set_to_none=True)
            scaler.scale(loss).backward()
            scaler.unscale_(opt)
            torch.nn.utils.clip_grad_norm_(model.parameters(), config.grad_clip)
            scaler.step(opt)
            scaler.update()
            sched.step()
            run_loss += float(loss.detach()) * len(group)
        val_loss, val_scores = _validate(model, val_n, config, loss_config, weights, forbidden, device)
        row = {"epoch": epoch + 1, "train_loss": run_loss / len(train_n), "val_loss": val_loss, **val_scores}
        history.append(row)
        if config.progress:
            bar.set_postfix(
                loss=f"{row['train_loss']:.3f}", val=f"{val_loss:.3f}", f1=f"{val_scores['F1@50']:.1f}"
            )
        key = selection_key(val_scores)
        if key > best_key:
            best_key, best_epoch, best_scores = key, epoch + 1, val_scores
            best_state = copy.deepcopy({k: v.detach().cpu() for k, v in model.state_dict().items()})
        if val_loss < best_loss - 1e-6:
            best_loss, stale = val_loss, 0
        else:
            stale += 1
            if stale >= config.patience:
                break
        if config.max_seconds is not None and time.perf_counter() - started > config.max_seconds:
            stopped_by_budget = epoch + 1 < config.epochs
            break
    payload = {
        "model_config": model_config.to_dict(),
        "state_dict": best_state,
        "classes": list(classes),
        "mean": torch.from_numpy(mean),
        "std": torch.from_numpy(std),
        "transition_mask": torch.from_numpy(transition_mask.astype(np.float32)),
        "sample_rate": config.sample_rate,
        "loss_config": loss_config.to_dict(),
        "train_config": config.to_dict(),
        "best_epoch": best_epoch,
        "val_scores": best_scores,
        "stopped_by_time_budget": stopped_by_budget,
        "input_bounds": input_bounds((v.features for v in train_videos), mean, std),
    }
    return TrainResult(payload, history, time.perf_counter() - started)
