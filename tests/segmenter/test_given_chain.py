"""Reading a video as a given chain (decode_given_chain, Segmenter.segment_given_chain): the forced reading of
the decoder's own runner-up scores exactly the runner-up's log-likelihood, the best chain given back is the best
path, spans tile and spell their tasks, and bad chains are clear errors."""

import numpy as np
import pytest
from segtest_helpers import LABELS, TASKS, tiny_payload

from segmenter.chain_decode import decode_chain, decode_given_chain
from segmenter.inference import Segmenter
from segmenter.postprocess import collapse_repetitions
from segmenter.synthetic_probs import chain_truth, noisy_log_probs

SEQS = {task: [LABELS.index(s) for s in seq] for task, seq in TASKS.items()}
C = len(LABELS)


def path_score(lp, labels):
    return float(lp[np.arange(len(labels)), labels].sum())


def assert_spells(res, chain, lp, dur):
    assert res.tasks == tuple(chain) and res.runner_up is None and np.isnan(res.margin)
    assert res.spans[0][0] == 0 and res.spans[-1][1] == lp.shape[0]
    assert all(a[1] == b[0] and a[0] < a[1] for a, b in zip(res.spans, res.spans[1:]))
    for task, (start, end) in zip(chain, res.spans, strict=True):
        assert collapse_repetitions(res.labels[start:end].tolist()) == SEQS[task]
    runs = np.diff(np.flatnonzero(np.diff(np.r_[-1, res.labels, -1])))
    assert all(n >= dur[c] for c, n in zip(collapse_repetitions(res.labels.tolist()), runs))
    assert res.log_likelihood == pytest.approx(path_score(lp, res.labels))


@pytest.mark.parametrize("seed", range(12))
def test_the_runner_up_read_as_given_scores_the_decoders_runner_up(seed):
    rng = np.random.default_rng(seed)
    dur = rng.integers(1, 5, size=C)
    n_frames = int(rng.integers(60, 200))
    lp = np.log(rng.dirichlet(np.full(C, 0.3), size=n_frames))
    best = decode_chain(lp, SEQS, dur, max_tasks=3)
    again = decode_given_chain(lp, SEQS, best.tasks, dur)
    assert_spells(again, best.tasks, lp, dur)
    assert again.log_likelihood == pytest.approx(best.log_likelihood)
    assert best.runner_up is not None
    second = decode_given_chain(lp, SEQS, best.runner_up, dur)
    assert_spells(second, best.runner_up, lp, dur)
    assert second.log_likelihood == pytest.approx(best.log_likelihood - best.margin)


def test_segment_given_chain_reads_the_chain_it_is_given_at_the_frame_rate():
    seg = Segmenter(tiny_payload(True))
    rng = np.random.default_rng(3)
    chain = ["cleaning", "pick_place"]
    truth, _ = chain_truth(SEQS, chain, rng, (6, 12))
    lp = noisy_log_probs(truth, C, 1.0, rng, bursts=2)
    n_frames = 2 * truth.size - 1
    feats = np.zeros((6, n_frames), dtype=np.float32)
    feats[:, ::7] = 1.0
    seg.log_probs = lambda features, name="input": lp
    read = seg.segment_chain(feats)
    assert read.tasks == tuple(chain)
    other = ("pick_place", "pick_place")
    forced = seg.segment_given_chain(feats, other)
    assert forced.tasks == other and len(forced.frame_labels) == n_frames
    assert forced.spans[0][0] == 0 and forced.spans[-1][1] == n_frames
    for task, (start, end) in zip(other, forced.spans, strict=True):
        assert collapse_repetitions(forced.frame_labels[start:end]) == list(TASKS[task])
    assert seg.segment_given_chain(feats, chain).frame_labels == read.frame_labels


@pytest.mark.parametrize(
    ("chain", "message"),
    [
        ((), "1..4 tasks"),
        (("cleaning",) * 5, "1..4 tasks"),
        (("cleaning", "juggling"), "unknown task"),
    ],
)
def test_bad_chains_are_clear_errors(chain, message):
    lp = np.log(np.full((80, C), 1.0 / C))
    with pytest.raises(ValueError, match=message):
        decode_given_chain(lp, SEQS, chain)


def test_a_video_too_short_for_the_given_chain_is_a_clear_error():
    dur = np.full(C, 4)
    lp = np.log(np.full((20, C), 1.0 / C))  # pick & pour: 7 steps of at least 4 frames
    with pytest.raises(ValueError, match="too few for the chain"):
        decode_given_chain(lp, SEQS, ("pick_pour",), dur)
