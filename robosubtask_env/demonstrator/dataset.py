"""Writing a labelled demonstration dataset in the MS-TCN layout, in parallel, resumably.

``generate_dataset`` renders ``per_task`` demonstrations of each task into::

    videos/<id>.mp4            groundTruth/<id>.txt (one label per frame)    meta/<id>.json (outcome, variation)
    mapping.txt                splits/{train,val,test}.split1.bundle        dataset.json (the settings)

Video ids are ``<task>_<k>`` (k = 0000, 0001, ...); video k of a task is drawn from the seed
``(seed, task, k)`` alone, so the same seed gives the same dataset for any worker count and any
interruption. Under a variation profile other than ``default`` (``variation``, e.g. ``heldout``) the videos
are ``<task>_<k>_<profile>``, drawn from seeds of their own, with no augmented copies, and go only to the splits
``<profile>`` and ``<profile>_val`` (``val_fraction`` of them), settings in ``dataset_<profile>.json``: such a
set never feeds training or feature statistics and may share a folder with a training set. Otherwise, per
task, a seeded shuffle holds out ``test_fraction`` of the videos as the test split and
``val_fraction`` as the validation split, neither augmented; each training video also gets a horizontally
flipped copy (``<id>_flip``) and a brightness-scaled copy (``<id>_bright``), as in the paper, and a copy
seen from a changed camera view (``<id>_view``, :func:`~robosubtask_env.demonstrator.augment.view_change`); with
``speed_copy`` also a copy played faster or slower (``<id>_speed``, :func:`~robosubtask_env.demonstrator.augment.time_warp`,
labels resampled with the frames). Every file is
written under a unique temporary name and renamed; a video counts as done once its ground-truth file(s) exist, so
an interrupted run resumes where it stopped. One run at a time writes a folder (``DIR/.lock``), and it removes the
temporary files a killed run left (:mod:`robosubtask_io.output_folder`). The demonstrations are
rendered by ``map_jobs`` (the CLI passes its local process pool or Ray), else one by one in this process.

With ``chains`` (lengths 1-4) the dataset holds chain demonstrations in the chain scene instead
(:func:`~robosubtask_env.demonstrator.chain_demo.record_chain_demonstration`): ``per_task`` videos per length,
ids ``chain<L>_<k>``, split per length like a task's, the same copies and labels, and beside every video (copies
included) its chain file ``chains/<id>.json`` (:mod:`~robosubtask_env.demonstrator.chain_file`).
"""

from __future__ import annotations

import json
import time
import zlib
from collections.abc import Callable, Iterable
from dataclasses import asdict, dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from robosubtask_env.chain import MAX_TASKS, MIN_TASKS
from robosubtask_env.demonstrator.chain_file import CHAINS_FOLDER, chain_record, task_spans, write_chain_file
from robosubtask_env.demonstrator.profiles import load_variation_profile
from robosubtask_env.demonstrator.variation import DEFAULT_PROFILE, VariationProfile
from robosubtask_env.subtasks import SUBTASKS, TASK_NAMES
from robosubtask_io import folder_lock, remove_partials, write_text

#: ``map_jobs(fn, jobs, workers=n)`` -> ``(index, fn(jobs[index]))`` pairs in any order; the CLI passes
#: ``robosubtask_cli.parallel.run_jobs`` with the chosen backend.
MapJobs = Callable[..., Iterable[tuple[int, Any]]]
#: The folders a run writes (and clears of stale temporary files).
FOLDERS = ("videos", "groundTruth", "meta", "splits")

#: Settings that change the videos; resuming into a folder made with other values is refused.
CONTENT_KEYS = ("seed", "width", "height", "test_fraction", "val_fraction", "augment", "brightness")


@dataclass(frozen=True)
class DatasetConfig:
    """Settings of one dataset folder.

    Attributes:
        out: output folder.
        per_task: demonstrations per task (before augmentation).
        seed: master seed.
        tasks: tasks to include.
        width, height: video resolution (even numbers).
        test_fraction, val_fraction: held-out fractions per task.
        augment: add flipped, brightness-scaled and view-changed copies of training videos.
        brightness: range of the brightness factor of the ``_bright`` copy.
        speed_copy: range of the playing-speed factor of a ``_speed`` copy (log-uniform), or ``None`` for no
            such copy. Real demonstrations last 3-25 s for the same tasks (reference), wider than one simulated
            demonstrator's speed range.
        workers: processes rendering in parallel.
        variation: variation profile, a name (``default``, ``heldout``) or a JSON file (see
            :mod:`~robosubtask_env.demonstrator.profiles`); other than ``default``: a held-out set.
        chains: chain lengths (1-4); when given, ``per_task`` chain videos of each length instead of ``tasks``.
    """

    out: Path
    per_task: int
    seed: int = 0
    tasks: tuple[str, ...] = TASK_NAMES
    width: int = 160
    height: int = 120
    test_fraction: float = 0.2
    val_fraction: float = 0.1
    augment: bool = True
    brightness: tuple[float, float] = (0.6, 1.4)
    speed_copy: tuple[float, float] | None = None
    workers: int = 1
    variation: str = "default"
    chains: tuple[int, ...] = ()

    def __post_init__(self) -> None:
        self.profile  # noqa: B018 - loads (and checks) the profile now rather than in a worker
        if self.per_task < 1:
            raise ValueError(f"per_task must be >= 1, got {self.per_task}")
        unknown = [t for t in self.tasks if t not in TASK_NAMES]
        if unknown or not self.tasks:
            raise ValueError(f"unknown tasks {unknown}; known: {', '.join(TASK_NAMES)}")
        if not (0.0 <= self.test_fraction < 1.0 and 0.0 <= self.val_fraction < 1.0):
            raise ValueError("test_fraction and val_fraction must lie in [0, 1)")
        if self.test_fraction + self.val_fraction >= 1.0:
            raise ValueError("test_fraction + val_fraction must leave some training videos")
        if self.workers < 1:
            raise ValueError(f"workers must be >= 1, got {self.workers}")
        if not 0 < self.brightness[0] <= self.brightness[1]:
            raise ValueError(f"brightness range must be positive and ordered, got {self.brightness}")
        if self.speed_copy is not None and not 0 < self.speed_copy[0] <= self.speed_copy[1]:
            raise ValueError(f"speed_copy range must be positive and ordered, got {self.speed_copy}")
        for length in self.chains:
            if (
                isinstance(length, bool)
                or not isinstance(length, int)
                or not MIN_TASKS <= length <= MAX_TASKS
            ):
                raise ValueError(f"a chain has {MIN_TASKS} to {MAX_TASKS} tasks, got chain length {length!r}")

    @property
    def groups(self) -> tuple[str, ...]:
        """What ``per_task`` counts videos of: the tasks, or ``chain<L>`` per chain length."""
        return tuple(chain_group(n) for n in self.chains) if self.chains else self.tasks

    @cached_property
    def profile(self) -> VariationProfile:
        return load_variation_profile(self.variation)

    @property
    def held_out(self) -> str | None:
        """The profile's name when it is not the training one (its videos form a held-out set)."""
        profile = self.profile
        return None if profile == DEFAULT_PROFILE else profile.name

    def content(self) -> dict[str, object]:
        d = asdict(self)
        out = {k: (list(d[k]) if isinstance(d[k], tuple) else d[k]) for k in CONTENT_KEYS}
        if self.held_out:  # only then, so folders written before profiles existed still resume
            out["variation"] = json.loads(json.dumps(asdict(self.profile)))
        if self.speed_copy is not None:  # likewise: folders without speed copies keep their settings
            out["speed_copy"] = list(self.speed_copy)
        if self.chains:
            out["chains"] = list(self.chains)
        return out

    def copies(self) -> tuple[str, ...]:
        """Name endings of the augmented copies each training video gets."""
        if not self.augment:
            return ()
        return COPY_SUFFIXES + ((SPEED_SUFFIX,) if self.speed_copy is not None else ())

    def split_names(self) -> tuple[str, ...]:
        """The splits this configuration writes."""
        return (self.held_out, f"{self.held_out}_val") if self.held_out else ("train", "val", "test")


def chain_group(length: int) -> str:
    """The name chain videos of ``length`` tasks go by (their ids, seeds and splits)."""
    return f"chain{length}"


def chain_length(group: str) -> int | None:
    """The chain length of a :func:`chain_group` name, ``None`` for a task."""
    return int(group[5:]) if group.startswith("chain") and group[5:].isdigit() else None


def video_id(task: str, k: int, held_out: str | None = None) -> str:
    return f"{task}_{k:04d}" + (f"_{held_out}" if held_out else "")


def assign_splits(config: DatasetConfig) -> dict[str, str]:
    """Video id -> ``train``, ``val`` or ``test``: one seeded shuffle per task (each task's split does not
    depend on which other tasks are generated). A task gets at least one test video once it has 2 videos and
    at least one validation video once it has 3. A held-out profile's videos go to ``<profile>_val``
    (``val_fraction`` of them, at least one once there are 2) and ``<profile>``."""
    out: dict[str, str] = {}
    n = config.per_task
    name = config.held_out
    if name:
        for task in config.groups:
            rng = np.random.default_rng(np.random.SeedSequence([config.seed, sum(map(ord, task)), 7919]))
            order = rng.permutation(n)
            n_val = max(1, round(config.val_fraction * n)) if n >= 2 and config.val_fraction > 0 else 0
            for rank, k in enumerate(order):
                out[video_id(task, int(k), name)] = f"{name}_val" if rank < n_val else name
        return out
    for task in config.groups:
        rng = np.random.default_rng(np.random.SeedSequence([config.seed, sum(map(ord, task)), 7919]))
        order = rng.permutation(n)
        n_test = max(1, round(config.test_fraction * n)) if n >= 2 and config.test_fraction > 0 else 0
        n_val = max(1, round(config.val_fraction * n)) if n >= 3 and config.val_fraction > 0 else 0
        for rank, k in enumerate(order):
            split = "test" if rank < n_test else "val" if rank < n_test + n_val else "train"
            out[video_id(task, int(k))] = split
    return out


def video_seed(seed: int, task: str, k: int, held_out: str | None = None) -> int:
    """The seed of video ``k`` of ``task``: a pure function of the master seed (and of a held-out profile's
    name, so a held-out set never repeats a training video's draw)."""
    salt = [zlib.crc32(held_out.encode())] if held_out else []
    return int(np.random.SeedSequence([seed, sum(map(ord, task)), k, *salt]).generate_state(1)[0])


#: Name endings of the copies every augmented training video gets, and of the optional speed copy.
COPY_SUFFIXES = ("_flip", "_bright", "_view")
SPEED_SUFFIX = "_speed"
#: Every name ending of an augmented copy.
AUGMENTED_SUFFIXES = (*COPY_SUFFIXES, SPEED_SUFFIX)


def output_ids(vid: str, split: str, copies: tuple[str, ...]) -> list[str]:
    """Ids written for one demonstration: the original, plus its ``copies`` when it is for training."""
    return [vid, *(f"{vid}{suffix}" for suffix in copies)] if split == "train" else [vid]


def _is_done(out: Path, ids: list[str]) -> bool:
    return all(
        (out / "groundTruth" / f"{i}.txt").is_file() and (out / "videos" / f"{i}.mp4").is_file() for i in ids
    )


def _render_job(job: tuple) -> tuple[str, float, dict]:
    """Worker: render, augment and write one demonstration (videos first, ground truth last)."""
    out, task, k, seed, split, cfg = job
    from robosubtask_env.demonstrator.augment import time_warp, view_change
    from robosubtask_env.demonstrator.demonstrate import FPS, record_demonstration
    from robosubtask_env.demonstrator.video_writer import write_video

    start = time.perf_counter()
    profile, held_out = cfg["profile"], cfg["held_out"]
    vid = video_id(task, k, held_out)
    length = chain_length(task)
    if length is None:
        demo = record_demonstration(
            task, video_seed(seed, task, k, held_out), cfg["width"], cfg["height"], profile=profile
        )
    else:
        from robosubtask_env.demonstrator.chain_demo import record_chain_demonstration

        demo = record_chain_demonstration(
            length, video_seed(seed, task, k, held_out), cfg["width"], cfg["height"], profile=profile
        )
    copies = {vid: (demo.frames, demo.labels)}
    extra: dict[str, float] = {}
    if cfg["augment"] and split == "train":
        rng = np.random.default_rng(video_seed(seed, task, k) + 1)
        factor = float(rng.uniform(*cfg["brightness"]))
        bright = np.clip(demo.frames.astype(np.float32) * factor, 0, 255).astype(np.uint8)
        copies[f"{vid}_flip"] = (np.ascontiguousarray(demo.frames[:, :, ::-1]), demo.labels)
        copies[f"{vid}_bright"] = (bright, demo.labels)
        copies[f"{vid}_view"] = (view_change(demo.frames, rng), demo.labels)
        if cfg["speed_copy"] is not None:
            # its own stream, so the other copies stay those of a dataset without speed copies
            low, high = np.log(cfg["speed_copy"])
            speed = float(np.exp(np.random.default_rng([video_seed(seed, task, k), 2]).uniform(low, high)))
            extra["speed_copy_factor"] = speed
            copies[f"{vid}{SPEED_SUFFIX}"] = time_warp(demo.frames, demo.labels, speed)
    for name, (frames, _) in copies.items():
        write_video(out / "videos" / f"{name}.mp4", frames)
    meta = {"id": vid, "task": task, "split": split, "seed": demo.seed, "outcome": demo.outcome, **demo.info}
    meta.update(extra)
    if length is not None:
        chain = demo.chain  # type: ignore[attr-defined]
        meta["chain"] = chain.as_data()
        for name, (_, labels) in copies.items():
            origin = {} if name == vid else {"copy_of": vid, "mirrored": name.endswith("_flip")}
            record = chain_record(name, chain, task_spans(labels, chain), FPS, **origin)
            write_chain_file(out / CHAINS_FOLDER / f"{name}.json", record)
    write_text(out / "meta" / f"{vid}.json", json.dumps(meta, indent=1, default=float))
    for name in list(copies)[1:] + [vid]:  # the original's labels last: they mark the video as done
        write_text(out / "groundTruth" / f"{name}.txt", "\n".join(copies[name][1]) + "\n")
    return vid, time.perf_counter() - start, demo.outcome


@dataclass
class GenerationReport:
    """Outcome of a generation run."""

    out: Path
    rendered: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    seconds: float = 0.0
    outcomes: dict[str, dict] = field(default_factory=dict)

    @property
    def videos_per_minute(self) -> float:
        return 60.0 * len(self.rendered) / self.seconds if self.seconds > 0 and self.rendered else 0.0


def generate_dataset(
    config: DatasetConfig, progress: bool = True, map_jobs: MapJobs | None = None
) -> GenerationReport:
    """Render (or finish rendering) the dataset described by ``config``; see the module docstring.

    ``map_jobs`` runs the rendering jobs (``config.workers`` at a time); without it they run one by one here.

    Raises:
        ValueError: if ``config.out`` holds a dataset generated with different content settings, or for
            ``config.workers > 1`` without a ``map_jobs``.
        FolderInUseError: (a ValueError) if another run is writing ``config.out``.
    """
    if map_jobs is None and config.workers > 1:
        raise ValueError(
            f"workers={config.workers} needs a map_jobs to run them (robosubtask_cli.parallel.run_jobs)"
        )
    out = Path(config.out)
    out.mkdir(parents=True, exist_ok=True)
    with folder_lock(out):
        folders = [out, *(out / sub for sub in FOLDERS), *([out / CHAINS_FOLDER] if config.chains else [])]
        remove_partials(folders)  # left by a killed run: nobody else writes here while we hold the lock
        report = _generate(config, progress, map_jobs)
        remove_partials(folders)  # left by a worker that died and was rerun
    return report


def _generate(config: DatasetConfig, progress: bool, map_jobs: MapJobs | None) -> GenerationReport:
    out = Path(config.out)
    for sub in (*FOLDERS, *((CHAINS_FOLDER,) if config.chains else ())):
        (out / sub).mkdir(parents=True, exist_ok=True)
    settings = out / (f"dataset_{config.held_out}.json" if config.held_out else "dataset.json")
    if settings.is_file():
        old = json.loads(settings.read_text())
        if old.get("content") != config.content():
            raise ValueError(
                f"{out} was generated with other settings {old.get('content')}; use a new folder or the same "
                f"settings {config.content()}"
            )
    splits = assign_splits(config)
    root = out.resolve()  # the workers' path: they may run in another folder (Ray)
    jobs, report = [], GenerationReport(out=out)
    cfg = {
        "width": config.width,
        "height": config.height,
        "augment": config.augment,
        "brightness": config.brightness,
        "speed_copy": config.speed_copy,
        "profile": config.profile,
        "held_out": config.held_out,
    }
    for task in config.groups:
        for k in range(config.per_task):
            vid = video_id(task, k, config.held_out)
            if _is_done(out, output_ids(vid, splits[vid], config.copies())):
                report.skipped.append(vid)
            else:
                jobs.append((root, task, k, config.seed, splits[vid], cfg))
    write_text(settings, json.dumps({"content": config.content(), "tasks": list(config.groups)}, indent=1))
    start = time.perf_counter()
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(jobs), desc="demonstrations", unit="video")
    if map_jobs is None:
        results = enumerate(map(_render_job, jobs))
    else:
        results = map_jobs(_render_job, jobs, workers=config.workers)
    try:
        for _, (vid, _, outcome) in results:
            report.rendered.append(vid)
            report.outcomes[vid] = outcome
            if bar is not None:
                bar.update(1)
    finally:
        if bar is not None:
            bar.close()
    report.seconds = time.perf_counter() - start
    _write_index(out, config, splits)
    return report


def _write_index(out: Path, config: DatasetConfig, splits: dict[str, str]) -> None:
    """mapping.txt and the split bundles (listing every id of the configured tasks)."""
    write_text(out / "mapping.txt", "".join(f"{i} {name}\n" for i, name in enumerate(SUBTASKS)))
    for split in config.split_names():
        names = [
            f"{i}.txt"
            for vid in sorted(splits)
            if splits[vid] == split
            for i in output_ids(vid, split, config.copies())
        ]
        write_text(out / "splits" / f"{split}.split1.bundle", "".join(f"{n}\n" for n in names))
