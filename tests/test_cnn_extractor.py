"""The cnn extractor: a trained frame encoder's embedding + the grid flow stream; its training and weights."""

from __future__ import annotations

import socket
from pathlib import Path

import numpy as np
import pytest
import torch

from robosubtask_env.demonstrator.video_writer import write_video
from segmenter.extract.augment import augment
from segmenter.extract.cnn import CnnExtractor
from segmenter.extract.default import GridExtractor
from segmenter.extract.encoder import (
    INPUT_HEIGHT,
    INPUT_WIDTH,
    FrameEncoder,
    load_encoder,
    resize_frames,
    save_encoder,
)
from segmenter.extract.encoder_train import STORE_HEIGHT, STORE_WIDTH, EncoderConfig, train_encoder
from segmenter.extract.pipeline import EXTRACTORS, dataset_extractor, extract_dataset, get_extractor
from segmenter.shipped import DEFAULT_ENCODER


def _frames(n: int, seed: int = 0, h: int = 60, w: int = 80) -> np.ndarray:
    rng = np.random.default_rng(seed)
    frames = np.repeat(rng.integers(40, 200, (1, h, w, 3), dtype=np.uint8), n, axis=0)
    for t in range(n):  # a bright square moving right: something for the flow to see
        frames[t, 20:36, 4 + 3 * t : 20 + 3 * t] = 250
    return frames


@pytest.fixture()
def random_encoder(tmp_path):
    torch.manual_seed(0)
    path = tmp_path / "enc.pt"
    save_encoder(path, FrameEncoder(num_classes=3).eval(), {"note": "random weights"})
    return path


def test_shapes_and_the_flow_stream_is_the_grid_extractors(random_encoder):
    frames = _frames(9)
    ext = CnnExtractor(random_encoder)
    app, flow = ext(frames)
    assert app.shape == (768, 9) and flow.shape == (768, 9) and app.dtype == np.float32
    assert ext.dims == (768, 768)
    assert np.allclose(flow, GridExtractor()(frames)[1], atol=1e-5)
    assert np.isfinite(app).all() and app.std(axis=1).max() > 0  # the embedding follows the moving square


def test_same_frames_same_features_across_instances(random_encoder):
    frames = _frames(5, seed=3)
    first = CnnExtractor(random_encoder).embed(frames)
    again = CnnExtractor(random_encoder).embed(frames)
    assert np.array_equal(first, again)
    single = CnnExtractor(random_encoder).embed(frames[2:3])
    assert np.allclose(single[:, 0], first[:, 2], atol=1e-5)  # a frame's embedding ignores its batch
    before = torch.get_num_threads()
    torch.set_num_threads(2)
    try:
        assert np.allclose(CnnExtractor(random_encoder, threads=1).embed(frames), first, atol=1e-5)
        assert torch.get_num_threads() == 2  # the extractor's thread setting does not leak to the caller
    finally:
        torch.set_num_threads(before)


@pytest.mark.parametrize(
    "bad",
    [
        np.zeros((0, 60, 80, 3), np.uint8),
        np.zeros((4, 60, 80), np.uint8),
        np.zeros((2, 60, 80, 3), np.float32),
    ],
    ids=["empty", "no-channels", "float"],
)
def test_bad_frames_are_a_clear_error(random_encoder, bad):
    with pytest.raises(ValueError, match=r"non-empty \(T, H, W, 3\) uint8"):
        CnnExtractor(random_encoder)(bad)


def test_bad_weights_files_are_clear_errors(tmp_path):
    with pytest.raises(FileNotFoundError, match="frame encoder weights not found"):
        CnnExtractor(tmp_path / "missing.pt")
    junk = tmp_path / "junk.pt"
    junk.write_bytes(b"not torch")
    with pytest.raises(ValueError, match="not a frame encoder file"):
        CnnExtractor(junk)
    other = tmp_path / "other.pt"
    torch.save({"format": "something-else"}, other)
    with pytest.raises(ValueError, match="not a frame encoder file"):
        load_encoder(other)


def test_the_shipped_encoder_loads_offline(monkeypatch):
    def no_network(*args, **kwargs):
        raise AssertionError("the shipped encoder tried to open a socket")

    monkeypatch.setattr(socket, "socket", no_network)
    assert DEFAULT_ENCODER.is_file() and DEFAULT_ENCODER.stat().st_size < 3_000_000
    ext = CnnExtractor()
    assert ext.info["classes"] and ext.info["history"]
    app, flow = ext(_frames(3, h=120, w=160))
    assert app.shape == (768, 3) and np.isfinite(app).all()


def test_resize_and_augment_give_encoder_inputs_deterministically():
    assert resize_frames(_frames(2, h=120, w=160)).shape == (2, 3, INPUT_HEIGHT, INPUT_WIDTH)
    stored = torch.from_numpy(resize_frames(_frames(6, h=120, w=160)))
    stored = torch.nn.functional.interpolate(stored.float(), size=(STORE_HEIGHT, STORE_WIDTH)).byte()
    a = augment(stored, torch.Generator().manual_seed(4))
    b = augment(stored, torch.Generator().manual_seed(4))
    c = augment(stored, torch.Generator().manual_seed(5))
    assert a.shape == (6, 3, INPUT_HEIGHT, INPUT_WIDTH) and torch.equal(a, b) and not torch.equal(a, c)
    cluttered = augment(stored, torch.Generator().manual_seed(4), clutter=3)
    assert torch.equal(cluttered, augment(stored, torch.Generator().manual_seed(4), clutter=3))
    assert not torch.equal(cluttered, a)


def test_training_is_seeded_and_learns_two_easy_classes():
    rng = np.random.default_rng(0)
    frames = rng.integers(0, 60, (64, 3, STORE_HEIGHT, STORE_WIDTH), dtype=np.uint8)
    labels = np.arange(64) % 2
    frames[labels == 1, :, 15:45, 20:60] = 230  # class 1: a big bright block that survives the augmentation
    config = EncoderConfig(epochs=6, batch_size=16, lr=3e-3, seed=1)
    torch.set_num_threads(1)
    model_a, info = train_encoder(frames, labels, 2, config, log=lambda _: None)
    model_b, _ = train_encoder(frames, labels, 2, config, log=lambda _: None)
    for pa, pb in zip(model_a.state_dict().values(), model_b.state_dict().values(), strict=True):
        assert torch.equal(pa, pb)
    assert info["history"][-1]["train_aug_acc"] > 80
    with pytest.raises(ValueError, match="labels must lie in"):
        train_encoder(frames, labels + 1, 2, config, log=lambda _: None)


def _tiny_dataset(root: Path) -> None:
    (root / "videos").mkdir(parents=True)
    (root / "groundTruth").mkdir()
    (root / "mapping.txt").write_text("0 reach\n1 pick\n")
    for i, n in enumerate((8, 6)):
        write_video(root / "videos" / f"v{i}.mp4", _frames(n, seed=i))
        (root / "groundTruth" / f"v{i}.txt").write_text("reach\n" * (n // 2) + "pick\n" * (n - n // 2))


def test_the_features_pipeline_knows_cnn_and_keeps_extractors_apart(random_encoder, tmp_path):
    assert "cnn" in EXTRACTORS and isinstance(get_extractor("cnn", weights=random_encoder), CnnExtractor)
    root = tmp_path / "data"
    _tiny_dataset(root)
    extract_dataset(root, extractor="grid", progress=False)  # grid features in the folder itself
    out = tmp_path / "cnn"
    report = extract_dataset(root, extractor="cnn", out=out, progress=False, weights=random_encoder)
    assert sorted(report.written) == ["v0", "v1"] and dataset_extractor(out) == "cnn"
    both = np.load(out / "features" / "v0.npy")
    assert both.shape == (1536, 8)
    assert np.allclose(both[768:], np.load(root / "features_flow" / "v0.npy"), atol=1e-5)  # same flow stream
    with pytest.raises(ValueError, match="'grid' features.*not 'cnn'"):
        extract_dataset(root, extractor="cnn", progress=False, weights=random_encoder)  # would skip them all
