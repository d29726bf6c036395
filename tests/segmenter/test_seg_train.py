"""Training on a tiny synthetic set: determinism, learning, best-F1 selection, checkpoints, inference."""

import dataclasses

import numpy as np
import pytest
import torch
from segtest_helpers import TASKS

from segmenter.batching import Z_CLIP, standardise
from segmenter.checkpoint import load_checkpoint, save_checkpoint
from segmenter.data import load_split, read_mapping
from segmenter.grammar import transition_mask_from_sequences
from segmenter.inference import Segmenter
from segmenter.losses import LOSS_PRESETS
from segmenter.metrics import evaluate
from segmenter.models import ModelConfig
from segmenter.postprocess import collapse_repetitions, median_filter_labels
from segmenter.train import TrainConfig, lr_factor, selection_key, train_segmenter

CFG = TrainConfig(epochs=12, batch_size=4, lr=5e-3, warmup_epochs=2, patience=100, progress=False)


@pytest.fixture(scope="module")
def splits(tiny_dataset):
    classes = read_mapping(tiny_dataset / "mapping.txt")
    train, val, test = (load_split(tiny_dataset, s, classes) for s in ("train", "val", "test"))
    return classes, train, val, test


def _train(splits, name="robosubtasknet", seed=0, **kw):
    classes, train, val, _ = splits
    mc = ModelConfig.defaults(name, 32, len(classes), stages=2, layers=4, channels=16, pg_layers=4)
    mask = transition_mask_from_sequences(classes, TASKS.values())
    cfg = dataclasses.replace(CFG, seed=seed, **kw)
    return train_segmenter(train, val, classes, mc, LOSS_PRESETS["full"], mask, cfg)


@pytest.fixture(scope="module")
def trained(splits):
    return _train(splits)


def test_lr_schedule():
    f = [lr_factor(s, 4, 20) for s in range(20)]
    assert f[:4] == [0.25, 0.5, 0.75, 1.0]
    assert all(a >= b for a, b in zip(f[3:], f[4:], strict=False))
    assert lr_factor(20, 4, 20) == pytest.approx(0.0)


def test_selection_key_breaks_f1_ties_by_edit_then_acc():
    rows = [
        {"F1@50": 100.0, "Edit": 99.0, "Acc": 97.0},
        {"F1@50": 100.0, "Edit": 100.0, "Acc": 91.0},
        {"F1@50": 100.0, "Edit": 100.0, "Acc": 95.0},
        {"F1@50": 98.0, "Edit": 100.0, "Acc": 99.0},
    ]
    assert max(rows, key=selection_key) is rows[2]


def test_training_learns_and_keeps_best_f1(trained, splits):
    classes, _, _, test = splits
    best = max(row["F1@50"] for row in trained.history)
    assert trained.payload["val_scores"]["F1@50"] == best
    kept = trained.history[trained.payload["best_epoch"] - 1]
    assert kept["F1@50"] == best
    # Among the epochs tied at the best F1@50, the kept one has the best (Edit, Acc).
    tied = [row for row in trained.history if row["F1@50"] == best]
    assert (kept["Edit"], kept["Acc"]) == max((row["Edit"], row["Acc"]) for row in tied)
    assert trained.history[-1]["train_loss"] < trained.history[0]["train_loss"]
    seg = Segmenter(trained.payload)
    preds = seg.predict_videos(test)
    scores = evaluate([p.tolist() for p in preds], [v.labels.tolist() for v in test])
    assert scores["Acc"] > 40.0  # chance is about 1/8; 12 tiny epochs reach ~57 %


def test_same_seed_same_model(splits, trained):
    again = _train(splits)
    for k, v in trained.payload["state_dict"].items():
        torch.testing.assert_close(again.payload["state_dict"][k], v, rtol=0, atol=0)
    assert [r["val_loss"] for r in again.history] == [r["val_loss"] for r in trained.history]
    other = _train(splits, seed=1, epochs=1)
    k = next(iter(other.payload["state_dict"]))
    assert not torch.equal(other.payload["state_dict"][k], trained.payload["state_dict"][k])


def test_early_stopping_and_baselines(splits):
    # With a zero learning rate the validation loss never improves: training stops after `patience` epochs.
    res = _train(splits, name="mstcnpp", epochs=40, patience=2, lr=0.0)
    assert len(res.history) == 3
    assert len({r["val_loss"] for r in res.history}) == 1


def test_checkpoint_roundtrip_and_bad_input(trained, splits, tmp_path):
    classes, _, _, test = splits
    path = save_checkpoint(tmp_path / "ck" / "m.pt", trained.payload)
    assert [p.name for p in path.parent.iterdir()] == ["m.pt"]
    payload = load_checkpoint(path)
    assert payload["classes"] == classes
    np.testing.assert_array_equal(
        payload["transition_mask"].numpy(), trained.payload["transition_mask"].numpy()
    )
    a = Segmenter(trained.payload).predict_indices(test[0].features)
    b = Segmenter.from_checkpoint(path).predict_indices(test[0].features)
    np.testing.assert_array_equal(a, b)
    seg = Segmenter.from_checkpoint(path)
    out = seg.segment(test[0].features)
    assert len(out.frame_labels) == test[0].labels.shape[0]
    assert out.sequence == collapse_repetitions(out.frame_labels)
    with pytest.raises(ValueError, match="m.pt"):
        seg.predict_indices(np.zeros((2048, 10), dtype=np.float32), name="x.npy")
    bad = test[0].features.copy()
    bad[0, 0] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        seg.predict_indices(bad)
    with pytest.raises(ValueError, match="differ"):
        seg.check_classes(["a", "b"], "other/mapping.txt")
    junk = tmp_path / "junk.pt"
    junk.write_bytes(b"not a checkpoint")
    with pytest.raises(ValueError, match="junk.pt"):
        load_checkpoint(junk)
    with pytest.raises(FileNotFoundError):
        load_checkpoint(tmp_path / "missing.pt")


def test_sample_rate_predicts_every_frame(splits):
    res = _train(splits, epochs=1, sample_rate=2)
    _, _, _, test = splits
    seg = Segmenter(res.payload)
    assert seg.predict_indices(test[0].features).shape == test[0].labels.shape


def test_median_filter_removes_spikes():
    x = np.array([0, 0, 3, 0, 0, 1, 1, 1, 2, 1])
    assert median_filter_labels(x, 3).tolist() == [0, 0, 0, 0, 0, 1, 1, 1, 1, 1]
    assert collapse_repetitions([1, 1, 2, 2, 1]) == [1, 2, 1]
    with pytest.raises(ValueError, match="odd"):
        median_filter_labels(x, 4)


def test_standardise_clips_and_silences_channels_that_never_varied():
    mean = np.array([0.0, 0.5, 0.0], dtype=np.float32)
    std = np.array([1.0, 0.1, 1e-6], dtype=np.float32)
    x = np.array([[3.0, -50.0], [0.5, 10.0], [0.0, 1.0]], dtype=np.float32)
    z = standardise(x, mean, std)
    assert z.dtype == np.float32
    assert z[0].tolist() == [3.0, -Z_CLIP]
    assert z[1].tolist() == [0.0, Z_CLIP]
    assert z[2].tolist() == [0.0, 0.0]  # would be 1e6 without the dead-channel rule


def test_an_unseen_value_in_a_dead_channel_does_not_change_the_prediction(trained, splits):
    _, _, _, test = splits
    payload = dict(trained.payload)
    std = payload["std"].clone()
    std[3] = 1e-7  # as if channel 3 never varied on the training split
    payload["std"] = std
    seg = Segmenter(payload)
    clean = test[0].features.copy()
    clean[3] = payload["mean"][3].item()
    spiked = clean.copy()
    spiked[3, 5:9] = 1e3
    assert seg.predict_indices(spiked).tolist() == seg.predict_indices(clean).tolist()


def test_time_budget_stops_after_the_epoch_past_it_and_length_batches_train(splits):
    res = _train(splits, epochs=40, max_seconds=0.0)  # every epoch ends past a zero budget
    assert len(res.history) == 1 and res.payload["stopped_by_time_budget"] is True
    assert res.payload["best_epoch"] == 1 and res.payload["state_dict"] is not None
    free = _train(splits, epochs=2, length_batches=True)  # the last epoch: not stopped by a budget
    assert len(free.history) == 2 and free.payload["stopped_by_time_budget"] is False
    assert free.payload["train_config"]["length_batches"] is True
    assert free.history[-1]["train_loss"] < free.history[0]["train_loss"]
