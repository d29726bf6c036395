"""Chain grammar decoding: always a valid chain, known chains recovered from noise, the exact runner-up chain
(brute force on tiny inputs), agreement with single-task decoding, bad input."""

import itertools

import numpy as np
import pytest
from segtest_helpers import LABELS, TASKS

from segmenter.chain_decode import LOW_CHAIN_MARGIN_PER_FRAME, decode_chain
from segmenter.decode import decode_grammar
from segmenter.postprocess import collapse_repetitions
from segmenter.synthetic_probs import chain_truth, noisy_log_probs

SEQS = {task: [LABELS.index(s) for s in seq] for task, seq in TASKS.items()}
NAMES = list(SEQS)
C = len(LABELS)


def step_runs(labels):
    """(class, length) of each run of equal labels."""
    return [(c, len(list(group))) for c, group in itertools.groupby(labels.tolist())]


def path_score(lp, labels):
    return float(lp[np.arange(len(labels)), labels].sum())


def spelled(chain):
    return [c for task in chain for c in SEQS[task]]


def assert_valid(res, lp, dur, max_tasks=4, min_tasks=1):
    n_frames = lp.shape[0]
    assert res.labels.shape == (n_frames,)
    assert min_tasks <= len(res.tasks) <= max_tasks
    assert collapse_repetitions(res.labels.tolist()) == spelled(res.tasks)
    assert len(res.spans) == len(res.tasks) and res.spans[0][0] == 0 and res.spans[-1][1] == n_frames
    assert all(a[1] == b[0] and a[0] < a[1] for a, b in zip(res.spans, res.spans[1:]))
    for task, (start, end) in zip(res.tasks, res.spans, strict=True):
        assert collapse_repetitions(res.labels[start:end].tolist()) == SEQS[task]
    assert all(length >= dur[c] for c, length in step_runs(res.labels))
    assert res.log_likelihood == pytest.approx(path_score(lp, res.labels))
    assert res.runner_up != res.tasks
    assert res.margin >= 0.0 and res.margin_per_frame == pytest.approx(res.margin / n_frames)
    assert res.low_confidence == (res.margin_per_frame < LOW_CHAIN_MARGIN_PER_FRAME)


@pytest.mark.parametrize("seed", range(20))
def test_any_probability_matrix_decodes_to_a_valid_chain(seed):
    rng = np.random.default_rng(seed)
    dur = rng.integers(1, 6, size=C)
    max_tasks = int(rng.integers(1, 5))
    min_tasks = int(rng.integers(1, max_tasks + 1))
    fewest = min_tasks * min(int(dur[s].sum()) for s in SEQS.values())
    n_frames = int(rng.integers(fewest, fewest + 150))
    lp = np.log(rng.dirichlet(np.full(C, 0.3), size=n_frames))
    res = decode_chain(lp, SEQS, dur, max_tasks=max_tasks, min_tasks=min_tasks)
    assert_valid(res, lp, dur, max_tasks, min_tasks)


@pytest.mark.parametrize(("seed", "length"), [(s, n) for s in range(3) for n in (1, 2, 3, 4)])
def test_known_chains_are_recovered_from_noisy_probabilities(seed, length):
    rng = np.random.default_rng(1000 * length + seed)
    chain = [NAMES[i] for i in rng.integers(0, len(NAMES), size=length)]
    truth, spans = chain_truth(SEQS, chain, rng, (10, 30))
    lp = noisy_log_probs(truth, C, 1.5, rng, bursts=2 * length)
    dur = np.full(C, 8)
    assert collapse_repetitions(lp.argmax(axis=1).tolist()) != spelled(chain)  # argmax alone is no chain
    res = decode_chain(lp, SEQS, dur)
    assert_valid(res, lp, dur)
    assert res.tasks == tuple(chain)
    assert (res.labels == truth).mean() > 0.9
    assert max(abs(a - b) for got, want in zip(res.spans, spans) for a, b in zip(got, want)) <= 4
    assert res.runner_up is not None and res.margin > 0


def test_a_single_task_decodes_to_a_chain_of_one_with_the_single_task_decoders_reading():
    rng = np.random.default_rng(5)
    truth, _ = chain_truth(SEQS, ["pick_pour"], rng, (10, 25))
    lp = noisy_log_probs(truth, C, 1.0, rng, bursts=3)
    dur = np.full(C, 6)
    res = decode_chain(lp, SEQS, dur)
    assert res.tasks == ("pick_pour",) and res.spans == ((0, truth.size),)
    single = decode_grammar(lp, SEQS, dur)
    one = decode_chain(lp, SEQS, dur, max_tasks=1)
    assert one.tasks == (single.task,) and one.runner_up == (single.runner_up,)
    assert np.array_equal(one.labels, single.labels)
    assert one.log_likelihood == pytest.approx(single.log_likelihoods[single.task])
    assert one.margin == pytest.approx(single.margin)


def test_margin_grows_with_cleaner_input():
    rng = np.random.default_rng(3)
    truth, _ = chain_truth(SEQS, ["cleaning", "pick_give"], rng, (10, 20))
    margins = []
    for noise in (2.0, 1.0, 0.5):
        res = decode_chain(noisy_log_probs(truth, C, noise, np.random.default_rng(4)), SEQS, np.full(C, 6))
        assert res.tasks == ("cleaning", "pick_give")
        margins.append(res.margin)
    assert 0 < margins[0] < margins[1] < margins[2]


def segmentations(n_frames, seq, dur):
    """Every labelling of n_frames that spells ``seq`` with each step at least its minimum length."""
    for cuts in itertools.combinations(range(1, n_frames), len(seq) - 1):
        lengths = np.diff((0, *cuts, n_frames))
        if all(length >= dur[c] for length, c in zip(lengths, seq, strict=True)):
            yield np.repeat(seq, lengths)


def brute_force(lp, tasks, dur, max_tasks, min_tasks):
    """Chain -> best path score, over every chain of min..max tasks (-inf: none fits)."""
    names = list(tasks)
    out = {}
    for n in range(min_tasks, max_tasks + 1):
        for chain in itertools.product(names, repeat=n):
            seq = [c for t in chain for c in tasks[t]]
            scores = [path_score(lp, lab) for lab in segmentations(lp.shape[0], seq, dur)]
            out[chain] = max(scores, default=-np.inf)
    return out


@pytest.mark.parametrize("seed", range(6))
def test_best_and_runner_up_chains_match_brute_force(seed):
    rng = np.random.default_rng(200 + seed)
    # Short tasks so that chains of up to 3 fit in a few frames and every chain can be enumerated.
    tasks = {"a": [0, 1], "b": [0, 2, 1], "c": [3, 1]}
    n_frames = 9
    lp = np.log(rng.dirichlet(np.full(4, 0.5), size=n_frames))
    dur = rng.integers(1, 3, size=4)
    max_tasks, min_tasks = 3, int(rng.integers(1, 3))
    res = decode_chain(lp, tasks, dur, max_tasks=max_tasks, min_tasks=min_tasks)
    scores = brute_force(lp, tasks, dur, max_tasks, min_tasks)
    ranked = sorted(scores, key=lambda ch: -scores[ch])
    assert res.tasks == ranked[0] and res.log_likelihood == pytest.approx(scores[ranked[0]])
    assert res.runner_up == ranked[1]
    assert res.margin == pytest.approx(scores[ranked[0]] - scores[ranked[1]])


def test_min_and_max_tasks_bound_the_chain():
    rng = np.random.default_rng(9)
    truth, _ = chain_truth(SEQS, ["cleaning", "cleaning", "pick_give"], rng, (8, 12))
    lp = noisy_log_probs(truth, C, 1.0, rng)
    dur = np.full(C, 4)
    assert len(decode_chain(lp, SEQS, dur, max_tasks=2).tasks) <= 2
    assert len(decode_chain(lp, SEQS, dur, min_tasks=4).tasks) == 4
    only = decode_chain(lp, SEQS, dur, max_tasks=1, min_tasks=1)
    assert len(only.tasks) == 1 and only.runner_up is not None and len(only.runner_up) == 1


def test_no_runner_up_when_only_one_chain_is_feasible():
    lp = np.log(np.full((10, C), 1.0 / C))
    res = decode_chain(lp, {"cleaning": SEQS["cleaning"]}, np.full(C, 3), max_tasks=1)
    assert res.tasks == ("cleaning",) and res.runner_up is None
    assert res.margin == np.inf and not res.low_confidence


@pytest.mark.parametrize(
    ("args", "kwargs", "message"),
    [
        ((np.zeros(8),), {}, "shape"),
        ((np.zeros((0, 8)),), {}, "shape"),
        ((np.full((50, 8), np.nan),), {}, "NaN"),
        ((np.full((50, 8), np.inf),), {}, "NaN or \\+inf"),
        ((np.zeros((50, 8)), {}), {}, "at least one task"),
        ((np.zeros((50, 8)), {"x": [0, 9]}), {}, "outside 0..7"),
        ((np.zeros((50, 8)), {"x": []}), {}, "non-empty"),
        ((np.zeros((50, 8)), SEQS, np.ones(3, dtype=int)), {}, "8 integers"),
        ((np.zeros((50, 8)), SEQS, np.zeros(8, dtype=int)), {}, ">= 1"),
        ((np.zeros((50, 8)),), {"max_tasks": 0}, "max_tasks must be in 1..4"),
        ((np.zeros((50, 8)),), {"max_tasks": 5}, "max_tasks must be in 1..4"),
        ((np.zeros((50, 8)),), {"max_tasks": 2, "min_tasks": 3}, "min_tasks must be in 1..max_tasks"),
        ((np.zeros((50, 8)),), {"min_tasks": 0}, "min_tasks"),
        ((np.zeros((20, 8)), SEQS, np.full(8, 10)), {}, "20 frames are too few .* needs 30"),
        ((np.zeros((50, 8)), SEQS, np.full(8, 10)), {"min_tasks": 2}, "needs 60"),
        ((np.full((50, 8), -np.inf),), {}, "finite log-likelihood"),
    ],
)
def test_bad_input_is_a_clear_error(args, kwargs, message):
    if len(args) == 1:
        args = (*args, SEQS)
    with pytest.raises(ValueError, match=message):
        decode_chain(*args, **kwargs)
