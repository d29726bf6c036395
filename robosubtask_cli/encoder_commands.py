"""``robosubtask train-encoder``: train the CNN frame encoder of the ``cnn`` extractor on a dataset's frames."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

__all__ = ["register"]


def register(subparsers: Any) -> None:
    """Add ``train-encoder`` to the ``robosubtask`` parser."""
    p = subparsers.add_parser(
        "train-encoder",
        help="train the CNN frame encoder (the cnn extractor) on frames of a dataset's training split",
        description=(
            "Sample --per-video frames of every video of DATA's --split (evenly spaced, seeded), train the "
            "frame encoder with its label head on augmented copies (view, light, colour, blur, occluder), "
            "keep the last epoch and write OUT (load it with `features --extractor cnn --encoder OUT`; "
            "segmenter/weights/encoder.pt is the shipped one). --monitor splits are only scored."
        ),
    )
    p.add_argument("--data", required=True, type=Path, help="dataset folder (videos/, groundTruth/, splits/)")
    p.add_argument("--out", required=True, type=Path, help="encoder weights file to write")
    p.add_argument("--split", default="train", help="split whose frames train the encoder")
    p.add_argument(
        "--monitor", nargs="*", default=["val"], help="DATA splits (or DIR:SPLIT) scored each epoch"
    )
    p.add_argument("--per-video", type=int, default=40, help="frames sampled per video")
    p.add_argument("--epochs", type=int, default=12)
    p.add_argument("--batch-size", type=int, default=128)
    p.add_argument("--lr", type=float, default=2e-3)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(
        "--clutter", type=int, default=4, help="coloured clutter patches per image, at most (shipped: 4)"
    )
    p.add_argument(
        "--threads", type=int, default=1, help="torch CPU threads (2 stall on a loaded 2-core machine)"
    )
    p.add_argument("--quiet", action="store_true", help="no per-epoch lines")
    p.set_defaults(func=run_train_encoder)


def run_train_encoder(args: argparse.Namespace) -> int:
    """Sample, train, save; prints one JSON line with the last epoch's scores."""
    import torch

    from robosubtask_io import check_parent_folder
    from segmenter.data import read_mapping
    from segmenter.extract.encoder import save_encoder
    from segmenter.extract.encoder_train import EncoderConfig, sample_frames, train_encoder

    check_parent_folder(args.out, "--out")
    config = EncoderConfig(
        per_video=args.per_video,
        epochs=args.epochs,
        batch_size=args.batch_size,
        lr=args.lr,
        seed=args.seed,
        clutter=args.clutter,
    )
    if config.epochs < 1 or config.batch_size < 1 or config.lr <= 0 or config.clutter < 0:
        raise ValueError("--epochs and --batch-size must be >= 1, --lr > 0 and --clutter >= 0")
    torch.set_num_threads(args.threads)
    classes = read_mapping(args.data / "mapping.txt")
    frames, labels = sample_frames(args.data, args.split, config.per_video, config.seed)
    monitor = {}
    for spec in args.monitor:
        data, _, split = spec.rpartition(":")
        root = Path(data) if data else args.data
        if read_mapping(root / "mapping.txt") != classes:
            raise ValueError(f"{root}/mapping.txt differs from {args.data}/mapping.txt")
        monitor[split] = sample_frames(root, split, config.per_video, config.seed + 1, store=False)
    model, info = train_encoder(
        frames, labels, len(classes), config, monitor=monitor, log=(lambda _: None) if args.quiet else print
    )
    info.update(classes=classes, data=str(args.data), split=args.split, threads=args.threads)
    save_encoder(args.out, model, info)
    print(json.dumps({"out": str(args.out), **info["history"][-1]}))
    return 0
