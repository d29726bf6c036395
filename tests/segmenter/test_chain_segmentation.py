"""Segmenter.segment_chain: a chain video's reading at the full frame rate (labels, spans, agreement), the
single-task reading unchanged beside it, and bad input."""

import numpy as np
import pytest
from segtest_helpers import LABELS, TASKS, tiny_payload

from segmenter import ChainSegmentation
from segmenter.chain_decode import ChainDecoding
from segmenter.chain_segmentation import chain_segmentation
from segmenter.inference import Segmenter
from segmenter.postprocess import collapse_repetitions
from segmenter.synthetic_probs import chain_truth, noisy_log_probs

SEQS = {task: [LABELS.index(s) for s in seq] for task, seq in TASKS.items()}


def spelled(chain):
    return [LABELS[c] for task in chain for c in SEQS[task]]


def assert_tiles(spans, n_frames):
    assert spans[0][0] == 0 and spans[-1][1] == n_frames
    assert all(a[1] == b[0] and a[0] < a[1] for a, b in zip(spans, spans[1:]))


def test_segment_chain_reads_a_valid_chain_at_the_full_frame_rate():
    seg = Segmenter(tiny_payload(True))
    feats = np.random.default_rng(0).normal(size=(6, 121)).astype(np.float32)
    res = seg.segment_chain(feats)
    assert isinstance(res, ChainSegmentation) and 1 <= len(res.tasks) <= 4
    assert len(res.frame_labels) == 121 and res.sequence == spelled(res.tasks)
    assert_tiles(res.spans, 121)
    for task, (start, end) in zip(res.tasks, res.spans, strict=True):
        assert collapse_repetitions(res.frame_labels[start:end]) == list(TASKS[task])
    own = seg.segment(feats, decoding="median").frame_labels
    assert res.agreement == pytest.approx(np.mean([a == b for a, b in zip(res.frame_labels, own)]))
    assert res.runner_up != res.tasks and res.margin >= 0 and res.input_check is not None
    assert len(seg.segment_chain(feats, max_tasks=1).tasks) == 1


def test_segment_chain_recovers_the_chain_the_model_reads_and_leaves_segment_alone():
    seg = Segmenter(tiny_payload(True))
    rng = np.random.default_rng(4)
    chain = ["pick_give", "cleaning", "pick_place"]
    truth, spans = chain_truth(SEQS, chain, rng, (6, 12))
    lp = noisy_log_probs(truth, len(LABELS), 1.0, rng, bursts=3)
    n_frames = 2 * truth.size - 1  # the model reads frames 0, 2, ..., the last one alone
    feats = np.zeros((6, n_frames), dtype=np.float32)
    feats[:, ::7] = 1.0  # something moves (input check)
    single = seg.segment(feats)
    seg.log_probs = lambda features, name="input": lp  # the model's reading, made to order
    res = seg.segment_chain(feats)
    assert res.tasks == tuple(chain) and res.sequence == spelled(chain)
    assert_tiles(res.spans, n_frames)
    want = [(2 * a, min(2 * b, n_frames)) for a, b in spans]
    assert max(abs(x - y) for got, exp in zip(res.spans, want) for x, y in zip(got, exp)) <= 8
    truth_frames = np.repeat(truth, 2)[:n_frames]
    assert np.mean([LABELS.index(x) for x in res.frame_labels] == truth_frames) > 0.9
    del seg.log_probs
    assert seg.segment(feats) == single  # the single-task reading does not depend on segment_chain


def test_chain_segmentation_scales_spans_and_clips_the_last():
    found = ChainDecoding(
        labels=np.array([0, 0, 7, 0, 6, 7]),
        tasks=("x", "y"),
        spans=((0, 3), (3, 6)),
        log_likelihood=-3.0,
        runner_up=("x",),
        margin=1.5,
        margin_per_frame=0.25,
        low_confidence=False,
    )
    res = chain_segmentation(found, list(LABELS), 3, 17, np.zeros(17, dtype=int))
    assert res.spans == ((0, 9), (9, 17)) and len(res.frame_labels) == 17
    assert res.sequence == ["reach", "retract", "reach", "wipe", "retract"]
    assert res.agreement == pytest.approx(9 / 17)  # frames 0-5 and 9-11 are reach (0)
    with pytest.raises(ValueError, match="do not fit 19 video frames"):
        chain_segmentation(found, list(LABELS), 3, 19, np.zeros(19, dtype=int))
    with pytest.raises(ValueError, match="do not fit"):
        chain_segmentation(found, list(LABELS), 3, 17, np.zeros(16, dtype=int))


def test_segment_chain_bad_input_is_a_clear_error():
    seg = Segmenter(tiny_payload(True))
    with pytest.raises(ValueError, match="clip: .*too few.*1 in 2 video frames"):
        seg.segment_chain(np.zeros((6, 9), dtype=np.float32), name="clip")
    with pytest.raises(ValueError, match="max_tasks must be in 1..4"):
        seg.segment_chain(np.zeros((6, 40), dtype=np.float32), max_tasks=5)
    with pytest.raises(ValueError, match="do not fit checkpoint"):
        seg.segment_chain(np.zeros((5, 40), dtype=np.float32))
    with pytest.raises(ValueError, match="stores no task sequences"):
        Segmenter(tiny_payload(False)).segment_chain(np.zeros((6, 40), dtype=np.float32))
