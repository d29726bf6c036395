"""Segmenter commands: synth-data, train, segment, evaluate, benchmark-segmenter.

The task grammar a checkpoint stores (mask, task sequences, minimum durations) comes from
:mod:`robosubtask.task_grammar`; torch and the segmenter are imported inside the commands.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from robosubtask.task_grammar import decoding_payload, grammar_mask, load_splits, with_grammar
from robosubtask_cli.pipeline_options import add_video_options
from robosubtask_io import write_json


def _device(name: str) -> str:
    import torch

    if name == "auto":
        return "cuda" if torch.cuda.is_available() else "cpu"
    return name


def train_config(args: argparse.Namespace):
    import torch

    from segmenter.train import TrainConfig

    if args.threads:
        torch.set_num_threads(args.threads)

    return TrainConfig(
        epochs=args.epochs,
        batch_size=args.batch_size,
        lr=args.lr,
        patience=args.patience,
        sample_rate=args.sample_rate,
        length_batches=args.length_batches,
        max_seconds=None if args.budget_minutes is None else 60.0 * args.budget_minutes,
        seed=args.seed,
        device=_device(args.device),
        progress=not args.quiet,
    )


def model_overrides(args: argparse.Namespace) -> dict:
    return {
        "stages": args.stages,
        "layers": args.layers,
        "channels": args.channels,
        "dilations": args.dilations,
        "fusion_dim": args.fusion_dim,
    }


def cmd_synth_data(args: argparse.Namespace) -> int:
    from robosubtask_env.subtasks import SUBTASKS, TASK_SEQUENCES
    from segmenter.synthetic import SynthConfig, write_synthetic_dataset

    counts = write_synthetic_dataset(
        args.out,
        SUBTASKS,
        TASK_SEQUENCES,
        args.per_task,
        args.seed,
        config=SynthConfig(fps=args.fps),
        two_stream=args.two_stream,
    )
    print(
        f"wrote {sum(counts.values())} videos to {args.out}: "
        + ", ".join(f"{k} {v}" for k, v in counts.items())
    )
    return 0


def cmd_train(args: argparse.Namespace) -> int:
    import dataclasses

    from segmenter.checkpoint import save_checkpoint
    from segmenter.losses import LOSS_PRESETS
    from segmenter.models import ModelConfig
    from segmenter.train import train_segmenter

    classes, train, val = load_splits(args.data, args.split, args.seed)
    loss = LOSS_PRESETS[args.loss or ("full" if args.model == "robosubtasknet" else "mstcn")]
    if args.no_tmse:
        loss = dataclasses.replace(loss, lam=0.0)
    if args.no_transition:
        loss = dataclasses.replace(loss, gamma=0.0)
    mc = ModelConfig.defaults(args.model, train[0].features.shape[0], len(classes), **model_overrides(args))
    result = train_segmenter(train, val, classes, mc, loss, grammar_mask(classes), train_config(args))
    result.payload.update(decoding_payload(classes, train))
    from importlib.metadata import version

    from segmenter.extract.pipeline import dataset_extractor

    provenance = {"extractor": dataset_extractor(args.data), "version": version("robosubtask")}
    extra = getattr(args, "payload_extra", None) or {}  # e.g. the recipe, from `make-checkpoint`
    if callable(extra):  # make-checkpoint's: it adds the training time, so the checkpoint is written once
        extra = extra()
    save_checkpoint(args.out, {**result.payload, "history": result.history, **provenance, **extra})
    best = result.payload["val_scores"]
    budget = " (stopped by --budget-minutes)" if result.payload["stopped_by_time_budget"] else ""
    print(
        f"saved {args.out}: best epoch {result.payload['best_epoch']} of {len(result.history)}{budget}, validation "
        + " ".join(f"{k} {v:.2f}" for k, v in best.items())
        + f", {result.seconds:.0f} s"
    )
    return 0


def _segment_inputs(inputs: list[str], extractor: str = "grid", sources: dict | None = None, **video_options):
    """(name, features) pairs from one .npy, an RGB + flow .npy pair, a folder of .npy files, or a video (its
    features are extracted first with ``extractor`` and ``video_options``; what the video was goes into
    ``sources[name]``)."""
    from segmenter.data import feature_layout, load_feature_file, load_feature_pair, load_video_features
    from segmenter.extract.video import VIDEO_SUFFIXES

    paths = [Path(p) for p in inputs]
    if len(paths) == 2 and all(p.suffix == ".npy" for p in paths):
        return [(paths[0].stem, load_feature_pair(paths[0], paths[1]))]
    if len(paths) != 1:
        raise ValueError("INPUT is one feature file, an RGB + flow file pair, or one features folder")
    p = paths[0]
    if p.is_dir():
        try:
            layout = feature_layout(p)
        except FileNotFoundError:
            layout = None
        if layout is not None:
            folder = p / ("features" if layout == "single" else "features_rgb")
            return [(f.stem, load_video_features(p, f.stem)) for f in sorted(folder.glob("*.npy"))]
        files = sorted(p.glob("*.npy"))
        if not files:
            raise FileNotFoundError(f"no .npy feature files in {p}")
        return [(f.stem, load_feature_file(f)) for f in files]
    if p.suffix.lower() in VIDEO_SUFFIXES:
        from segmenter.extract.pipeline import video_features_and_source

        feats, source = video_features_and_source(p, extractor, **video_options)
        if sources is not None:
            sources[p.stem] = source.to_dict()
        return [(p.stem, feats)]
    return [(p.stem, load_feature_file(p))]


def cmd_segment(args: argparse.Namespace) -> int:
    import math

    from robosubtask_cli.pipeline_options import video_limits
    from segmenter.extract.video import VIDEO_SUFFIXES
    from segmenter.inference import Segmenter

    limits = video_limits(args)
    if len(args.input) == 1 and Path(args.input[0]).suffix.lower() in VIDEO_SUFFIXES:
        from robosubtask_cli.run_commands import check_video

        check_video(Path(args.input[0]), limits.get("max_seconds"))  # before the checkpoint is loaded
    seg = with_grammar(Segmenter.from_checkpoint(args.checkpoint, _device(args.device), args.extractor))
    out = {}
    sources: dict[str, dict] = {}
    for name, feats in _segment_inputs(args.input, seg.extractor, sources, **limits):
        res = seg.segment(feats, args.median_window, name, args.decoding)
        out[name] = {"frame_labels": res.frame_labels, "sequence": res.sequence, "decoding": res.decoding}
        note = ""
        if res.task is not None:
            finite = math.isfinite(res.margin)
            out[name].update(
                task=res.task,
                margin=res.margin if finite else None,
                margin_per_frame=res.margin_per_frame if finite else None,
                low_confidence=res.low_confidence,
                log_likelihoods={
                    t: (x if math.isfinite(x) else None) for t, x in res.log_likelihoods.items()
                },
            )
            note = f", task {res.task}, margin {res.margin:.1f} ({res.margin_per_frame:.3f} per frame)"
            note += ", LOW CONFIDENCE: the runner-up task scores almost as well" if res.low_confidence else ""
        check = res.input_check
        out[name].update(typicality=check.typicality, activity=check.activity, input_problem=check.problem)
        note += f", NO DEMONSTRATION: {check.problem}" if check.problem else ""
        if name in sources:
            out[name]["source"] = sources[name]
            src = sources[name]
            note += f", from {src['source_fps']} fps, {src['duration_s']} s" if src["source_fps"] else ""
            note += f", PARTIAL: cut off at {src['stops_at_s']:.2f} s" if src["partial"] else ""
        print(f"{name}: {' -> '.join(res.sequence)} ({len(res.frame_labels)} frames{note})")
    if args.json:
        write_json(args.json, out)
    return 0


def cmd_evaluate(args: argparse.Namespace) -> int:
    from segmenter.data import load_split, read_mapping
    from segmenter.inference import Segmenter
    from segmenter.metrics import SegmentationScores
    from segmenter.postprocess import collapse_repetitions
    from segmenter.predictions import write_prediction

    if args.chain and args.decoding:
        raise ValueError("--chain decodes under the chain grammar; leave out --decoding")
    seg = with_grammar(Segmenter.from_checkpoint(args.checkpoint, _device(args.device)))
    mapping = Path(args.data) / "mapping.txt"
    classes = read_mapping(mapping)
    seg.check_classes(classes, str(mapping))
    videos = load_split(args.data, args.split, classes, args.split_id)
    scores = SegmentationScores()
    plans_right = 0
    checks = []
    for v in videos:
        if args.chain:  # a chain video: the chain grammar (any 1-4 task sequences in a row)
            res = seg.segment_chain(v.features, args.median_window, v.name)
        else:
            res = seg.segment(v.features, args.median_window, v.name, args.decoding)
        pred = res.frame_labels
        checks.append(res.input_check)
        truth = [classes[i] for i in v.labels]
        scores.add(pred, truth)
        plans_right += collapse_repetitions(pred) == collapse_repetitions(truth)
        if args.predictions:
            write_prediction(Path(args.predictions) / v.name, pred)
        if args.plot:
            from segmenter.plot import plot_segmentation

            plot_segmentation(Path(args.plot) / f"{v.name}.png", truth, {"prediction": pred}, classes, v.name)
    overall = scores.summary()
    keys = list(overall)
    decoding = "chain-grammar" if args.chain else args.decoding or seg.default_decoding
    print(
        f"{len(videos)} videos of split {args.split}.split{args.split_id}, checkpoint {seg.source}, "
        f"{decoding} decoding; plan = demonstrated sequence in {plans_right}/{len(videos)} videos"
    )
    print("| class | " + " | ".join(keys) + " |")
    print("|---" * (len(keys) + 1) + "|")
    print("| overall | " + " | ".join(f"{overall[k]:.2f}" for k in keys) + " |")
    for label, row in scores.per_class().items():
        print(f"| {label} | " + " | ".join(f"{row[k]:.2f}" if k in row else "-" for k in keys) + " |")
    check = _input_check_summary(checks)
    print(
        f"input check: typicality {check['typicality'][0]:.2f}-{check['typicality'][1]:.2f}, activity "
        f"{check['activity'][0]:.3f}-{check['activity'][1]:.3f}; refused as no demonstration: "
        f"{check['refused']}/{len(videos)}"
    )
    if args.json:
        write_json(
            args.json, {**overall, "plans_right": plans_right, "videos": len(videos), "input_check": check}
        )
    return 0


def _input_check_summary(checks: list) -> dict:
    """Range of the videos' typicality and activity and how many the input check refuses."""
    typ = [c.typicality for c in checks]
    act = [c.activity for c in checks]
    return {
        "typicality": [min(typ), max(typ)],
        "activity": [min(act), max(act)],
        "refused": sum(c.problem is not None for c in checks),
    }


def add_training_options(p: argparse.ArgumentParser, epochs: int) -> None:
    p.add_argument("--data", required=True, help="dataset folder in the MS-TCN layout")
    p.add_argument("--split", type=int, default=1, help="split number k of splits/*.split<k>.bundle")
    p.add_argument("--epochs", type=int, default=epochs)
    p.add_argument("--batch-size", type=int, default=8)
    p.add_argument("--lr", type=float, default=5e-4)
    p.add_argument("--patience", type=int, default=5, help="early-stopping patience on validation loss")
    p.add_argument("--sample-rate", type=int, default=1, help="keep every n-th frame for the model")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--device", default="auto", help="cpu, cuda or auto")
    p.add_argument("--stages", type=int, default=None, help="override the number of stages")
    p.add_argument("--layers", type=int, default=None, help="override layers per stage")
    p.add_argument("--channels", type=int, default=None, help="override feature maps per layer")
    p.add_argument("--dilations", choices=("exp", "fib-paper", "fib-release"), default=None)
    p.add_argument(
        "--fusion-dim",
        type=int,
        default=None,
        help="RoboSubtaskNet: project both streams to this size before the gate (default 64; 0: gate the raw "
        "feature streams, as the paper writes it)",
    )
    p.add_argument("--threads", type=int, default=None, help="CPU threads for torch (default: torch's)")
    p.add_argument(
        "--budget-minutes",
        type=float,
        default=None,
        help="training time budget: stop after the first epoch past it, keeping the best epoch so far",
    )
    p.add_argument(
        "--length-batches",
        action="store_true",
        help="batch training videos of similar lengths (for single tasks mixed with chains)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def _add_decoding_options(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--decoding",
        choices=("grammar", "median"),
        default=None,
        help="grammar: Viterbi over the task sequences with minimum durations (always a grammatical plan; "
        "reports the task and its log-likelihood margin over the runner-up); median: argmax + median filter "
        "(default: grammar)",
    )
    p.add_argument("--median-window", type=int, default=3, help="median filter width (--decoding median)")


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the segmenter commands to the ``robosubtask`` parser."""
    p = subparsers.add_parser("synth-data", help="write a synthetic feature dataset from the task grammar")
    p.add_argument("--out", required=True)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--per-task", type=int, default=40)
    p.add_argument("--fps", type=float, default=30.0, help="feature steps per second")
    p.add_argument("--two-stream", action="store_true", help="write features_rgb/ + features_flow/")
    p.set_defaults(func=cmd_synth_data)

    p = subparsers.add_parser("train", help="train a sub-task segmenter")
    add_training_options(p, epochs=50)
    p.add_argument("--model", choices=("robosubtasknet", "mstcn", "mstcnpp"), default="robosubtasknet")
    p.add_argument(
        "--loss",
        choices=("ce", "ce+tmse", "full", "mstcn"),
        default=None,
        help="loss preset (default: full for robosubtasknet, mstcn for the baselines)",
    )
    p.add_argument("--no-tmse", action="store_true", help="drop the T-MSE term")
    p.add_argument("--no-transition", action="store_true", help="drop the transition term")
    p.add_argument("--out", required=True, help="checkpoint path")
    p.set_defaults(func=cmd_train)

    p = subparsers.add_parser("segment", help="segment feature files with a checkpoint")
    p.add_argument(
        "input",
        nargs="+",
        help="a (D, T) .npy, an RGB + flow .npy pair, a features folder, or a video (.mp4). D is the "
        "checkpoint's feature size: 1536 for the default grid extractor's RGB + flow features (768 + 768), "
        "2048 for i3d (1024 + 1024) and for synth-data",
    )
    p.add_argument(
        "--extractor",
        default=None,
        help="feature extractor for a video input (default: the checkpoint's; another one is an error)",
    )
    p.add_argument("--checkpoint", default=None, help="segmenter checkpoint (default: the shipped one)")
    p.add_argument("--json", default=None)
    _add_decoding_options(p)
    add_video_options(p)
    p.add_argument("--device", default="cpu")
    p.set_defaults(func=cmd_segment)

    p = subparsers.add_parser("evaluate", help="score a checkpoint on a split with MS-TCN metrics")
    p.add_argument("--data", required=True)
    p.add_argument("--checkpoint", default=None, help="segmenter checkpoint (default: the shipped one)")
    p.add_argument("--split", default="test", help="split name (test, val, train)")
    p.add_argument("--split-id", type=int, default=1)
    p.add_argument("--json", default=None, help="overall F1@10/25/50, Edit, Acc")
    p.add_argument("--predictions", default=None, help="folder for MS-TCN-format prediction files")
    p.add_argument("--plot", default=None, help="folder for one segmentation PNG per video")
    _add_decoding_options(p)
    p.add_argument(
        "--chain",
        action="store_true",
        help="chain videos: decode under the chain grammar (1-4 task sequences in a row) instead of --decoding",
    )
    p.add_argument("--device", default="cpu")
    p.set_defaults(func=cmd_evaluate)
