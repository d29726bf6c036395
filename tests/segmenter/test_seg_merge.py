"""Training on single tasks and chains together: merged dataset folders and batches of similar lengths."""

import json
import shutil

import numpy as np
import pytest
from segtest_helpers import LABELS, TASKS, TINY

from segmenter.batching import LENGTH_POOL, batches
from segmenter.data import Video, load_split, read_bundle, read_mapping
from segmenter.merge import merge_datasets
from segmenter.synthetic import write_synthetic_dataset
from segmenter.train import TrainConfig


def _dataset(root, seed, prefix):
    """A tiny synthetic feature dataset whose video ids start with ``prefix`` (and a features.json)."""
    write_synthetic_dataset(root, LABELS, TASKS, per_task=3, seed=seed, config=TINY)
    for folder in ("features", "groundTruth"):
        for path in sorted((root / folder).iterdir()):
            path.rename(path.with_name(prefix + path.name))
    for bundle in (root / "splits").glob("*.bundle"):
        bundle.write_text("".join(f"{prefix}{line}\n" for line in bundle.read_text().split()))
    (root / "features.json").write_text(json.dumps({"extractor": "hand", "stride": 1}) + "\n")
    return root


def test_merge_joins_every_split_and_keeps_features_and_labels(tmp_path):
    a = _dataset(tmp_path / "a", 1, "")
    b = _dataset(tmp_path / "b", 2, "chain_")
    sizes = merge_datasets([a, b], tmp_path / "m")
    m = tmp_path / "m"
    classes = read_mapping(m / "mapping.txt")
    assert (
        classes == list(LABELS) and (m / "features.json").read_bytes() == (a / "features.json").read_bytes()
    )
    for split in ("train", "val", "test"):
        names = read_bundle(m / "splits" / f"{split}.split1.bundle")
        parts = [read_bundle(src / "splits" / f"{split}.split1.bundle") for src in (a, b)]
        assert names == parts[0] + parts[1] and sizes[f"{split}.split1"] == len(names)
    merged = {v.name: v for v in load_split(m, "train", classes)}
    for src in (a, b):
        for v in load_split(src, "train", classes):
            np.testing.assert_array_equal(merged[v.name].features, v.features)
            np.testing.assert_array_equal(merged[v.name].labels, v.labels)
    assert len(merged) == sum(len(load_split(s, "train", classes)) for s in (a, b))
    assert merge_datasets([a, b], m) == sizes  # rerunning rewrites the same folder


def test_merge_refuses_what_cannot_be_joined(tmp_path):
    a = _dataset(tmp_path / "a", 1, "")
    with pytest.raises(ValueError, match="at least two"):
        merge_datasets([a], tmp_path / "m")
    with pytest.raises(ValueError, match="must not be one of the sources"):
        merge_datasets([a, tmp_path / "a"], a)
    with pytest.raises(ValueError, match="is in both"):
        merge_datasets([a, _dataset(tmp_path / "same", 2, "")], tmp_path / "m")
    other = _dataset(tmp_path / "other", 2, "o_")
    (other / "features.json").write_text(json.dumps({"extractor": "grid", "stride": 1}) + "\n")
    with pytest.raises(ValueError, match="features.json differs"):
        merge_datasets([a, other], tmp_path / "m")
    bare = tmp_path / "bare"
    shutil.copytree(a, bare)
    (bare / "features.json").unlink()
    with pytest.raises(FileNotFoundError, match="no features.json"):
        merge_datasets([a, bare], tmp_path / "m")


def _videos(lengths):
    return [
        Video(f"v{i}", np.zeros((2, t), np.float32), np.zeros(t, np.int64)) for i, t in enumerate(lengths)
    ]


def test_length_batches_pad_less_and_still_cover_every_video_once():
    rng = np.random.default_rng(0)
    lengths = rng.choice([100, 120, 140, 450, 500], size=8 * LENGTH_POOL * 3)  # singles and 4-task chains
    videos = _videos(lengths)

    def padded(groups):
        return sum(len(g) * max(v.features.shape[1] for v in g) for g in groups)

    plain = list(batches(videos, 8, np.random.default_rng(5)))
    by_len = list(batches(videos, 8, np.random.default_rng(5), by_length=True))
    assert sorted(v.name for g in by_len for v in g) == sorted(v.name for v in videos)
    assert all(1 <= len(g) <= 8 for g in by_len)
    assert padded(by_len) < 0.8 * padded(plain)  # random batches pad most singles to a chain's length
    again = list(batches(videos, 8, np.random.default_rng(5), by_length=True))
    assert [[v.name for v in g] for g in again] == [[v.name for v in g] for g in by_len]  # seeded
    other = list(batches(videos, 8, np.random.default_rng(6), by_length=True))
    assert [[v.name for v in g] for g in other] != [[v.name for v in g] for g in by_len]
    in_order = list(batches(videos, 8, None, by_length=True))  # validation: in order, as before
    assert [v.name for g in in_order for v in g] == [v.name for v in videos]
    assert TrainConfig().length_batches is False  # single-task recipes train as before
