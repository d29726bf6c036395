"""The demonstration dataset: layout, splits, augmentation, determinism, resume, and features on top."""

from __future__ import annotations

import json

import numpy as np
import pytest

from robosubtask_cli.main import main
from robosubtask_env.demonstrator import DatasetConfig, assign_splits, generate_dataset
from robosubtask_env.demonstrator.augment import view_change
from robosubtask_env.demonstrator.dataset import AUGMENTED_SUFFIXES
from robosubtask_env.subtasks import SUBTASKS, TASK_SEQUENCES
from segmenter.data import load_split, read_bundle, read_mapping
from segmenter.extract import read_video

ARGS = ["--per-task", "3", "--tasks", "cleaning", "--width", "32", "--height", "24", "--seed", "2", "--quiet"]


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo_data")
    assert main(["generate", "--out", str(out), "--workers", "2", *ARGS]) == 0
    return out


def test_assign_splits_is_seeded_disjoint_and_sized():
    config = DatasetConfig(out="unused", per_task=10, seed=3)
    splits = assign_splits(config)
    assert splits == assign_splits(DatasetConfig(out="elsewhere", per_task=10, seed=3, workers=2))
    assert splits != assign_splits(DatasetConfig(out="unused", per_task=10, seed=4))
    for task in TASK_SEQUENCES:
        mine = [s for vid, s in splits.items() if vid.startswith(task)]
        assert (mine.count("test"), mine.count("val"), mine.count("train")) == (2, 1, 7)


def test_config_rejects_bad_values():
    with pytest.raises(ValueError, match="per_task"):
        DatasetConfig(out="x", per_task=0)
    with pytest.raises(ValueError, match="unknown tasks"):
        DatasetConfig(out="x", per_task=1, tasks=("juggling",))
    with pytest.raises(ValueError, match="fraction"):
        DatasetConfig(out="x", per_task=1, test_fraction=0.6, val_fraction=0.5)


def test_layout_mapping_and_splits(dataset):
    assert read_mapping(dataset / "mapping.txt") == list(SUBTASKS)
    bundles = {s: read_bundle(dataset / "splits" / f"{s}.split1.bundle") for s in ("train", "val", "test")}
    assert len(bundles["test"]) == 1 and len(bundles["val"]) == 1 and len(bundles["train"]) == 4
    stems = {s: {n[:-4] for n in names} for s, names in bundles.items()}
    assert not (stems["test"] & stems["train"]) and not (stems["val"] & stems["train"])
    original = [s for s in stems["train"] if not s.endswith(AUGMENTED_SUFFIXES)]
    assert len(original) == 1 and stems["train"] == {
        original[0],
        f"{original[0]}_flip",
        f"{original[0]}_bright",
        f"{original[0]}_view",
    }
    assert not any(s.endswith(AUGMENTED_SUFFIXES) for s in stems["test"] | stems["val"])
    for names in bundles.values():
        for name in names:
            stem = name[:-4]
            labels = (dataset / "groundTruth" / f"{stem}.txt").read_text().split()
            assert len(read_video(dataset / "videos" / f"{stem}.mp4")) == len(labels)
            assert set(labels) <= set(SUBTASKS)
    meta = json.loads((dataset / "meta" / f"{original[0]}.json").read_text())
    assert meta["split"] == "train" and meta["outcome"]["fraction_cleared"] >= 0.9
    assert not list(dataset.rglob(".*partial*"))


def test_flip_copy_is_the_mirror_image(dataset):
    train = [n[:-4] for n in read_bundle(dataset / "splits" / "train.split1.bundle")]
    base = next(s for s in train if not s.endswith(AUGMENTED_SUFFIXES))
    orig = read_video(dataset / "videos" / f"{base}.mp4").astype(float)
    flip = read_video(dataset / "videos" / f"{base}_flip.mp4").astype(float)
    bright = read_video(dataset / "videos" / f"{base}_bright.mp4").astype(float)
    assert np.abs(flip - orig[:, :, ::-1]).mean() < 0.3 * np.abs(flip - orig).mean()
    ratio = bright.mean() / orig.mean()
    assert abs(ratio - 1.0) > 0.02 and 0.5 < ratio < 1.5
    view = read_video(dataset / "videos" / f"{base}_view.mp4").astype(float)
    assert view.shape == orig.shape and np.abs(view - orig).mean() > 3.0


def test_view_change_is_one_seeded_similarity_transform_plus_noise():
    rng = np.random.default_rng(0)
    frames = np.zeros((3, 40, 60, 3), dtype=np.uint8)
    frames[:, 18:22, 28:32] = 255  # a bright square at the centre
    a = view_change(frames, np.random.default_rng(7))
    b = view_change(frames, np.random.default_rng(7))
    assert a.shape == frames.shape and a.dtype == np.uint8 and np.array_equal(a, b)
    # Noise only, no geometry: the square stays where it was in every frame.
    still = view_change(frames, rng, zoom=(1.0, 1.0), roll_deg=0.0, shift_px=0.0, noise=2.0)
    assert np.abs(still.astype(float) - frames).mean() < 2.5
    # A pure shift moves the square by the same amount in every frame (one transform per clip).
    moved = view_change(frames, rng, zoom=(1.0, 1.0), roll_deg=0.0, shift_px=8.0, noise=0.0)
    centres = [np.argwhere(f[..., 0] > 128).mean(axis=0) for f in moved]
    assert np.allclose(centres[0], centres[1]) and np.allclose(centres[0], centres[2])
    assert np.linalg.norm(centres[0] - np.array([19.5, 29.5])) > 0.5
    with pytest.raises(ValueError, match="uint8"):
        view_change(frames.astype(float), rng)
    with pytest.raises(ValueError, match="zoom"):
        view_change(frames, rng, zoom=(1.2, 1.1))


def test_resume_renders_only_what_is_missing_and_identically(dataset):
    victim = "cleaning_0001"
    gt = dataset / "groundTruth" / f"{victim}.txt"
    before = gt.read_text()
    gt.unlink()
    config = DatasetConfig(out=dataset, per_task=3, seed=2, tasks=("cleaning",), width=32, height=24)
    report = generate_dataset(config, progress=False)
    assert report.rendered == [victim] and len(report.skipped) == 2
    assert gt.read_text() == before
    with pytest.raises(ValueError, match="other settings"):
        generate_dataset(DatasetConfig(out=dataset, per_task=3, seed=9, tasks=("cleaning",)), progress=False)


def test_features_command_feeds_the_segmenter_loader(dataset):
    assert main(["features", "--data", str(dataset), "--extractor", "grid", "--stride", "2", "--quiet"]) == 0
    out = dataset / "stride2"
    classes = read_mapping(out / "mapping.txt")
    videos = load_split(out, "train", classes) + load_split(out, "test", classes)
    assert len(videos) == 5  # 1 train demonstration x (original + 3 copies) + 1 test
    for v in videos:
        assert v.features.shape[0] == 1536 and v.features.shape[1] == len(v.labels)
        assert np.isfinite(v.features).all()


def test_speed_copy_is_the_training_video_replayed_with_its_labels(dataset, tmp_path):
    out = tmp_path / "speed"
    assert main(["generate", "--out", str(out), "--speed-copy", "0.6", "1.7", *ARGS]) == 0
    train = [n[:-4] for n in read_bundle(out / "splits" / "train.split1.bundle")]
    base = next(s for s in train if not s.endswith(AUGMENTED_SUFFIXES))
    assert set(train) == {base, *(f"{base}{suffix}" for suffix in AUGMENTED_SUFFIXES)}
    factor = json.loads((out / "meta" / f"{base}.json").read_text())["speed_copy_factor"]
    assert 0.6 <= factor <= 1.7 and abs(factor - 1.0) > 1e-3
    labels = (out / "groundTruth" / f"{base}.txt").read_text().split()
    fast = (out / "groundTruth" / f"{base}_speed.txt").read_text().split()
    assert len(read_video(out / "videos" / f"{base}_speed.mp4")) == len(fast) == round(len(labels) / factor)
    for name in set(labels):  # every sub-task is still there, each about factor times shorter
        assert abs(fast.count(name) - labels.count(name) / factor) <= 2 + 0.02 * labels.count(name)
    # the other copies and the held-out splits are those of the same dataset without speed copies
    for name in (base, f"{base}_view", f"{base}_bright"):
        assert (out / "groundTruth" / f"{name}.txt").read_text() == (
            dataset / "groundTruth" / f"{name}.txt"
        ).read_text()
        assert np.array_equal(
            read_video(out / "videos" / f"{name}.mp4"), read_video(dataset / "videos" / f"{name}.mp4")
        )
    assert read_bundle(out / "splits" / "test.split1.bundle") == read_bundle(
        dataset / "splits" / "test.split1.bundle"
    )
    with pytest.raises(
        ValueError, match="other settings"
    ):  # a folder made without speed copies is not reused
        generate_dataset(
            DatasetConfig(
                out=dataset,
                per_task=3,
                seed=2,
                tasks=("cleaning",),
                width=32,
                height=24,
                speed_copy=(0.6, 1.7),
            ),
            progress=False,
        )
    with pytest.raises(ValueError, match="speed_copy"):
        DatasetConfig(out="x", per_task=1, speed_copy=(1.5, 0.8))
