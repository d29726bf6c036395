"""Feature extraction: video reading, optical flow, the grid extractor, I3D, and the dataset pipeline."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from robosubtask_env.demonstrator.video_writer import write_video
from segmenter.data import load_split, read_mapping
from segmenter.extract import (
    FlowEstimator,
    GridExtractor,
    available_methods,
    extract_dataset,
    pool_windows,
    read_video,
    window_labels,
)


def _texture(h: int, w: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    base = rng.random((h // 4, w // 4))
    import cv2

    return (cv2.resize(base, (w, h), interpolation=cv2.INTER_CUBIC).clip(0, 1) * 255).astype(np.uint8)


def _moving_square(n: int, h: int = 48, w: int = 64, step: int = 2) -> np.ndarray:
    """A textured background with a bright textured square moving right by ``step`` px per frame."""
    frames = np.repeat(_texture(h, w)[None, :, :, None], n, axis=0).repeat(3, axis=3)
    patch = _texture(16, 16, seed=1)
    for t in range(n):
        x = 4 + step * t
        frames[t, 16:32, x : x + 16] = np.clip(patch[..., None].astype(int) + 60, 0, 255)
    return frames


@pytest.mark.parametrize("method", [m for m in available_methods() if m != "tvl1"])
def test_flow_recovers_a_uniform_shift(method):
    img = _texture(60, 80)
    shifted = np.roll(img, 2, axis=1)
    flow = FlowEstimator(method).pair(img, shifted)
    centre = flow[10:-10, 10:-10]
    assert np.median(centre[..., 0]) == pytest.approx(2.0, abs=0.3)
    assert abs(np.median(centre[..., 1])) < 0.3


@pytest.mark.parametrize("method", ["dis", "farneback"])
def test_a_clips_flow_does_not_depend_on_the_clip_before(method):
    # OpenCV's DIS keeps state between calls: a reused engine changed the first pair of the next clip by
    # 1.4 px, so a video's features depended on the video a worker had processed before it.
    clip = np.stack([np.roll(_texture(60, 80), 2 * t, axis=1) for t in range(4)])
    clip = np.repeat(clip[..., None], 3, axis=-1)
    other = np.repeat(np.repeat(_texture(60, 80, seed=5)[None, ..., None], 4, axis=0), 3, axis=-1)
    other[1:, 10:30, 10:40] = 250
    fresh = FlowEstimator(method).clip(clip)
    reused = FlowEstimator(method)
    reused.clip(other)
    np.testing.assert_allclose(reused.clip(clip), fresh, atol=1e-4)  # OpenCV threads: last-bit noise only
    grid = GridExtractor()
    first = grid(clip)[1]
    grid(other)
    np.testing.assert_allclose(grid(clip)[1], first, atol=1e-4)


def test_flow_method_errors():
    with pytest.raises(ValueError, match="unknown flow method"):
        FlowEstimator("magic")
    with pytest.raises(ValueError, match="non-empty"):
        FlowEstimator().clip(np.zeros((0, 4, 4, 3), np.uint8))


def test_grid_features_shape_and_motion_where_the_square_moves():
    frames = _moving_square(12)
    ext = GridExtractor(grid=8)
    rgb, flow = ext(frames)
    assert rgb.shape == (192, 12) and flow.shape == (192, 12) and rgb.dtype == np.float32
    assert 0.0 <= rgb.min() and rgb.max() <= 1.0
    cells = flow.T.reshape(12, 8, 8, 3)
    mag = cells[..., 2].mean(axis=0)
    row = slice(2, 4)  # rows 16-32 px of 48 -> cells 2..3 of 8
    assert mag[row].max() > 4 * mag[6:].max()
    assert cells[..., 0][:, row].mean() > 0  # moving right
    again = ext(frames)
    assert np.array_equal(again[0], rgb) and np.allclose(again[1], flow, atol=1e-5)  # DIS: float noise only


def test_pooling_and_majority_vote_per_window():
    feats = np.arange(10, dtype=np.float32)[None].repeat(2, 0)
    pooled = pool_windows(feats, 4)
    assert pooled.shape == (2, 3) and np.allclose(pooled[0], [1.5, 5.5, 8.5])
    labels = ["reach"] * 3 + ["pick"] * 5 + ["move"] * 2
    assert window_labels(labels, 4) == ["reach", "pick", "move"]
    assert window_labels(["a", "b", "b", "a"], 4) == ["a"]  # a tie goes to the label seen first
    assert window_labels(labels, 1) == labels
    with pytest.raises(ValueError):
        pool_windows(feats, 0)


def test_read_video_round_trip_and_errors(tmp_path):
    frames = _moving_square(9)
    path = tmp_path / "v.mp4"
    write_video(path, frames)
    back = read_video(path)
    assert back.shape == frames.shape
    assert np.abs(back.astype(int) - frames.astype(int)).mean() < 12
    assert not list(tmp_path.glob(".*partial*"))
    with pytest.raises(FileNotFoundError):
        read_video(tmp_path / "missing.mp4")
    (tmp_path / "empty.mp4").write_bytes(b"")
    with pytest.raises(ValueError):
        read_video(tmp_path / "empty.mp4")
    (tmp_path / "junk.mp4").write_bytes(b"not a video at all" * 10)
    with pytest.raises(ValueError):
        read_video(tmp_path / "junk.mp4")
    with pytest.raises(ValueError, match="even"):
        write_video(tmp_path / "odd.mp4", np.zeros((2, 5, 6, 3), np.uint8))


def _tiny_dataset(root: Path, lengths=(20, 13)) -> None:
    (root / "videos").mkdir(parents=True)
    (root / "groundTruth").mkdir()
    (root / "splits").mkdir()
    (root / "mapping.txt").write_text("0 reach\n1 pick\n2 move\n")
    names = []
    for i, n in enumerate(lengths):
        write_video(root / "videos" / f"v{i}.mp4", _moving_square(n, step=1))
        labels = ["reach"] * (n // 2) + ["pick"] * (n - n // 2 - 3) + ["move"] * 3
        (root / "groundTruth" / f"v{i}.txt").write_text("\n".join(labels) + "\n")
        names.append(f"v{i}.txt")
    (root / "splits" / "train.split1.bundle").write_text("\n".join(names) + "\n")


def test_extract_dataset_layouts_strides_and_resume(tmp_path):
    root = tmp_path / "data"
    _tiny_dataset(root)
    report = extract_dataset(root, extractor="grid", progress=False)
    assert sorted(report.written) == ["v0", "v1"]
    rgb = np.load(root / "features_rgb" / "v0.npy")
    flow = np.load(root / "features_flow" / "v0.npy")
    both = np.load(root / "features" / "v0.npy")
    assert rgb.shape == (768, 20) and flow.shape == (768, 20)
    assert np.array_equal(both, np.concatenate([rgb, flow]))
    videos = load_split(root, "train", read_mapping(root / "mapping.txt"))
    assert [v.features.shape for v in videos] == [(1536, 20), (1536, 13)]
    assert extract_dataset(root, extractor="grid", progress=False).skipped == ["v0", "v1"]

    strided = extract_dataset(root, extractor="grid", stride=4, progress=False)
    out = root / "stride4"
    assert strided.out == out
    assert np.load(out / "features" / "v1.npy").shape == (1536, 4)
    labels = (out / "groundTruth" / "v1.txt").read_text().split()
    assert labels == window_labels((root / "groundTruth" / "v1.txt").read_text().split(), 4)
    videos = load_split(out, "train", read_mapping(out / "mapping.txt"))
    assert [len(v.labels) for v in videos] == [5, 4]
    assert not list(root.rglob(".*partial*"))


def test_extract_dataset_rejects_bad_input_without_partial_files(tmp_path):
    root = tmp_path / "data"
    _tiny_dataset(root)
    (root / "groundTruth" / "v1.txt").write_text("reach\n" * 5)
    with pytest.raises(ValueError, match="v1.mp4: 13 frames but its ground truth has 5 labels"):
        extract_dataset(root, extractor="grid", progress=False, overwrite=True)
    assert not list(root.rglob(".*partial*"))
    assert not (root / "features" / "v1.npy").exists()
    (root / "groundTruth" / "v1.txt").unlink()
    with pytest.raises(FileNotFoundError, match="v1.txt"):
        extract_dataset(root, extractor="grid", progress=False)
    (root / "videos" / "v0.mp4").write_bytes(b"")
    with pytest.raises(ValueError, match="v0.mp4"):
        extract_dataset(root, extractor="grid", progress=False, overwrite=True)
    with pytest.raises(FileNotFoundError, match="videos"):
        extract_dataset(tmp_path / "nowhere", progress=False)
    with pytest.raises(ValueError, match="unknown feature extractor"):
        extract_dataset(root, extractor="clip", progress=False)


def test_i3d_architecture_names_shapes_and_weight_loading(tmp_path):
    torch = pytest.importorskip("torch")
    from segmenter.extract.i3d import I3DExtractor, InceptionI3d, load_i3d

    torch.manual_seed(0)
    net = InceptionI3d(3).eval()
    keys = net.state_dict().keys()
    for name in ("Conv3d_1a_7x7.conv3d.weight", "Conv3d_2c_3x3.bn.running_var", "Mixed_4f.b1b.conv3d.weight",
                 "Mixed_5c.b3b.bn.bias", "logits.conv3d.bias"):  # fmt: skip
        assert name in keys
    assert net.Conv3d_1a_7x7.conv3d.weight.shape == (64, 3, 7, 7, 7)
    clip = torch.rand(1, 3, 16, 32, 32) * 2 - 1
    with torch.inference_mode():
        feat = net.extract_features(clip)
        logits = net(clip)
    assert feat.shape == (1, 1024, 2)  # temporal stride 8
    assert logits.shape == (1, 400, 2)
    path = tmp_path / "rgb.pt"
    torch.save(net.state_dict(), path)
    loaded = load_i3d(path, 3)
    with torch.inference_mode():
        assert torch.allclose(loaded.extract_features(clip), feat)
    with pytest.raises(ValueError, match="InceptionI3d"):
        load_i3d(path, 2)  # RGB weights do not fit the flow stream's first convolution
    torch.save({"foo.weight": torch.zeros(3)}, tmp_path / "other.pt")
    with pytest.raises(ValueError, match="not an InceptionI3d"):
        load_i3d(tmp_path / "other.pt", 3)
    with pytest.raises(FileNotFoundError):
        load_i3d(tmp_path / "none.pt", 3)
    with pytest.raises(ValueError, match="weight files"):
        I3DExtractor()


def test_i3d_extractor_two_streams_at_frame_rate():
    pytest.importorskip("torch")
    from segmenter.extract.i3d import I3DExtractor

    ext = I3DExtractor(allow_random=True, size=32, chunk=16)
    rgb, flow = ext(_moving_square(20))
    assert rgb.shape == (1024, 20) and flow.shape == (1024, 20)
    assert np.allclose(rgb[:, 0], rgb[:, 7]) and not np.allclose(rgb[:, 7], rgb[:, 8])
    assert np.isfinite(flow).all()


def test_layers_stay_apart():
    """segmenter.extract never pulls in MuJoCo or the world; the demonstrator never pulls in torch."""
    import subprocess
    import sys

    check_extract = "import sys, segmenter.extract.i3d; assert 'mujoco' not in sys.modules, 'mujoco'"
    check_demo = "import sys, robosubtask_env.demonstrator; assert 'torch' not in sys.modules, 'torch'"
    for snippet in (check_extract, check_demo):
        subprocess.run([sys.executable, "-c", snippet], check=True)


def test_bench_features_command_prints_and_writes_json(tmp_path, capsys):
    import json

    from robosubtask_cli.main import main

    root = tmp_path / "data"
    _tiny_dataset(root)
    out = tmp_path / "bench.json"
    assert (
        main(["bench-features", "--data", str(root), "--frames", "30", "--repeats", "1", "--json", str(out)])
        == 0
    )
    rows = json.loads(out.read_text())["rows"]
    assert rows[0]["extractor"] == "grid" and rows[0]["frames"] == 30 and rows[0]["total_s"] > 0
    assert "grid" in capsys.readouterr().out
