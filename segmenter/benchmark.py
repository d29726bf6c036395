"""Benchmark: train MS-TCN, MS-TCN++ and RoboSubtaskNet (and the loss ablation) on one split over several
seeds; report mean and standard deviation of the test metrics, parameter counts, training time and the CPU
inference time of one 750-step sequence."""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np
import torch

from .data import Video
from .inference import Segmenter
from .losses import LOSS_PRESETS, LossConfig
from .metrics import SegmentationScores
from .models import ModelConfig, build_model, count_parameters
from .train import TrainConfig, train_segmenter

METRIC_KEYS: tuple[str, ...] = ("F1@10", "F1@25", "F1@50", "Edit", "Acc")


@dataclass(frozen=True)
class Variant:
    """One benchmark row: a model and the loss it is trained with."""

    label: str
    model: str
    loss: str


#: The model comparison (each model with its own published loss) and the RoboSubtaskNet loss ablation.
MODEL_VARIANTS: tuple[Variant, ...] = (
    Variant("MS-TCN", "mstcn", "mstcn"),
    Variant("MS-TCN++", "mstcnpp", "mstcn"),
    Variant("RoboSubtaskNet", "robosubtasknet", "full"),
)
ABLATION_VARIANTS: tuple[Variant, ...] = (
    Variant("RoboSubtaskNet CE", "robosubtasknet", "ce"),
    Variant("RoboSubtaskNet CE+T-MSE", "robosubtasknet", "ce+tmse"),
    Variant("RoboSubtaskNet CE+T-MSE+trans", "robosubtasknet", "full"),
)


def inference_seconds(model_config: ModelConfig, steps: int = 750, repeats: int = 5) -> float:
    """Median CPU wall time of one forward pass over a ``steps``-long sequence (eval mode, no grad)."""
    model = build_model(model_config).eval()
    x = torch.randn(1, model_config.input_dim, steps)
    mask = torch.ones(1, 1, steps)
    times = []
    with torch.no_grad():
        model(x, mask)  # warm-up
        for _ in range(repeats):
            t0 = time.perf_counter()
            model(x, mask)
            times.append(time.perf_counter() - t0)
    return float(np.median(times))


def score(
    segmenter: Segmenter, videos: list[Video], median_window: int, decoding: str | None = None
) -> dict[str, float]:
    """Overall test metrics of ``segmenter`` on ``videos`` (``decoding``: ``None`` = its default)."""
    scores = SegmentationScores()
    for v, pred in zip(videos, segmenter.predict_videos(videos, median_window, decoding), strict=True):
        scores.add(pred.tolist(), v.labels.tolist())
    return scores.summary()


def run_benchmark(
    train: list[Video],
    val: list[Video],
    test: list[Video],
    classes: list[str],
    transition_mask: np.ndarray,
    seeds: int,
    train_config: TrainConfig,
    variants: tuple[Variant, ...] = MODEL_VARIANTS + ABLATION_VARIANTS[:2],
    model_overrides: dict | None = None,
    log: Callable[[str], None] = print,
    extra: dict[str, list[Video]] | None = None,
    grammar: tuple[dict[str, list[int]], list[int]] | None = None,
) -> dict:
    """Train every variant with seeds 0..seeds-1 and return per-run and aggregated results.

    ``extra`` names further held-out splits (e.g. a distribution-shifted copy of the test split) that every
    trained model is also scored on; their aggregates are under ``results[label]["extra"][name]``.

    ``example`` in the report holds the first test video's ground truth and each variant's seed-0
    prediction (label names), for a segmentation plot.

    ``grammar`` (task -> class-index sequence, per-class minimum durations in frames) makes every model
    decode under the task grammars, as ``segment`` and ``run`` do; ``None`` scores median filter + collapse.

    The full-loss RoboSubtaskNet row of the ablation is the model comparison's RoboSubtaskNet row, so it is
    not trained twice.
    """
    if seeds < 1:
        raise ValueError(f"seeds must be >= 1, got {seeds}")
    dim = train[0].features.shape[0]
    decoding = "median" if grammar is None else "grammar"
    results: dict[str, dict] = {}
    example = {"video": test[0].name, "truth": [classes[i] for i in test[0].labels], "predictions": {}}
    for var in variants:
        mc = ModelConfig.defaults(var.model, dim, len(classes), **(model_overrides or {}))
        loss: LossConfig = LOSS_PRESETS[var.loss]
        runs = []
        for seed in range(seeds):
            cfg = replace(train_config, seed=seed)
            res = train_segmenter(train, val, classes, mc, loss, transition_mask, cfg)
            seg = Segmenter(res.payload, device=cfg.device)
            if grammar is not None:
                seg.set_task_sequences(*grammar)
            metrics = score(seg, test, cfg.median_window, decoding)
            extra_metrics = {
                name: score(seg, vids, cfg.median_window, decoding) for name, vids in (extra or {}).items()
            }
            if seed == 0:
                pred = seg.predict_indices(test[0].features, cfg.median_window, test[0].name, decoding)
                example["predictions"][var.label] = [classes[i] for i in pred]
            runs.append(
                {
                    "seed": seed,
                    "train_s": res.seconds,
                    "epochs": len(res.history),
                    "best_epoch": res.payload["best_epoch"],
                    **metrics,
                    "extra": extra_metrics,
                }
            )
            log(
                f"{var.label:32s} seed {seed}: "
                + " ".join(f"{k} {metrics[k]:.2f}" for k in METRIC_KEYS)
                + f"  ({res.seconds:.0f} s, {len(res.history)} epochs)"
                + "".join(
                    f"; {name}: " + " ".join(f"{k} {m[k]:.2f}" for k in METRIC_KEYS)
                    for name, m in extra_metrics.items()
                )
            )
        agg = _mean_std(runs)
        results[var.label] = {
            "model": var.model,
            "loss": var.loss,
            "params": count_parameters(build_model(mc)),
            "train_s": float(np.mean([r["train_s"] for r in runs])),
            "infer_750_s": inference_seconds(mc),
            "mean_std": agg,
            "extra": {name: _mean_std([r["extra"][name] for r in runs]) for name in extra or {}},
            "runs": runs,
        }
    return {
        "seeds": seeds,
        "train_config": train_config.to_dict(),
        "decoding": decoding,
        "results": results,
        "example": example,
    }


def _mean_std(runs: list[dict]) -> dict[str, list[float]]:
    """[mean, std] over runs of every metric."""
    return {
        k: [float(np.mean([r[k] for r in runs])), float(np.std([r[k] for r in runs]))] for k in METRIC_KEYS
    }


def format_table(report: dict, split: str | None = None) -> str:
    """Markdown table of a :func:`run_benchmark` report (mean ± std over seeds): the test split, or the extra
    split ``split``."""
    head = "| variant | " + " | ".join(METRIC_KEYS) + " | params | train s | infer 750 (ms) |"
    lines = [head, "|" + "---|" * (len(METRIC_KEYS) + 4)]
    for label, r in report["results"].items():
        agg = r["mean_std"] if split is None else r["extra"][split]
        cells = [f"{agg[k][0]:.2f} ± {agg[k][1]:.2f}" for k in METRIC_KEYS]
        lines.append(
            f"| {label} | "
            + " | ".join(cells)
            + f" | {r['params']:,} | {r['train_s']:.0f} | {1000 * r['infer_750_s']:.1f} |"
        )
    return "\n".join(lines)
