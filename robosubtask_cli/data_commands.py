"""Dataset commands: ``robosubtask generate`` (simulated demonstration videos), ``robosubtask features`` and
``robosubtask merge-data`` (one training folder from several feature datasets)."""

from __future__ import annotations

import argparse
import json
from functools import partial
from pathlib import Path
from typing import Any

from robosubtask_cli.parallel import BACKENDS, check_backend, run_jobs

#: ``--backend`` help, shared by both commands.
BACKEND_HELP = (
    "local: this machine's process pool; ray: the Ray cluster at RAY_ADDRESS, else a local Ray with --workers "
    "CPUs (the output folder must then be the same path on every node)"
)


class StorePair(argparse.Action):
    """Store an ``nargs=2`` option as a tuple (a ``(low, high)`` range), the type the settings dataclasses take."""

    def __call__(self, parser: Any, namespace: argparse.Namespace, values: Any, option: Any = None) -> None:
        setattr(namespace, self.dest, tuple(values))


def add_speed_copy_argument(parser: Any, lead: str = "") -> None:
    """``--speed-copy LO HI`` (generate, make-checkpoint): the range of each training video's ``_speed`` copy."""
    parser.add_argument(
        "--speed-copy",
        type=float,
        nargs=2,
        default=None,
        action=StorePair,
        metavar=("LO", "HI"),
        help=lead + "a copy of each training video played LO-HI times as fast (log-uniform; labels follow)",
    )


def chain_lengths(text: str) -> tuple[int, ...]:
    """``--chains``: one chain length (``3``) or a range (``1-4``)."""
    low, _, high = text.partition("-")
    try:
        first, last = int(low), int(high or low)
    except ValueError:
        raise argparse.ArgumentTypeError(f"a chain length (1-4) or a range like 1-4, got {text!r}") from None
    if not 1 <= first <= last <= 4:
        raise argparse.ArgumentTypeError(f"a chain has 1 to 4 tasks, got {text!r}")
    return tuple(range(first, last + 1))


def register(subparsers: Any) -> None:
    """Add ``generate`` and ``features`` to the ``robosubtask`` parser."""
    gen = subparsers.add_parser(
        "generate",
        help="render a labelled dataset of simulated human demonstrations",
        description=(
            "Render PER_TASK demonstrations of each task (a human hand in the robot-free scene) into OUT: "
            "videos/, groundTruth/, meta/, mapping.txt and splits/{train,val,test}.split1.bundle. "
            "Deterministic for a seed and resumable: rerunning finishes what an interrupted run left."
        ),
    )
    gen.add_argument("--out", required=True, type=Path, help="dataset folder")
    gen.add_argument(
        "--per-task",
        required=True,
        type=int,
        help="demonstrations per task (with --chains: per chain length)",
    )
    gen.add_argument(
        "--chains",
        type=chain_lengths,
        default=None,
        metavar="LEN",
        help="chain demonstrations in the chain scene instead: LEN (1-4) or a range like 1-4 tasks in a row, "
        "PER_TASK videos of each length (ids chain<L>_<k>), each with its chain file chains/<id>.json",
    )
    gen.add_argument("--seed", type=int, default=0)
    gen.add_argument("--workers", type=int, default=1, help="parallel render processes")
    gen.add_argument("--backend", choices=BACKENDS, default="local", help=BACKEND_HELP)
    gen.add_argument("--tasks", nargs="+", default=None, help="subset of tasks (default: all four)")
    gen.add_argument("--width", type=int, default=160)
    gen.add_argument("--height", type=int, default=120)
    gen.add_argument("--test-fraction", type=float, default=0.2)
    gen.add_argument("--val-fraction", type=float, default=0.1)
    gen.add_argument("--no-augment", action="store_true", help="no flipped / brightened training copies")
    add_speed_copy_argument(gen, "also ")
    gen.add_argument(
        "--variation",
        default="default",
        help="variation profile: default (training ranges), heldout (outside them: camera moved 2-5 cm and "
        "turned 2-4 deg, other light, 3-6 distractors, speed x0.7/x1.4, other skin, sleeve and table colours) "
        "or a JSON file of ranges; other than default, the videos <task>_<k>_<profile> go only to the splits "
        "<profile> and <profile>_val (--val-fraction of them)",
    )
    gen.add_argument("--quiet", action="store_true", help="no progress bar")
    gen.set_defaults(func=run_generate)

    feat = subparsers.add_parser(
        "features",
        help="extract RGB + optical-flow features of a dataset's videos",
        description=(
            "Write features_rgb/<id>.npy and features_flow/<id>.npy (D, T) and features/<id>.npy (2D, T) for "
            "every video of DATA. With --stride K > 1 the features are averaged per window of K frames and "
            "the labels majority-voted, into a self-contained dataset folder (default DATA/strideK)."
        ),
    )
    feat.add_argument("--data", required=True, type=Path, help="dataset folder (with videos/, groundTruth/)")
    feat.add_argument(
        "--extractor",
        default="hand",
        choices=("grid", "cnn", "i3d", "hand", "grid+hand"),
        help=(
            "hand (default): 2 x 16 hand / motion / scene-change channels; grid: colour + flow grids; cnn: the "
            "shipped frame encoder's embedding + flow grid; grid+hand: both"
        ),
    )
    feat.add_argument("--encoder", type=Path, default=None, help="cnn: frame encoder weights (train-encoder)")
    feat.add_argument("--stride", type=int, default=1, help="frames per feature (I3D's native stride is 8)")
    feat.add_argument("--out", type=Path, default=None, help="output dataset folder")
    feat.add_argument("--overwrite", action="store_true", help="recompute existing feature files")
    feat.add_argument("--workers", type=int, default=1, help="parallel extraction processes")
    feat.add_argument("--backend", choices=BACKENDS, default="local", help=BACKEND_HELP)
    feat.add_argument("--i3d-rgb", type=Path, default=None, help="I3D RGB weights (rgb_imagenet.pt)")
    feat.add_argument("--i3d-flow", type=Path, default=None, help="I3D flow weights (flow_imagenet.pt)")
    feat.add_argument("--quiet", action="store_true", help="no progress bar")
    feat.set_defaults(func=run_features)

    bench = subparsers.add_parser(
        "bench-features",
        help="time feature extraction of a FRAMES-long video (decode + flow + features)",
        description=(
            "Loop the longest video of DATA to exactly FRAMES frames, write it as mp4, and time decoding plus "
            "feature extraction REPEATS times per extractor. Prints a table; --json writes the numbers."
        ),
    )
    bench.add_argument("--data", required=True, type=Path, help="dataset folder with videos/")
    bench.add_argument("--frames", type=int, default=750)
    bench.add_argument("--repeats", type=int, default=3)
    bench.add_argument("--with-i3d", action="store_true", help="also time I3D (random weights, slow on CPU)")
    bench.add_argument("--json", type=Path, default=None, help="write the results here")
    bench.set_defaults(func=run_bench_features)

    merge = subparsers.add_parser(
        "merge-data",
        help="join feature datasets (e.g. single tasks and chains) into one folder for `train --data`",
        description=(
            "Copy every video's features/ and groundTruth/ files of each SOURCE into OUT, with their common "
            "mapping.txt and features.json; each split of OUT lists the videos of that split in every source."
        ),
    )
    merge.add_argument("sources", nargs="+", type=Path, metavar="SOURCE", help="feature dataset folders")
    merge.add_argument("--out", required=True, type=Path, help="merged dataset folder")
    merge.set_defaults(func=run_merge)

    demo = subparsers.add_parser(
        "bench-demo",
        help="CPU seconds of chain demonstrations (simulated, and simulated + rendered) per chain length",
        description=(
            "Record SEEDS chain demonstrations of each length of --chains twice, without and with rendering, "
            "and print the CPU seconds (this process, all its threads) per video; --json writes the rows."
        ),
    )
    demo.add_argument("--chains", type=chain_lengths, default=(1, 3), metavar="LEN", help="1-4 or a range")
    demo.add_argument("--seeds", type=int, default=3, help="videos per length (seeds 0..SEEDS-1)")
    demo.add_argument("--width", type=int, default=160)
    demo.add_argument("--height", type=int, default=120)
    demo.add_argument("--variation", default="default", help="variation profile: default, heldout or a file")
    demo.add_argument("--sim-only", action="store_true", help="no rendered run (the outcome sweep alone)")
    demo.add_argument("--json", type=Path, default=None, help="write the rows here")
    demo.set_defaults(func=run_bench_demo)


def run_generate(args: argparse.Namespace) -> int:
    """Generate (or resume) a dataset and print a JSON summary; 0 on success."""
    check_backend(args.backend, args.workers)  # before anything is written
    from robosubtask_env.demonstrator.dataset import DatasetConfig, generate_dataset
    from robosubtask_env.subtasks import TASK_NAMES

    if args.chains and args.tasks:
        raise ValueError("--tasks does not apply with --chains (a chain's tasks are drawn per video)")
    config = DatasetConfig(
        out=args.out,
        per_task=args.per_task,
        seed=args.seed,
        tasks=tuple(args.tasks) if args.tasks else TASK_NAMES,
        width=args.width,
        height=args.height,
        test_fraction=args.test_fraction,
        val_fraction=args.val_fraction,
        augment=not args.no_augment,
        speed_copy=args.speed_copy,
        workers=args.workers,
        variation=args.variation,
        chains=args.chains or (),
    )
    report = generate_dataset(
        config, progress=not args.quiet, map_jobs=partial(run_jobs, backend=args.backend)
    )
    summary = {
        "out": str(report.out),
        "rendered": len(report.rendered),
        "skipped": len(report.skipped),
        "seconds": round(report.seconds, 2),
        "videos_per_minute": round(report.videos_per_minute, 2),
        "backend": args.backend,
        "workers": args.workers,
    }
    print(json.dumps(summary))
    return 0


def run_merge(args: argparse.Namespace) -> int:
    """Merge feature datasets and print the videos per split as JSON; 0 on success."""
    from segmenter.merge import merge_datasets

    print(json.dumps({"out": str(args.out), "videos": merge_datasets(args.sources, args.out)}))
    return 0


def run_features(args: argparse.Namespace) -> int:
    """Extract features for a dataset folder and print a JSON summary; 0 on success."""
    check_backend(args.backend, args.workers)  # before anything is written
    from segmenter.extract.pipeline import extract_dataset

    options: dict[str, Any] = {}
    if args.extractor == "i3d":
        options = {"rgb_weights": args.i3d_rgb, "flow_weights": args.i3d_flow}
    elif args.i3d_rgb or args.i3d_flow:
        raise ValueError("--i3d-rgb/--i3d-flow only apply to --extractor i3d")
    if args.extractor == "cnn" and args.encoder is not None:
        options = {"weights": args.encoder}
    elif args.encoder is not None:
        raise ValueError("--encoder only applies to --extractor cnn")
    report = extract_dataset(
        args.data,
        extractor=args.extractor,
        stride=args.stride,
        out=args.out,
        overwrite=args.overwrite,
        progress=not args.quiet,
        workers=args.workers,
        map_jobs=partial(run_jobs, backend=args.backend),
        **options,
    )
    seconds = list(report.seconds.values())
    summary = {
        "out": str(report.out),
        "written": len(report.written),
        "skipped": len(report.skipped),
        "seconds_per_video": round(sum(seconds) / len(seconds), 3) if seconds else None,
    }
    print(json.dumps(summary))
    return 0


def run_bench_features(args: argparse.Namespace) -> int:
    """Time feature extraction on a video of ``args.frames`` frames; prints a table, optionally writes JSON."""
    import os
    import platform
    import tempfile
    import time

    import numpy as np

    from robosubtask_env.demonstrator.video_writer import write_video
    from segmenter.extract.pipeline import get_extractor
    from segmenter.extract.video import read_video

    videos = sorted((args.data / "videos").glob("*.mp4"), key=lambda p: p.stat().st_size)
    if not videos:
        raise FileNotFoundError(f"{args.data}/videos: no .mp4 video to benchmark with")
    if args.frames < 2 or args.repeats < 1:
        raise ValueError("--frames must be >= 2 and --repeats >= 1")
    source = read_video(videos[-1])
    frames = np.concatenate([source] * (args.frames // len(source) + 1))[: args.frames]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "bench.mp4"
        write_video(path, frames)
        names = ["grid", "cnn", "hand", "grid+hand"] + (["i3d"] if args.with_i3d else [])
        for name in names:
            options = {"allow_random": True} if name == "i3d" else {}
            extractor = get_extractor(name, **options)
            decode, extract = [], []
            for _ in range(args.repeats):
                t0 = time.perf_counter()
                clip = read_video(path)
                t1 = time.perf_counter()
                extractor(clip)
                t2 = time.perf_counter()
                decode.append(t1 - t0)
                extract.append(t2 - t1)
            total = [a + b for a, b in zip(decode, extract)]
            rows.append(
                {
                    "extractor": name,
                    "frames": args.frames,
                    "size": f"{frames.shape[2]}x{frames.shape[1]}",
                    "decode_s": round(float(np.median(decode)), 3),
                    "features_s": round(float(np.median(extract)), 3),
                    "total_s": round(float(np.median(total)), 3),
                }
            )
    print(f"{'extractor':<10}{'frames':>8}{'size':>10}{'decode s':>10}{'features s':>12}{'total s':>9}")
    for r in rows:
        print(
            f"{r['extractor']:<10}{r['frames']:>8}{r['size']:>10}{r['decode_s']:>10.3f}"
            f"{r['features_s']:>12.3f}{r['total_s']:>9.3f}"
        )
    if args.json is not None:
        result = {"machine": platform.processor() or platform.machine(), "cpus": os.cpu_count(), "rows": rows}
        args.json.write_text(json.dumps(result, indent=1))
    return 0


def run_bench_demo(args: argparse.Namespace) -> int:
    """Time chain demonstrations per length (process CPU seconds); prints a table, optionally writes JSON."""
    import time

    import numpy as np

    from robosubtask_env.demonstrator import load_variation_profile
    from robosubtask_env.demonstrator.chain_demo import record_chain_demonstration

    if args.seeds < 1:
        raise ValueError("--seeds must be >= 1")
    profile = load_variation_profile(args.variation)
    rows = []
    for length in args.chains:
        for seed in range(args.seeds):
            t0 = time.process_time()
            sim = record_chain_demonstration(
                length, seed, args.width, args.height, render=False, profile=profile
            )
            t1 = time.process_time()
            if not args.sim_only:
                record_chain_demonstration(length, seed, args.width, args.height, profile=profile)
            t2 = time.process_time()
            rows.append(
                {
                    "length": length,
                    "seed": seed,
                    "chain": str(sim.chain),
                    "frames": len(sim.labels),
                    "video_s": round(len(sim.labels) / 30.0, 1),
                    "sim_cpu_s": round(t1 - t0, 2),
                    "rendered_cpu_s": None if args.sim_only else round(t2 - t1, 2),
                    "success": bool(sim.outcome["success"]),
                }
            )
    print(
        f"{'length':>6}{'seed':>5}{'frames':>8}{'video s':>9}{'sim cpu s':>11}{'rendered cpu s':>16}  success"
    )
    for r in rows:
        print(
            f"{r['length']:>6}{r['seed']:>5}{r['frames']:>8}{r['video_s']:>9.1f}{r['sim_cpu_s']:>11.2f}"
            f"{'-' if r['rendered_cpu_s'] is None else r['rendered_cpu_s']:>16}  {r['success']}"
        )
    for length in args.chains:
        mine = [r for r in rows if r["length"] == length]
        rendered = (
            "" if args.sim_only else f"{np.median([r['rendered_cpu_s'] for r in mine]):.2f} CPU s rendered, "
        )
        print(
            f"length {length}: median {rendered}{np.median([r['sim_cpu_s'] for r in mine]):.2f} simulated only, "
            f"{sum(r['success'] for r in mine)}/{len(mine)} achieved without side effects"
        )
    if args.json is not None:
        summary = {"size": f"{args.width}x{args.height}", "variation": profile.name, "rows": rows}
        args.json.write_text(json.dumps(summary, indent=1))
    return 0
