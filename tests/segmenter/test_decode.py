"""Grammar-aware decoding: always a grammatical plan, the exact best path, known plans recovered from noise,
margins, minimum durations, bad input; and the Segmenter / CLI option around it."""

import argparse
import itertools
import json

import numpy as np
import pytest
from segtest_helpers import LABELS, TASKS, tiny_payload

from robosubtask import task_grammar
from robosubtask_cli import segmenter_bench_commands, segmenter_commands
from segmenter.checkpoint import load_checkpoint, save_checkpoint
from segmenter.decode import decode_grammar, min_durations_from_labels
from segmenter.inference import LOW_MARGIN_PER_FRAME, Segmentation, Segmenter
from segmenter.postprocess import collapse_repetitions, median_filter_labels

SEQS = {task: [LABELS.index(s) for s in seq] for task, seq in TASKS.items()}
C = len(LABELS)


def runs(labels):
    """(class, length) of each run of equal labels."""
    out = []
    for c, group in itertools.groupby(labels.tolist()):
        out.append((c, len(list(group))))
    return out


def path_score(lp, labels):
    return float(lp[np.arange(len(labels)), labels].sum())


def noisy_plan(task, lengths, noise, rng, bursts=()):
    """Frame log-probabilities of a plan: the true class favoured, Gaussian logit noise, wrong-label bursts."""
    truth = np.repeat(SEQS[task], lengths)
    logits = rng.normal(0.0, noise, size=(truth.size, C))
    logits[np.arange(truth.size), truth] += 3.0
    for start, length, label in bursts:
        logits[start : start + length, label] += 6.0
    return truth, logits - np.log(np.exp(logits).sum(axis=1, keepdims=True))


@pytest.mark.parametrize("seed", range(25))
def test_any_probability_matrix_gives_a_grammatical_plan(seed):
    rng = np.random.default_rng(seed)
    n_frames = int(rng.integers(1, 120))
    lp = np.log(rng.dirichlet(np.full(C, 0.3), size=n_frames))
    dur = rng.integers(1, 6, size=C)
    res = decode_grammar(lp, SEQS, dur)
    assert res.labels.shape == (n_frames,)
    assert collapse_repetitions(res.labels.tolist()) == SEQS[res.task] or n_frames < len(SEQS[res.task])
    assert res.log_likelihoods[res.task] == pytest.approx(path_score(lp, res.labels))
    assert res.log_likelihoods[res.task] == max(res.log_likelihoods.values())
    assert res.margin >= 0.0 and res.margin_per_frame == pytest.approx(res.margin / n_frames)


def all_segmentations(n_frames, seq, dur):
    """Every labelling of n_frames that spells ``seq`` with each step at least its minimum length."""
    steps = len(seq)
    for cuts in itertools.combinations(range(1, n_frames), steps - 1):
        bounds = (0, *cuts, n_frames)
        lengths = np.diff(bounds)
        if all(length >= dur[c] for length, c in zip(lengths, seq, strict=True)):
            yield np.repeat(seq, lengths)


@pytest.mark.parametrize("seed", range(6))
def test_viterbi_finds_the_best_path_of_every_task(seed):
    rng = np.random.default_rng(100 + seed)
    n_frames = 12
    lp = np.log(rng.dirichlet(np.ones(C), size=n_frames))
    dur = rng.integers(1, 3, size=C)
    res = decode_grammar(lp, SEQS, dur)
    for task, seq in SEQS.items():
        best = max(path_score(lp, lab) for lab in all_segmentations(n_frames, seq, dur))
        assert res.log_likelihoods[task] == pytest.approx(best)


def test_recovers_a_known_plan_where_median_filtering_is_not_grammatical():
    rng = np.random.default_rng(7)
    lengths = [40, 20, 30, 35, 30, 20, 35]  # pick & pour at 15 fps
    reach, place = LABELS.index("reach"), LABELS.index("place")
    # Bursts longer than the median window: a reach inside pick, a place inside the first move.
    truth, lp = noisy_plan("pick_pour", lengths, 1.0, rng, bursts=[(48, 5, reach), (70, 6, place)])
    baseline = median_filter_labels(lp.argmax(axis=1), 3)
    assert collapse_repetitions(baseline.tolist()) != SEQS["pick_pour"]
    dur = np.full(C, 10)
    res = decode_grammar(lp, SEQS, dur)
    assert res.task == "pick_pour" and collapse_repetitions(res.labels.tolist()) == SEQS["pick_pour"]
    assert (res.labels == truth).mean() > 0.9
    assert res.runner_up is not None and res.margin > 0


def test_margin_is_positive_and_grows_with_cleaner_input():
    lengths = [30, 15, 25, 20, 25]
    margins = []
    for noise in (2.5, 1.5, 0.5):
        _, lp = noisy_plan("pick_place", lengths, noise, np.random.default_rng(3))
        res = decode_grammar(lp, SEQS, np.full(C, 5))
        assert res.task == "pick_place"
        margins.append(res.margin)
    assert 0 < margins[0] < margins[1] < margins[2]


def test_min_durations_are_respected_and_suppress_short_segments():
    rng = np.random.default_rng(11)
    lp = np.log(rng.dirichlet(np.full(C, 0.2), size=200))
    dur = np.array([9, 4, 7, 12, 5, 8, 6, 10])
    res = decode_grammar(lp, SEQS, dur)
    assert all(length >= dur[c] for c, length in runs(res.labels))
    # Two frames of pour evidence between the moves: a 2-frame pour without minimum durations, 6 with them.
    truth = np.repeat(SEQS["pick_pour"], [20, 15, 20, 2, 20, 15, 20])
    lp = np.log(np.full((truth.size, C), 0.02))
    lp[np.arange(truth.size), truth] = np.log(0.86)
    free = decode_grammar(lp, SEQS)
    assert runs(free.labels) == list(zip(SEQS["pick_pour"], [20, 15, 20, 2, 20, 15, 20], strict=True))
    held = decode_grammar(lp, {"pick_pour": SEQS["pick_pour"]}, np.full(C, 6))
    assert all(length >= 6 for _, length in runs(held.labels))
    # Among all tasks, a pour that short is no pour: pick & place explains the frames better.
    assert decode_grammar(lp, SEQS, np.full(C, 6)).task == "pick_place"


def test_short_video_shrinks_the_minimum_durations_and_too_short_tasks_drop_out():
    lp = np.log(np.full((6, C), 1.0 / C))
    res = decode_grammar(lp, SEQS, np.full(C, 10))
    assert res.log_likelihoods["pick_pour"] == -np.inf  # 7 steps cannot fit in 6 frames
    assert collapse_repetitions(res.labels.tolist()) == SEQS[res.task]


@pytest.mark.parametrize(
    ("args", "message"),
    [
        ((np.zeros(8),), "shape"),
        ((np.zeros((0, 8)),), "shape"),
        ((np.full((5, 8), np.nan),), "NaN"),
        ((np.full((5, 8), np.inf),), "NaN or \\+inf"),
        ((np.zeros((5, 8)), {}), "at least one task"),
        ((np.zeros((5, 8)), {"x": [0, 9]}), "outside 0..7"),
        ((np.zeros((5, 8)), {"x": []}), "non-empty"),
        ((np.zeros((5, 8)), {"x": [0.5]}), "class indices"),
        ((np.zeros((5, 8)), SEQS, np.ones(3, dtype=int)), "8 integers"),
        ((np.zeros((5, 8)), SEQS, np.zeros(8, dtype=int)), ">= 1"),
        ((np.zeros((2, 8)), SEQS), "too few"),
        ((np.full((5, 8), -np.inf), SEQS), "finite log-likelihood"),
    ],
)
def test_bad_input_is_a_clear_error(args, message):
    if len(args) == 1:
        args = (*args, SEQS)
    with pytest.raises(ValueError, match=message):
        decode_grammar(*args)


def test_min_durations_from_labels_takes_a_fraction_of_a_low_percentile():
    labels = [np.repeat([0, 1, 0], [20, 10, 40]), np.repeat([0, 1], [30, 12])]
    dur = min_durations_from_labels(labels, 3, percentile=0.0, fraction=0.5, default=4)
    assert dur.tolist() == [10, 5, 4]


def test_segmenter_grammar_decoding_and_median_fallback(tmp_path):
    feats = np.random.default_rng(0).normal(size=(6, 81)).astype(np.float32)
    path = save_checkpoint(tmp_path / "g.pt", tiny_payload(True))
    seg = Segmenter(load_checkpoint(path))
    assert seg.default_decoding == "grammar" and seg.task_sequences == SEQS
    res = seg.segment(feats)
    assert res.decoding == "grammar" and res.task in TASKS and res.sequence == list(TASKS[res.task])
    assert len(res.frame_labels) == 81 and res.margin >= 0 and set(res.log_likelihoods) == set(TASKS)
    # 2 model steps of 2 frames at least; only the last segment may lose the one frame past the video's end.
    lengths = [n for _, n in runs(np.array([LABELS.index(x) for x in res.frame_labels]))]
    assert min(lengths[:-1]) >= 4 and lengths[-1] >= 3
    assert res.low_confidence == (res.margin_per_frame < LOW_MARGIN_PER_FRAME)
    med = seg.segment(feats, decoding="median")
    assert med.decoding == "median" and med.task is None and med.margin is None and not med.low_confidence
    # agreement: the share of frames where the grammar kept the model's own (median-filtered) label
    own = np.mean([a == b for a, b in zip(res.frame_labels, med.frame_labels, strict=True)])
    assert med.agreement is None and res.agreement == pytest.approx(own)
    assert seg.predict_indices(feats, decoding="median").tolist() == [
        LABELS.index(x) for x in med.frame_labels
    ]
    old = Segmenter(tiny_payload(False))
    assert old.default_decoding == "median" and old.segment(feats).task is None
    with pytest.raises(ValueError, match="stores no task sequences"):
        old.segment(feats, decoding="grammar")
    with pytest.raises(ValueError, match="unknown decoding 'viterbi'"):
        seg.segment(feats, decoding="viterbi")
    with pytest.raises(ValueError, match="task sequences must index"):
        old.set_task_sequences({"x": [0, 8]})
    old.set_task_sequences(SEQS)
    assert old.segment(feats).sequence in [list(s) for s in TASKS.values()]


def test_low_confidence_flags_small_margins_only():
    sure = Segmentation(["a"], ["a"], "grammar", "t", 40.0, 2.0, {"t": -1.0, "u": -41.0})
    unsure = Segmentation(["a"], ["a"], "grammar", "t", 2.0, 0.1, {"t": -1.0, "u": -3.0})
    assert not sure.low_confidence and unsure.low_confidence


def run_cli(argv):
    parser = argparse.ArgumentParser()
    sub = parser.add_subparsers(dest="command", required=True)
    segmenter_commands.register(sub)
    segmenter_bench_commands.register(sub)
    args = parser.parse_args([str(a) for a in argv])
    return args.func(args)


def test_grammar_sequences_follow_the_dataset_names():
    classes = ["background", "Reach", "Pick", "Move", "Place", "Withdraw"]
    assert task_grammar.grammar_sequences(classes) == {"pick_place": [1, 2, 3, 4, 5]}
    with pytest.raises(ValueError, match="spell no task"):
        task_grammar.grammar_sequences(["background", "reach"])


def test_cli_trains_with_the_grammar_and_segments_and_evaluates_both_ways(tmp_path, capsys):
    data = tmp_path / "data"
    assert run_cli(["synth-data", "--out", data, "--seed", "2", "--per-task", "3", "--fps", "2"]) == 0
    ck = tmp_path / "m.pt"
    arch = [
        "--stages",
        "2",
        "--layers",
        "3",
        "--channels",
        "8",
        "--quiet",
        "--device",
        "cpu",
        "--epochs",
        "2",
    ]
    assert run_cli(["train", "--data", data, "--model", "mstcn", "--out", ck, *arch]) == 0
    stored = load_checkpoint(ck)
    assert stored["task_sequences"] == SEQS and len(stored["min_durations"]) == C
    feature = sorted((data / "features").glob("*.npy"))[0]
    out = tmp_path / "seg.json"
    assert run_cli(["segment", feature, "--checkpoint", ck, "--json", out]) == 0
    row = json.loads(out.read_text())[feature.stem]
    assert row["decoding"] == "grammar" and row["sequence"] == list(TASKS[row["task"]])
    assert row["low_confidence"] == (row["margin_per_frame"] < LOW_MARGIN_PER_FRAME)
    assert "margin" in capsys.readouterr().out
    for decoding in ("grammar", "median"):
        report = tmp_path / f"{decoding}.json"
        argv = ["evaluate", "--data", data, "--checkpoint", ck, "--decoding", decoding, "--json", report]
        assert run_cli(argv) == 0
        printed = capsys.readouterr().out
        assert f"{decoding} decoding; plan = demonstrated sequence in " in printed
        assert {"F1@10", "F1@25", "F1@50", "Edit", "Acc", "plans_right"} <= set(
            json.loads(report.read_text())
        )
    timing = tmp_path / "bench.json"
    assert (
        run_cli(["bench-decode", "--checkpoint", ck, "--frames", 40, "--repeats", 2, "--json", timing]) == 0
    )
    row = json.loads(timing.read_text())
    assert row["steps"] == 40 and row["tasks"] == 4 and row["median_ms"] > 0  # synth-data: sample rate 1
    with pytest.raises(ValueError, match="--frames"):
        run_cli(["bench-decode", "--frames", 0])
