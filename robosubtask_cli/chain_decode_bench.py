"""bench-chain-decode: the CPU cost of chain grammar decoding, its accuracy on synthetic chains at rising
noise, how its margin separates right from wrong readings, and (with --data) a checkpoint's readings of real
chain videos (:mod:`segmenter.chain_benchmark`)."""

from __future__ import annotations

import argparse
from pathlib import Path

from robosubtask.task_grammar import with_grammar
from robosubtask_io import write_json

#: Low-confidence thresholds (margin per decoded frame) the sweep tries.
SWEEP = (0.01, 0.02, 0.03, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5)


def _table(rows: list[dict], keys: list[str]) -> str:
    lines = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    lines += ["| " + " | ".join(str(r[k]) for k in keys) + " |" for r in rows]
    return "\n".join(lines)


def cmd_bench_chain_decode(args: argparse.Namespace) -> int:
    import os
    import platform

    import numpy as np

    from segmenter.chain_benchmark import (
        real_readings,
        summarise,
        synthetic_readings,
        threshold_sweep,
        time_decoding,
    )
    from segmenter.chain_decode import LOW_CHAIN_MARGIN_PER_FRAME
    from segmenter.inference import Segmenter

    if min([*args.frames, args.repeats, args.chains, args.burst_frames, args.threads]) < 1 or args.bursts < 0:
        raise ValueError(
            "--frames, --repeats, --chains, --burst-frames and --threads must be >= 1, --bursts >= 0"
        )
    import torch

    torch.set_num_threads(args.threads)
    seg = with_grammar(Segmenter.from_checkpoint(args.checkpoint))
    tasks, durations = seg.task_sequences, np.maximum(1, seg.min_durations // seg.sample_rate)
    timing = [
        time_decoding(tasks, durations, frames, k, args.repeats)
        for frames in args.frames
        for k in range(1, 5)
    ]
    report: dict = {"checkpoint": seg.source, "timing": timing, "threads": args.threads}
    report |= {"machine": platform.processor() or platform.machine(), "cpus": os.cpu_count()}
    if timing:
        print(f"CPU seconds of decode_chain ({seg.source}'s grammar, minimum durations / {seg.sample_rate})")
        print(_table(timing, list(timing[0])))
    readings, accuracy = [], []
    for noise in args.noise:
        rows = synthetic_readings(
            tasks, durations, noise, args.bursts, args.chains, args.seed, args.burst_frames
        )
        readings += rows
        accuracy.append({"noise": noise, **summarise(rows)})
    if readings:
        print(
            f"\nSynthetic chains of 1-4 tasks, {args.bursts} burst(s) of {args.burst_frames} frames per task "
            f"(low confidence below {LOW_CHAIN_MARGIN_PER_FRAME} per frame)"
        )
        print(_table(accuracy, list(accuracy[0])))
        sweep = threshold_sweep(readings, SWEEP)
        print("\nLow-confidence threshold sweep over all synthetic readings")
        print(_table(sweep, list(sweep[0])))
        report |= {"synthetic": accuracy, "sweep": sweep}
    if args.data:
        data = Path(args.data)
        real = real_readings(seg, data, Path(args.chains_dir) if args.chains_dir else data.parent / "chains")
        shown = [
            {
                **r,
                "truth": " ".join(r["truth"]),
                "tasks": " ".join(r["tasks"]),
                "runner_up": " ".join(r["runner_up"] or []),
                **{k: round(r[k], 4) for k in ("frame_accuracy", "margin_per_frame", "agreement")},
            }
            for r in real
        ]
        print(f"\nReal chain videos of {data}")
        print(_table(shown, list(shown[0])))
        print(f"\n{summarise(real)}")
        real_sweep = threshold_sweep(real, SWEEP)
        print("\nLow-confidence threshold sweep over the real readings")
        print(_table(real_sweep, list(real_sweep[0])))
        report |= {"real": real, "real_summary": summarise(real), "real_sweep": real_sweep}
    if args.json:
        write_json(args.json, report)
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "bench-chain-decode",
        help="time and score chain grammar decoding",
        description="CPU seconds of segmenter.chain_decode.decode_chain on FRAMES random frame probabilities "
        "(a checkpoint's task sequences and minimum durations, chains of up to 1-4 tasks), its chain and frame "
        "accuracy on synthetic chains at each --noise, the low-confidence threshold sweep, and with --data the "
        "checkpoint's readings of real chain videos; prints tables, --json writes them.",
    )
    p.add_argument("--checkpoint", default=None, help="default: the shipped checkpoint")
    p.add_argument(
        "--frames", type=int, nargs="*", default=[900, 1800], help="at the model's rate (none: no timing)"
    )
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument(
        "--noise",
        type=float,
        nargs="*",
        default=[1.0, 2.0, 3.0, 4.0, 5.0, 6.0],
        help="none: no synthetic rows",
    )
    p.add_argument("--bursts", type=int, default=1, help="wrong-label bursts per task (default: 1)")
    p.add_argument("--burst-frames", type=int, default=30, help="frames per burst (default: 30)")
    p.add_argument("--chains", type=int, default=40, help="synthetic chains per noise level")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(
        "--data", default=None, help="dataset folder with features/ and groundTruth/ of chain videos"
    )
    p.add_argument("--chains-dir", default=None, help="the videos' chain files (default: DATA/../chains)")
    p.add_argument(
        "--threads", type=int, default=1, help="torch CPU threads for the real videos (default: 1)"
    )
    p.add_argument("--json", default=None)
    p.set_defaults(func=cmd_bench_chain_decode)
