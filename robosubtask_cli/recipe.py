"""``robosubtask make-checkpoint``: the recipe that produces the shipped segmenter checkpoint.

Three steps, each the same code path as its own command: ``generate`` (simulated human demonstrations),
``features`` (the recipe's extractor, ``hand``, into ``WORK/hand``; ``grid`` features go in WORK itself) and
``train`` (parsed by the real ``train`` parser, so the recipe cannot drift from the command). The checkpoint
records the recipe (the equivalent commands, sizes, seeds and the seconds each step took), the project version
and the feature extractor. Generation and features resume, so an interrupted recipe continues where it stopped.

The shipped configuration: RoboSubtaskNet (attention fusion on 64-channel projections, Fibonacci dilations)
trained with the class-weighted cross-entropy only. Chosen by measurement (docs/benchmarks.md: on the
shifted held-out splits it was the best of every variant, 4-5 points of F1@50 above the T-MSE-trained ones);
``--preset paper`` trains the paper's composite loss instead. Each training video also gets a copy played
0.67-1.5 times as fast (``--speed-copy``; ``--no-speed-copy`` for the recipe before them).

With ``--chains-per-length N`` the recipe also renders N chain demonstrations of each chain length (1-4 tasks
in a row in the chain scene, ``generate --chains``) into WORK/chains with the same seed and copies, featurises
them into WORK/chains/<extractor>, joins both feature folders into WORK/<extractor>+chains (``merge-data``)
and trains on that with batches of similar lengths (``train --length-batches``).
"""

from __future__ import annotations

import argparse
import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

from robosubtask_io import check_parent_folder

__all__ = ["PRESETS", "Recipe", "build_checkpoint", "register"]


#: The recipe's playing-speed range of the ``_speed`` copies (docs/benchmarks.md, "Speed copies in training").
SPEED_COPY = (0.67, 1.5)
#: Chain lengths of the recipe's chain demonstrations (when it has any), and their folder inside WORK.
CHAIN_LENGTHS = (1, 2, 3, 4)
CHAINS_SUBFOLDER = "chains"


@dataclass(frozen=True)
class Recipe:
    """Everything that decides the shipped checkpoint (model-size fields ``None`` = the model's default)."""

    per_task: int = 20
    data_seed: int = 0
    extractor: str = "hand"
    model: str = "robosubtasknet"
    loss: str = "ce"
    sample_rate: int = 2
    train_seed: int = 1
    epochs: int = 50
    stages: int | None = None
    layers: int | None = None
    channels: int | None = None
    #: Playing-speed range of each training video's ``_speed`` copy (``None``: no such copy). Real demonstrators
    #: vary more in speed than the simulated one (0.85-1.2); every held-out misread was one outside it.
    speed_copy: tuple[float, float] | None = SPEED_COPY
    #: Chain demonstrations (chain scene, ``generate --chains``) per chain length, beside the single tasks;
    #: 0: single tasks only. They go to WORK/chains with the same seed, split fractions and copies.
    chains_per_length: int = 8
    chain_lengths: tuple[int, ...] = CHAIN_LENGTHS
    #: Training time budget in minutes (``train --budget-minutes``; ``None``: none): for a run that must fit a
    #: deadline, reported as such. The shipped checkpoint was trained with 25 on the project's 2-core VM (stopped
    #: after epoch 30 of 50); without a budget the recipe trains all 50 epochs.
    budget_minutes: float | None = None

    def features_dir(self, work: Path) -> Path:
        """A dataset folder's features: WORK for grid features, else its own WORK/<extractor> folder."""
        return work if self.extractor == "grid" else work / self.extractor

    def chains_dir(self, work: Path) -> Path:
        """The dataset folder of the recipe's chain demonstrations."""
        return work / CHAINS_SUBFOLDER

    def train_dir(self, work: Path) -> Path:
        """The folder training reads: the single tasks' features, or those merged with the chains'."""
        if not self.chains_per_length:
            return self.features_dir(work)
        return work / f"{self.extractor}+{CHAINS_SUBFOLDER}"

    def generate_commands(self, work: Path, workers: int) -> list[str]:
        """The ``robosubtask generate`` command(s) of the recipe's demonstrations."""
        speed = "" if self.speed_copy is None else " --speed-copy {} {}".format(*self.speed_copy)
        out = [
            f"robosubtask generate --out {work} --per-task {self.per_task} --seed {self.data_seed} "
            f"--workers {workers}{speed}"
        ]
        if self.chains_per_length:
            lengths = f"{min(self.chain_lengths)}-{max(self.chain_lengths)}"
            out.append(
                f"robosubtask generate --out {self.chains_dir(work)} --chains {lengths} --per-task "
                f"{self.chains_per_length} --seed {self.data_seed} --workers {workers}{speed}"
            )
        return out

    def features_command(self, work: Path) -> str:
        """The ``robosubtask features`` command of the recipe's features step."""
        if self.extractor == "grid":
            return f"robosubtask features --data {work}"
        return (
            f"robosubtask features --data {work} --extractor {self.extractor} --out {self.features_dir(work)}"
        )

    def train_argv(self, data: Path, out: Path, threads: int) -> list[str]:
        """Arguments of the ``robosubtask train`` command this recipe runs."""
        argv = ["train", "--data", str(data), "--out", str(out), "--model", self.model, "--loss", self.loss]
        argv += ["--sample-rate", str(self.sample_rate), "--seed", str(self.train_seed)]
        argv += ["--epochs", str(self.epochs), "--threads", str(threads), "--quiet"]
        if self.chains_per_length:  # chain videos are up to 4x a single task's: batch similar lengths
            argv.append("--length-batches")
        if self.budget_minutes is not None:
            argv += ["--budget-minutes", str(self.budget_minutes)]
        for name in ("stages", "layers", "channels"):
            if getattr(self, name) is not None:
                argv += [f"--{name}", str(getattr(self, name))]
        return argv


#: Named recipes: ``default`` is what ships; ``paper`` is the paper's loss (CE + T-MSE + transition).
#: ``single``: the recipe of the single-task checkpoint shipped before chains (no chain demonstrations).
PRESETS: dict[str, Recipe] = {
    "default": Recipe(),
    "paper": Recipe(loss="full"),
    "single": Recipe(per_task=40, chains_per_length=0),
}


def build_checkpoint(
    recipe: Recipe, work: Path, out: Path, *, workers: int = 1, threads: int = 1, progress: bool = False
) -> Path:
    """Generate, featurise and train into ``out`` following ``recipe``; returns ``out``.

    Raises:
        ValueError: if ``work`` holds a dataset generated with other settings.
    """
    from robosubtask_cli.main import build_parser
    from robosubtask_cli.parallel import run_jobs
    from robosubtask_env.demonstrator.dataset import DatasetConfig, generate_dataset
    from segmenter.extract.pipeline import extract_dataset
    from segmenter.merge import merge_datasets

    seconds: dict[str, float] = {}
    folders = [(work, ())]
    if recipe.chains_per_length:
        folders.append((recipe.chains_dir(work), tuple(recipe.chain_lengths)))
    t0 = time.perf_counter()
    for folder, chains in folders:
        per = recipe.chains_per_length if chains else recipe.per_task
        config = DatasetConfig(
            out=folder,
            per_task=per,
            seed=recipe.data_seed,
            speed_copy=recipe.speed_copy,
            workers=workers,
            chains=chains,
        )
        generate_dataset(config, progress=progress, map_jobs=run_jobs)
    seconds["generate"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    for folder, _ in folders:
        feats = recipe.features_dir(folder)
        extract_dataset(
            folder, extractor=recipe.extractor, out=None if feats == folder else feats, progress=progress
        )
    seconds["features"] = time.perf_counter() - t0
    data = recipe.train_dir(work)
    commands = [*recipe.generate_commands(work, workers), *(recipe.features_command(f) for f, _ in folders)]
    if recipe.chains_per_length:
        t0 = time.perf_counter()
        sources = [recipe.features_dir(f) for f, _ in folders]
        merge_datasets(sources, data)
        seconds["merge"] = time.perf_counter() - t0
        commands.append(f"robosubtask merge-data {' '.join(map(str, sources))} --out {data}")
    argv = recipe.train_argv(data, out, threads)
    args = build_parser().parse_args(argv)
    commands.append("robosubtask " + " ".join(argv))
    t0 = time.perf_counter()

    def payload_extra() -> dict[str, Any]:
        # called by `train` after training, right before its one save: the training time is known by then
        seconds["train"] = time.perf_counter() - t0
        rounded = {k: round(v, 1) for k, v in seconds.items()}
        return {"recipe": {**asdict(recipe), "commands": commands, "seconds": rounded}}

    args.payload_extra = payload_extra
    args.func(args)
    return out


def register(subparsers: Any) -> None:
    """Add ``make-checkpoint`` to the ``robosubtask`` parser."""
    from robosubtask_cli.data_commands import add_speed_copy_argument, chain_lengths

    p = subparsers.add_parser(
        "make-checkpoint",
        help="produce a segmenter checkpoint with the shipped recipe (generate + features + train)",
        description=(
            "Render the recipe's demonstrations into WORK (resumable), extract the recipe's features (hand) and train the "
            "recipe's model into OUT; the checkpoint records the recipe, the version and the extractor."
        ),
    )
    p.add_argument("--work", required=True, type=Path, help="dataset folder (created; resumable)")
    p.add_argument("--out", required=True, type=Path, help="checkpoint path to write")
    p.add_argument("--preset", choices=sorted(PRESETS), default="default", help="named recipe")
    p.add_argument(
        "--extractor",
        choices=("grid", "cnn", "hand", "grid+hand"),  # every extractor but i3d, which needs weight files
        default=None,
        help="override: feature extractor (default hand)",
    )
    p.add_argument("--per-task", type=int, default=None, help="override: demonstrations per task")
    speed = p.add_mutually_exclusive_group()
    add_speed_copy_argument(speed, "override (default {} {}): ".format(*SPEED_COPY))
    speed.add_argument(
        "--no-speed-copy", action="store_true", help="override: no speed copies (the recipe before them)"
    )
    p.add_argument(
        "--chains-per-length",
        type=int,
        default=None,
        help="override: chain demonstrations per chain length beside the single tasks (default 8; 0: none)",
    )
    p.add_argument(
        "--chain-lengths",
        type=chain_lengths,
        default=None,
        metavar="LEN",
        help="override: the chain lengths, LEN or a range like 1-4 (default 1-4)",
    )
    p.add_argument("--epochs", type=int, default=None, help="override: training epochs")
    p.add_argument(
        "--budget-minutes", type=float, default=None, help="override: training time budget (default none)"
    )
    p.add_argument("--train-seed", type=int, default=None, help="override: training seed (default 1)")
    p.add_argument("--stages", type=int, default=None, help="override: model stages")
    p.add_argument("--layers", type=int, default=None, help="override: layers per stage")
    p.add_argument("--channels", type=int, default=None, help="override: channels per layer")
    p.add_argument("--workers", type=int, default=1, help="render processes")
    p.add_argument("--threads", type=int, default=1, help="torch CPU threads for training")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.set_defaults(func=run_make_checkpoint)


def run_make_checkpoint(args: argparse.Namespace) -> int:
    """Build the checkpoint and print where it went and what it scored on validation."""
    recipe = PRESETS[args.preset]
    overrides = {
        k: getattr(args, k)
        for k in (
            "per_task",
            "extractor",
            "epochs",
            "stages",
            "layers",
            "channels",
            "train_seed",
            "speed_copy",
            "chains_per_length",
            "chain_lengths",
            "budget_minutes",
        )
        if getattr(args, k) is not None
    }
    if args.no_speed_copy:
        overrides["speed_copy"] = None
    recipe = replace(recipe, **overrides)
    if recipe.per_task < 1:
        raise ValueError(f"--per-task must be at least 1, got {recipe.per_task}")
    if recipe.chains_per_length < 0:
        raise ValueError(f"--chains-per-length must be 0 (no chains) or more, got {recipe.chains_per_length}")
    check_parent_folder(args.out, "--out")
    build_checkpoint(
        recipe, args.work, args.out, workers=args.workers, threads=args.threads, progress=not args.quiet
    )
    return 0
