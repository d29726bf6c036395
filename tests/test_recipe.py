"""The shipped segmenter: its recipe still trains (a tiny model through the same code path), and the
shipped checkpoint reads a freshly rendered demonstration of every task into the demonstrated plan."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from robosubtask.pipeline import demo_seed
from robosubtask_cli.recipe import Recipe, build_checkpoint
from robosubtask_env.demonstrator import record_demonstration, write_video
from robosubtask_env.subtasks import TASK_SEQUENCES
from segmenter.checkpoint import load_checkpoint
from segmenter.extract.pipeline import video_features
from segmenter.inference import Segmenter
from segmenter.shipped import DEFAULT_CHECKPOINT, default_checkpoint
from skills.plan import make_plan


def _features(seg: Segmenter, video) -> np.ndarray:
    return video_features(video, seg.extractor)


def test_recipe_trains_a_tiny_checkpoint_that_records_itself(tmp_path, monkeypatch):
    import segmenter.checkpoint

    saves = []
    real_save = segmenter.checkpoint.save_checkpoint
    monkeypatch.setattr(
        segmenter.checkpoint, "save_checkpoint", lambda *a: saves.append(a[0]) or real_save(*a)
    )
    recipe = Recipe(
        per_task=2, epochs=2, stages=1, layers=2, channels=8, speed_copy=(0.7, 1.4), chains_per_length=0
    )
    out = build_checkpoint(recipe, tmp_path / "data", tmp_path / "tiny.pt")
    assert [Path(p) for p in saves] == [out]  # written once, with the training time already in it
    payload = load_checkpoint(out)
    assert payload["recipe"]["seconds"]["train"] > 0
    assert payload["extractor"] == "hand" and payload["version"]  # the recipe's extractor
    assert (tmp_path / "data" / "hand" / "features.json").is_file()
    assert set(payload["input_bounds"]) == {"typicality", "activity"}
    assert payload["recipe"]["per_task"] == 2 and payload["recipe"]["loss"] == "ce"
    assert any(c.startswith("robosubtask train") for c in payload["recipe"]["commands"])
    assert payload["recipe"]["commands"][0].endswith("--speed-copy 0.7 1.4")
    train = (tmp_path / "data" / "splits" / "train.split1.bundle").read_text().split()
    assert any(n.endswith("_speed.txt") for n in train)  # the speed copies are in the training split
    assert set(payload["recipe"]["seconds"]) == {"generate", "features", "train"}
    seg = Segmenter.from_checkpoint(out)
    video = sorted((tmp_path / "data" / "videos").glob("*.mp4"))[0]
    feats = _features(seg, video)
    assert len(seg.segment(feats).frame_labels) == feats.shape[1]
    with pytest.raises(ValueError, match="'hand' extractor, not 'i3d'"):
        Segmenter.from_checkpoint(out, extractor="i3d")
    cnn = build_checkpoint(replace(recipe, extractor="cnn"), tmp_path / "data", tmp_path / "tiny_cnn.pt")
    payload = load_checkpoint(cnn)  # same demonstrations (generation resumes), features in data/cnn
    assert payload["extractor"] == "cnn" and "--extractor cnn" in payload["recipe"]["commands"][1]
    assert (tmp_path / "data" / "cnn" / "features.json").is_file()
    assert Segmenter.from_checkpoint(cnn).segment(video_features(video, "cnn")).frame_labels


def test_the_shipped_checkpoint_is_small_and_records_its_recipe():
    path = default_checkpoint()
    assert path == DEFAULT_CHECKPOINT and path.stat().st_size < 5_000_000
    payload = load_checkpoint(path)
    assert payload["extractor"] == "hand" and payload["recipe"]["commands"]
    assert payload["input_bounds"]["activity"] > 0  # what the input check scales its limits by


@pytest.mark.parametrize("task", sorted(TASK_SEQUENCES))
def test_shipped_checkpoint_reads_a_fresh_demonstration(task, tmp_path):
    seg = Segmenter.from_checkpoint(None)
    demo = record_demonstration(task, demo_seed(1000, task))
    video = tmp_path / f"{task}.mp4"
    write_video(video, demo.frames)
    labels = seg.segment(_features(seg, video)).frame_labels
    assert len(labels) == len(demo.labels)
    assert list(make_plan(labels, task=task).steps) == list(TASK_SEQUENCES[task])
    agree = np.mean([a == b for a, b in zip(labels, demo.labels, strict=True)])
    assert agree > 0.85, f"frame accuracy {agree:.2f}"


def test_make_checkpoint_overrides_reach_the_recipe(tmp_path, monkeypatch):
    import robosubtask_cli.recipe as recipe_module
    from robosubtask_cli.main import main

    seen = []
    monkeypatch.setattr(recipe_module, "build_checkpoint", lambda recipe, *a, **k: seen.append(recipe))
    argv = ["make-checkpoint", "--work", str(tmp_path / "w"), "--out", str(tmp_path / "c.pt")]
    assert main(argv + ["--train-seed", "0", "--speed-copy", "0.5", "2"]) == 0
    assert main(argv + ["--train-seed", "3", "--preset", "paper"]) == 0
    assert seen[0].train_seed == 0 and seen[0].speed_copy == (0.5, 2.0)  # a tuple, as the settings store it
    assert seen[1].train_seed == 3 and seen[1].loss == "full"
    assert main(argv) == 0 and seen[2] == Recipe() and seen[2].speed_copy == (0.67, 1.5)
    assert main(argv + ["--no-speed-copy"]) == 0 and seen[3].speed_copy is None
    assert main(argv + ["--per-task", "0"]) == 2 and len(seen) == 4  # bad size: an error, nothing built
    assert main(argv + ["--chains-per-length", "3", "--chain-lengths", "2-3"]) == 0
    assert seen[4].chains_per_length == 3 and seen[4].chain_lengths == (2, 3)
    assert seen[2].chains_per_length == 8 and seen[2].train_seed == 1  # the default recipe: the shipped one
    assert main(argv + ["--chains-per-length", "-1"]) == 2 and len(seen) == 5
    assert main(argv + ["--budget-minutes", "20"]) == 0 and seen[5].budget_minutes == 20.0
    assert seen[5].train_argv(Path("d"), Path("o.pt"), 1)[-2:] == ["--budget-minutes", "20.0"]
    assert "--length-batches" in seen[4].train_argv(Path("d"), Path("o.pt"), 1)
    with pytest.raises(SystemExit):  # argparse: the two speed options exclude each other
        main(argv + ["--no-speed-copy", "--speed-copy", "0.5", "2"])
    assert main(argv + ["--preset", "single"]) == 0  # the single-task recipe shipped before chains
    assert seen[-1].chains_per_length == 0 and seen[-1].per_task == 40
    assert "--length-batches" not in seen[-1].train_argv(Path("d"), Path("o.pt"), 1)  # no chains: one batch


def test_a_recipe_with_chains_trains_on_both_folders_merged(tmp_path):
    recipe = Recipe(
        per_task=2,
        epochs=1,
        stages=1,
        layers=2,
        channels=8,
        speed_copy=None,
        chains_per_length=2,
        chain_lengths=(1,),
    )
    work = tmp_path / "data"
    out = build_checkpoint(recipe, work, tmp_path / "mixed.pt")
    payload = load_checkpoint(out)
    commands = payload["recipe"]["commands"]
    assert f"--out {work / 'chains'} --chains 1-1 --per-task 2 --seed 0" in commands[1]
    assert (
        commands[-2]
        == f"robosubtask merge-data {work / 'hand'} {work / 'chains' / 'hand'} --out {work / 'hand+chains'}"
    )
    assert "--length-batches" in commands[-1] and f"--data {work / 'hand+chains'}" in commands[-1]
    assert payload["train_config"]["length_batches"] is True
    assert payload["recipe"]["chains_per_length"] == 2 and set(payload["recipe"]["seconds"]) == {
        "generate",
        "features",
        "merge",
        "train",
    }
    train = (work / "hand+chains" / "splits" / "train.split1.bundle").read_text().split()
    assert any(n.startswith("chain1_") for n in train) and any(n.startswith("pick_place_") for n in train)
    assert any(n.startswith("chain1_") and n.endswith("_flip.txt") for n in train)  # chains get the copies
    seg = Segmenter.from_checkpoint(out)
    video = sorted((work / "chains" / "videos").glob("chain1_*.mp4"))[0]
    assert len(seg.segment(_features(seg, video), decoding="median").frame_labels) > 0
