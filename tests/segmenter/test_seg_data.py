"""Reading the MS-TCN layout, the synthetic writer, and bad-input errors."""

import shutil

import numpy as np
import pytest
from segtest_helpers import LABELS, TASKS, TINY

from segmenter.batching import collate, hold_out, normalise
from segmenter.data import (
    class_weights,
    feature_layout,
    feature_stats,
    load_split,
    read_bundle,
    read_mapping,
    video_stem,
)
from segmenter.synthetic import SyntheticGenerator, write_synthetic_dataset


def test_layout_and_split_reading(tiny_dataset):
    classes = read_mapping(tiny_dataset / "mapping.txt")
    assert classes == list(LABELS)
    assert feature_layout(tiny_dataset) == "single"
    sizes = {
        s: len(read_bundle(tiny_dataset / "splits" / f"{s}.split1.bundle")) for s in ("train", "val", "test")
    }
    assert sizes == {"train": 12, "val": 4, "test": 4}
    train = load_split(tiny_dataset, "train", classes)
    test_names = {video_stem(n) for n in read_bundle(tiny_dataset / "splits" / "test.split1.bundle")}
    assert not test_names & {v.name for v in train}
    for v in train:
        assert v.features.shape == (32, v.labels.shape[0])
        task = v.name.rsplit("_", 1)[0]
        runs = [classes[v.labels[0]]] + [
            classes[b] for a, b in zip(v.labels[:-1], v.labels[1:], strict=False) if a != b
        ]
        assert tuple(runs) == TASKS[task]


def test_synthetic_is_seeded_and_two_stream_matches(tmp_path):
    a, b, c = tmp_path / "a", tmp_path / "b", tmp_path / "c"
    write_synthetic_dataset(a, LABELS, TASKS, per_task=3, seed=5, config=TINY)
    write_synthetic_dataset(b, LABELS, TASKS, per_task=3, seed=5, config=TINY, two_stream=True)
    write_synthetic_dataset(c, LABELS, TASKS, per_task=3, seed=6, config=TINY)
    assert feature_layout(b) == "two_stream"
    classes = read_mapping(a / "mapping.txt")
    va, vb, vc = (load_split(r, "train", classes) for r in (a, b, c))
    for x, y in zip(va, vb, strict=True):
        np.testing.assert_array_equal(x.features, y.features)
        np.testing.assert_array_equal(x.labels, y.labels)
    assert not np.array_equal(va[0].features[:, :5], vc[0].features[:, :5])
    assert not list(a.rglob(".*"))  # no temporary files left behind


def test_synthetic_is_not_trivially_separable():
    """A nearest-class-mean classifier on single frames must fall well short of 100 %."""
    gen = SyntheticGenerator(LABELS, seed=0)
    rng = np.random.default_rng(0)
    walks = [gen.video(TASKS[t], {k: (2.0, 3.0) for k in LABELS}, rng) for t in TASKS for _ in range(4)]
    feats, labels = [w[0] for w in walks], [w[1] for w in walks]
    x = np.concatenate(feats, axis=1).T
    y = np.array([LABELS.index(n) for seq in labels for n in seq])
    half = x.shape[0] // 2
    means = np.stack([x[:half][y[:half] == c].mean(0) for c in np.unique(y[:half])])
    classes = np.unique(y[:half])
    pred = classes[np.argmin(((x[half:, None, :] - means[None]) ** 2).sum(-1), axis=1)]
    acc = (pred == y[half:]).mean()
    assert 0.2 < acc < 0.9


def test_stats_weights_batches(tiny_dataset):
    classes = read_mapping(tiny_dataset / "mapping.txt")
    videos = load_split(tiny_dataset, "train", classes)
    mean, std = feature_stats(videos)
    z = np.concatenate([normalise(v, mean, std).features for v in videos], axis=1)
    np.testing.assert_allclose(z.mean(1), 0, atol=1e-4)
    np.testing.assert_allclose(z.std(1), 1, atol=1e-3)
    w = class_weights(videos, len(classes))
    counts = np.bincount(np.concatenate([v.labels for v in videos]), minlength=len(classes))
    np.testing.assert_allclose(w * counts, (w * counts)[0], rtol=1e-5)  # inverse frequency
    x, y, m = collate(videos[:3])
    lengths = [v.labels.shape[0] for v in videos[:3]]
    assert x.shape == (3, 32, max(lengths))
    assert m.sum(dim=(1, 2)).tolist() == lengths
    assert (y[m[:, 0] == 0] == -100).all()
    sub = normalise(videos[0], mean, std, sample_rate=2)
    assert sub.labels.shape[0] == (videos[0].labels.shape[0] + 1) // 2
    kept, held = hold_out(videos, 0.25, seed=1)
    assert len(held) == 3 and len(kept) == 9
    assert not {v.name for v in kept} & {v.name for v in held}


def _copy(src, tmp_path):
    dst = tmp_path / "data"
    shutil.copytree(src, dst)
    return dst, read_mapping(dst / "mapping.txt")


def test_length_mismatch_names_the_file(tiny_dataset, tmp_path):
    root, classes = _copy(tiny_dataset, tmp_path)
    stem = video_stem(read_bundle(root / "splits" / "train.split1.bundle")[0])
    f = root / "features" / f"{stem}.npy"
    np.save(f, np.load(f)[:, :-3])
    with pytest.raises(ValueError, match=stem):
        load_split(root, "train", classes)


def test_nan_features_name_the_file(tiny_dataset, tmp_path):
    root, classes = _copy(tiny_dataset, tmp_path)
    stem = video_stem(read_bundle(root / "splits" / "val.split1.bundle")[1])
    f = root / "features" / f"{stem}.npy"
    arr = np.load(f)
    arr[3, 4] = np.nan
    np.save(f, arr)
    with pytest.raises(ValueError, match=f"{stem}.npy.*NaN"):
        load_split(root, "val", classes)


def test_empty_split_missing_files_unknown_labels(tiny_dataset, tmp_path):
    root, classes = _copy(tiny_dataset, tmp_path)
    (root / "splits" / "val.split1.bundle").write_text("\n")
    with pytest.raises(ValueError, match="val.split1.bundle is empty"):
        load_split(root, "val", classes)
    with pytest.raises(FileNotFoundError, match="split7"):
        load_split(root, "train", classes, split_id=7)
    stem = video_stem(read_bundle(root / "splits" / "test.split1.bundle")[0])
    gt = root / "groundTruth" / f"{stem}.txt"
    gt.write_text(gt.read_text().replace("reach", "jump", 1))
    with pytest.raises(ValueError, match="jump"):
        load_split(root, "test", classes)
    (root / "mapping.txt").write_text("0 a\n2 b\n")
    with pytest.raises(ValueError, match="0..C-1"):
        read_mapping(root / "mapping.txt")
    shutil.rmtree(root / "features")
    with pytest.raises(FileNotFoundError, match="features"):
        feature_layout(root)
