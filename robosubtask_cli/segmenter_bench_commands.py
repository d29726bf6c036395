"""Segmenter measurement commands: benchmark-segmenter (models x seeds on held-out splits) and bench-decode
(the cost of grammar decoding). Their data, training and decoding options are the training commands' own
(:mod:`robosubtask_cli.segmenter_commands`)."""

from __future__ import annotations

import argparse

from robosubtask.task_grammar import (
    decoding_payload,
    grammar_mask,
    grammar_sequences,
    load_splits,
    with_grammar,
)
from robosubtask_cli.segmenter_commands import add_training_options, model_overrides, train_config
from robosubtask_io import write_json


def _benchmark_grammar(classes: list[str], train) -> tuple[dict[str, list[int]], list[int]]:
    """The task sequences and minimum durations a trained checkpoint stores, for benchmark decoding."""
    fields = decoding_payload(classes, train)
    return fields["task_sequences"], fields["min_durations"]


def cmd_benchmark(args: argparse.Namespace) -> int:
    from segmenter.benchmark import ABLATION_VARIANTS, MODEL_VARIANTS, format_table, run_benchmark
    from segmenter.data import load_split

    classes, train, val = load_splits(args.data, args.split, 0)
    test = load_split(args.data, "test", classes, args.split)
    variants = MODEL_VARIANTS if args.no_ablation else MODEL_VARIANTS + ABLATION_VARIANTS[:2]
    if args.models:
        wanted = set(args.models.split(","))
        unknown = wanted - {v.model for v in variants}
        if unknown:
            raise ValueError(
                f"unknown --models {sorted(unknown)}; choose from mstcn, mstcnpp, robosubtasknet"
            )
        variants = tuple(v for v in variants if v.model in wanted)
    if args.variants:
        labels = [label.strip() for label in args.variants.split(",")]
        known = {v.label: v for v in variants}
        unknown = [label for label in labels if label not in known]
        if unknown:
            raise ValueError(f"unknown --variants {unknown}; choose from {', '.join(known)}")
        variants = tuple(known[label] for label in labels)
    extra = {name: load_split(args.data, name, classes, args.split) for name in args.extra_splits}
    cfg = train_config(args)
    report = run_benchmark(
        train,
        val,
        test,
        classes,
        grammar_mask(classes),
        args.seeds,
        cfg,
        variants,
        model_overrides(args),
        extra=extra,
        grammar=_benchmark_grammar(classes, train) if args.decoding == "grammar" else None,
    )
    report.update({"data": str(args.data), "split": args.split, "videos": [len(train), len(val), len(test)]})
    report["extra_videos"] = {name: len(v) for name, v in extra.items()}
    print(
        f"\ntest split {args.split}: {len(test)} videos; train {len(train)}, val {len(val)}; "
        f"seeds {args.seeds}; decoding {report['decoding']}"
    )
    print(format_table(report))
    for name, vids in extra.items():
        print(f"\nsplit {name}: {len(vids)} videos")
        print(format_table(report, name))
    if args.plot:
        from segmenter.plot import plot_segmentation

        ex = report["example"]
        plot_segmentation(args.plot, ex["truth"], ex["predictions"], classes, f"test video {ex['video']}")
    if args.json:
        write_json(args.json, report)
    return 0


def cmd_bench_decode(args: argparse.Namespace) -> int:
    """Time grammar decoding of a FRAMES-long video (random frame probabilities; the cost does not depend on
    them) with the task sequences and minimum durations of a checkpoint, or the project's and a default."""
    import os
    import platform
    import time

    import numpy as np

    from segmenter.decode import DEFAULT_MIN_FRAMES, decode_grammar

    rate = args.sample_rate
    if args.frames < 1 or args.repeats < 1 or (rate is not None and rate < 1):
        raise ValueError("--frames, --repeats and --sample-rate must be >= 1")
    if args.checkpoint:
        from segmenter.inference import Segmenter

        seg = with_grammar(Segmenter.from_checkpoint(args.checkpoint))
        classes, tasks, frames_min = seg.classes, seg.task_sequences, seg.min_durations
        rate = rate or seg.sample_rate
    else:
        from robosubtask_env.subtasks import SUBTASKS

        classes = list(SUBTASKS)
        tasks, frames_min = grammar_sequences(classes), np.full(len(classes), DEFAULT_MIN_FRAMES)
    rate = rate or 2
    steps = -(-args.frames // rate)
    durations = np.maximum(1, np.asarray(frames_min) // rate)
    rng = np.random.default_rng(0)
    seconds = []
    for _ in range(args.repeats):
        lp = np.log(rng.dirichlet(np.ones(len(classes)), size=steps))
        start = time.perf_counter()
        decode_grammar(lp, tasks, durations)
        seconds.append(time.perf_counter() - start)
    states = int(sum(durations[seq].sum() for seq in tasks.values()))
    row = {
        "frames": args.frames,
        "steps": steps,
        "tasks": len(tasks),
        "states": states,
        "median_ms": round(1000 * float(np.median(seconds)), 3),
        "max_ms": round(1000 * max(seconds), 3),
    }
    print("| frames | steps | tasks | states | median ms | max ms |\n|---|---|---|---|---|---|")
    print("| " + " | ".join(str(row[k]) for k in row) + " |")
    if args.json:
        machine = {"machine": platform.processor() or platform.machine(), "cpus": os.cpu_count()}
        write_json(args.json, {**row, **machine, "checkpoint": args.checkpoint, "repeats": args.repeats})
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "bench-decode",
        help="time grammar decoding of one video",
        description="Time segmenter.decode.decode_grammar on FRAMES frames (random probabilities at the sample "
        "rate) with a checkpoint's task sequences and minimum durations, or the project's grammar and the "
        "default minimum duration; prints a table, --json writes it.",
    )
    p.add_argument("--checkpoint", default=None, help="take the tasks, durations and sample rate from here")
    p.add_argument("--frames", type=int, default=750)
    p.add_argument("--sample-rate", type=int, default=None, help="default: the checkpoint's, else 2")
    p.add_argument("--repeats", type=int, default=50)
    p.add_argument("--json", default=None)
    p.set_defaults(func=cmd_bench_decode)

    p = subparsers.add_parser(
        "benchmark-segmenter", help="compare MS-TCN, MS-TCN++, RoboSubtaskNet over seeds"
    )
    add_training_options(p, epochs=50)
    p.add_argument("--seeds", type=int, default=3)
    p.add_argument("--json", default=None)
    p.add_argument("--no-ablation", action="store_true", help="skip the loss ablation rows")
    p.add_argument(
        "--extra-splits",
        nargs="+",
        default=[],
        help="further held-out splits every model is scored on too (e.g. test_shift from `shift-split`)",
    )
    p.add_argument("--models", default=None, help="comma-separated subset, e.g. robosubtasknet")
    p.add_argument(
        "--variants",
        default=None,
        help="comma-separated rows by label, in this order, e.g. 'RoboSubtaskNet CE,RoboSubtaskNet,MS-TCN'",
    )
    p.add_argument(
        "--decoding",
        choices=("grammar", "median"),
        default="grammar",
        help="grammar: Viterbi over the task sequences (what segment/run use); median: median filter + collapse",
    )
    p.add_argument("--plot", default=None, help="PNG: first test video, ground truth above each model")
    p.set_defaults(func=cmd_benchmark)
