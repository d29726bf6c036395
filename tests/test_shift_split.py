"""Distribution-shifted held-out splits: the per-video transforms and ``robosubtask shift-split``."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from robosubtask_cli.main import main
from robosubtask_cli.shift_commands import ShiftConfig, shift_clip
from robosubtask_env.demonstrator.augment import occlude, time_warp
from robosubtask_env.demonstrator.video_writer import write_video
from segmenter.data import load_split, read_bundle, read_mapping
from segmenter.extract import read_video


def test_time_warp_resamples_frames_and_labels_together():
    frames = np.arange(10, dtype=np.uint8)[:, None, None, None] * np.ones((1, 2, 2, 3), dtype=np.uint8)
    labels = ["reach"] * 4 + ["pick"] * 6
    fast, fast_labels = time_warp(frames, labels, 2.0)
    assert len(fast) == len(fast_labels) == 5
    assert [int(f[0, 0, 0]) for f in fast] == [0, 2, 4, 6, 8]
    assert fast_labels == ["reach", "reach", "pick", "pick", "pick"]
    slow, slow_labels = time_warp(frames, labels, 0.5)
    assert len(slow) == 20 and [int(f[0, 0, 0]) for f in slow[:4]] == [0, 0, 1, 1]
    assert slow_labels.count("reach") == 8
    with pytest.raises(ValueError, match="positive"):
        time_warp(frames, labels, 0.0)
    with pytest.raises(ValueError, match="labels"):
        time_warp(frames, labels[:-1], 1.0)


def test_occluder_is_one_static_box_of_the_requested_area():
    frames = np.full((4, 40, 60, 3), 255, dtype=np.uint8)
    out = occlude(frames, np.random.default_rng(3), 0.1)
    covered = (out[..., 0] != 255).mean(axis=(1, 2))
    assert np.allclose(covered, covered[0]) and 0.07 < covered[0] < 0.13
    assert np.array_equal(out[0], out[3]) and (frames == 255).all()  # input untouched
    assert np.array_equal(occlude(frames, np.random.default_rng(3), 0.0), frames)
    with pytest.raises(ValueError, match="occluder"):
        occlude(frames, np.random.default_rng(0), 0.8)


def test_shift_clip_changes_the_view_and_the_length():
    rng = np.random.default_rng(0)
    frames = rng.integers(0, 255, size=(30, 24, 32, 3), dtype=np.uint8)
    labels = ["reach"] * 10 + ["wipe"] * 20
    out, out_labels = shift_clip(frames, labels, np.random.default_rng(5), ShiftConfig(speed=(1.3, 1.3)))
    assert len(out) == len(out_labels) == round(30 / 1.3) and out.shape[1:] == frames.shape[1:]
    again, _ = shift_clip(frames, labels, np.random.default_rng(5), ShiftConfig(speed=(1.3, 1.3)))
    assert np.array_equal(out, again)
    with pytest.raises(ValueError, match="speed"):
        ShiftConfig(speed=(1.2, 0.9))


@pytest.fixture()
def tiny_dataset(tmp_path):
    """Two test videos of moving squares with labels, in the generator's layout."""
    root = tmp_path / "data"
    for sub in ("videos", "groundTruth", "splits"):
        (root / sub).mkdir(parents=True)
    (root / "mapping.txt").write_text("0 reach\n1 wipe\n")
    for k in range(2):
        frames = np.zeros((24, 24, 32, 3), dtype=np.uint8)
        for t in range(24):
            frames[t, 8:14, t : t + 6] = 200 + 20 * k
        write_video(root / "videos" / f"v{k}.mp4", frames)
        (root / "groundTruth" / f"v{k}.txt").write_text("\n".join(["reach"] * 10 + ["wipe"] * 14) + "\n")
    (root / "splits" / "test.split1.bundle").write_text("v0.txt\nv1.txt\n")
    return root


def test_shift_split_command_writes_a_scorable_split(tiny_dataset, capsys):
    root = tiny_dataset
    argv = ["shift-split", "--data", str(root), "--name", "test_hard", "--seed", "1"]
    assert main(argv) == 0
    assert json.loads(capsys.readouterr().out)["videos"] == 2
    assert read_bundle(root / "splits" / "test_hard.split1.bundle") == [
        "v0_test_hard.txt",
        "v1_test_hard.txt",
    ]
    first = {}
    for k in range(2):
        labels = (root / "groundTruth" / f"v{k}_test_hard.txt").read_text().split()
        video = read_video(root / "videos" / f"v{k}_test_hard.mp4")
        assert len(video) == len(labels) and labels[0] == "reach" and labels[-1] == "wipe"
        assert np.abs(video.astype(float) - read_video(root / "videos" / f"v{k}.mp4")[0]).mean() > 1.0
        first[k] = labels
    assert first[0] != first[1] or len(first[0]) != 24  # per-video draws
    # Rerunning keeps what exists; a new seed in a fresh folder gives other videos.
    stamp = (root / "videos" / "v0_test_hard.mp4").stat().st_mtime_ns
    assert main(argv) == 0
    assert (root / "videos" / "v0_test_hard.mp4").stat().st_mtime_ns == stamp
    assert not list(root.rglob(".*partial*"))
    assert main(["features", "--data", str(root), "--quiet"]) == 0
    videos = load_split(root, "test_hard", read_mapping(root / "mapping.txt"))
    assert [v.features.shape[1] for v in videos] == [len(first[0]), len(first[1])]


def test_shift_split_rejects_bad_names_and_missing_splits(tiny_dataset, capsys):
    assert main(["shift-split", "--data", str(tiny_dataset), "--name", "test"]) == 2
    assert main(["shift-split", "--data", str(tiny_dataset), "--name", "a/b"]) == 2
    assert main(["shift-split", "--data", str(tiny_dataset), "--split", "val"]) == 2
    err = capsys.readouterr().err
    assert "plain word" in err and "val.split1.bundle" in err


def test_shift_split_is_deterministic_for_a_seed(tiny_dataset, tmp_path):
    twin = tmp_path / "twin"
    shutil.copytree(tiny_dataset, twin)
    other = tmp_path / "other"
    shutil.copytree(tiny_dataset, other)
    for root, seed in ((tiny_dataset, "4"), (twin, "4"), (other, "5")):
        assert main(["shift-split", "--data", str(root), "--seed", seed]) == 0
    for k in range(2):
        a, b, c = (read_video(r / "videos" / f"v{k}_test_shift.mp4") for r in (tiny_dataset, twin, other))
        assert np.array_equal(a, b)
        assert a.shape != c.shape or not np.array_equal(a, c)
        truth = f"groundTruth/v{k}_test_shift.txt"
        assert (tiny_dataset / truth).read_text() == (twin / truth).read_text()
