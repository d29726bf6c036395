"""``robosubtask shift-split``: a distribution-shifted copy of a dataset split, to rank segmenters.

The rendered test demonstrations saturate F1 and Edit for every model (docs/benchmarks.md), so they cannot
say which model is better. A shifted split holds the same demonstrations filmed worse than anything in
training: a larger camera-view change than the ``_view`` training copies, a changed playing speed, a static
occluder and stronger sensor noise, each drawn per video from a seed. Labels follow the frames, so the copy is
scored like any split (``robosubtask evaluate --split NAME``, ``benchmark-segmenter --extra-splits NAME``).
"""

from __future__ import annotations

import argparse
import json
import zlib
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from robosubtask_cli.data_commands import StorePair


@dataclass(frozen=True)
class ShiftConfig:
    """Ranges of the per-video perturbation (every value is drawn once per video)."""

    zoom: tuple[float, float] = (1.2, 1.35)
    roll_deg: float = 8.0
    shift_px: float = 14.0
    noise: float = 8.0
    speed: tuple[float, float] = (0.75, 1.33)
    occluder: float = 0.06

    def __post_init__(self) -> None:
        if not 0 < self.speed[0] <= self.speed[1]:
            raise ValueError(f"speed range must be positive and ordered, got {self.speed}")


def shift_clip(frames, labels: list[str], rng, config: ShiftConfig):
    """One video's frames and labels through a view change, a speed change and an occluder from ``rng``."""
    import numpy as np

    from robosubtask_env.demonstrator.augment import occlude, time_warp, view_change

    factor = float(np.exp(rng.uniform(np.log(config.speed[0]), np.log(config.speed[1]))))
    frames, labels = time_warp(frames, labels, factor)
    frames = occlude(frames, rng, config.occluder)
    frames = view_change(frames, rng, config.zoom, config.roll_deg, config.shift_px, config.noise)
    return frames, labels


def write_shifted_split(
    root: str | Path, split: str, name: str, seed: int, config: ShiftConfig, split_id: int = 1
) -> list[str]:
    """Write ``videos/<id>_<name>.mp4`` and ``groundTruth/<id>_<name>.txt`` for every video of ``split`` and the
    bundle ``splits/<name>.split<k>.bundle``; returns the new ids. Existing copies are kept (resumable); the
    bundle is written last.

    Raises:
        FileNotFoundError: if the split's bundle, a video or its ground truth is missing.
        ValueError: if ``name`` is a split of the dataset generator or not a plain word.
    """
    import numpy as np

    from robosubtask_env.demonstrator.video_writer import write_video
    from robosubtask_io import write_text
    from segmenter.data import read_bundle, read_ground_truth, split_path
    from segmenter.extract.video import read_video

    root = Path(root)
    if name in ("train", "val", "test") or not name.replace("_", "").isalnum():
        raise ValueError(f"shifted split name must be a new plain word (not train/val/test), got {name!r}")
    ids = []
    for entry in read_bundle(split_path(root, split, split_id)):
        stem = entry.removesuffix(".txt")
        new = f"{stem}_{name}"
        video, truth = root / "videos" / f"{new}.mp4", root / "groundTruth" / f"{new}.txt"
        if not (video.is_file() and truth.is_file()):
            labels = read_ground_truth(root / "groundTruth" / f"{stem}.txt")
            frames = read_video(root / "videos" / f"{stem}.mp4")
            if len(frames) != len(labels):
                raise ValueError(f"{root / 'videos' / stem}.mp4: {len(frames)} frames, {len(labels)} labels")
            rng = np.random.default_rng([seed, zlib.crc32(stem.encode())])
            out_frames, out_labels = shift_clip(frames, labels, rng, config)
            write_video(video, out_frames)
            write_text(truth, "\n".join(out_labels) + "\n")
        ids.append(new)
    write_text(split_path(root, name, split_id), "".join(f"{i}.txt\n" for i in ids))
    return ids


def run_shift_split(args: argparse.Namespace) -> int:
    """Write the shifted split and print a JSON summary; 0 on success."""
    config = ShiftConfig(
        zoom=args.zoom,
        roll_deg=args.roll,
        shift_px=args.shift,
        noise=args.noise,
        speed=args.speed,
        occluder=args.occluder,
    )
    ids = write_shifted_split(args.data, args.split, args.name, args.seed, config, args.split_id)
    print(json.dumps({"split": args.name, "from": args.split, "videos": len(ids), "config": asdict(config)}))
    return 0


def register(subparsers: Any) -> None:
    """Add ``shift-split`` to the ``robosubtask`` parser."""
    d = ShiftConfig()
    p = subparsers.add_parser(
        "shift-split",
        help="write a harder, distribution-shifted copy of a split (camera, speed, occluder, noise)",
        description=(
            "Copy every video of SPLIT through a per-video random camera-view change, speed change, static "
            "occluder and pixel noise into videos/<id>_<NAME>.mp4 with resampled labels, and write "
            "splits/<NAME>.split<k>.bundle. Run `robosubtask features` afterwards."
        ),
    )
    p.add_argument("--data", required=True, type=Path, help="dataset folder (videos/, groundTruth/, splits/)")
    p.add_argument("--split", default="test", help="split to copy")
    p.add_argument("--name", default="test_shift", help="name of the new split")
    p.add_argument("--split-id", type=int, default=1)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--zoom", type=float, nargs=2, default=d.zoom, action=StorePair, metavar=("LO", "HI"))
    p.add_argument("--roll", type=float, default=d.roll_deg, help="roll range +- degrees")
    p.add_argument("--shift", type=float, default=d.shift_px, help="shift range +- pixels")
    p.add_argument("--noise", type=float, default=d.noise, help="pixel noise std (of 255)")
    p.add_argument("--speed", type=float, nargs=2, default=d.speed, action=StorePair, metavar=("LO", "HI"))
    p.add_argument("--occluder", type=float, default=d.occluder, help="occluder area, fraction of the image")
    p.set_defaults(func=run_shift_split)
