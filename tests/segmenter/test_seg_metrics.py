"""Hand-computed cases for the MS-TCN metrics."""

import pytest

from segmenter.metrics import (
    SegmentationScores,
    edit_score,
    evaluate,
    f_score,
    frame_correct,
    get_segments,
    levenshtein,
)


def seq(spec: str) -> list[str]:
    """'a3 b2' -> ['a', 'a', 'a', 'b', 'b']."""
    out = []
    for part in spec.split():
        out += [part[0]] * int(part[1:])
    return out


def test_segments_have_exclusive_ends_and_drop_background():
    s = get_segments(["background", "a", "a", "b", "background", "b"])
    assert s.labels == ["a", "b", "b"]
    assert s.starts == [1, 3, 5]
    assert s.ends == [3, 4, 6]
    assert get_segments(["x", "x"], background=["x"]).labels == []


def test_levenshtein_known_values():
    assert levenshtein(list("kitten"), list("sitting")) == 3
    assert levenshtein([], list("abc")) == 3
    assert levenshtein(list("abc"), list("abc")) == 0


def test_single_segment_perfect_and_all_wrong():
    gt = seq("a10")
    assert evaluate([gt], [gt]) == {
        "F1@10": 100.0,
        "F1@25": 100.0,
        "F1@50": 100.0,
        "Edit": 100.0,
        "Acc": 100.0,
    }
    wrong = seq("b10")
    assert evaluate([wrong], [gt]) == {"F1@10": 0.0, "F1@25": 0.0, "F1@50": 0.0, "Edit": 0.0, "Acc": 0.0}


def test_iou_threshold():
    gt, pred = seq("a4 b6"), seq("a2 b8")  # IoU(a) = 2/4, IoU(b) = 6/8
    for k in (0.1, 0.25, 0.5):
        c = f_score(pred, gt, k)
        assert (c.tp, c.fp, c.fn) == (2, 0, 0)
    c = f_score(pred, gt, 0.75)
    assert (c.tp, c.fp, c.fn) == (1, 1, 1)
    assert c.f1() == pytest.approx(50.0)
    assert frame_correct(pred, gt) == (8, 10)


def test_greedy_ordered_matching_and_over_segmentation():
    gt = seq("a6 b4")
    pred = seq("a2 b1 a3 b4")
    # @10: a[0,2) hits a (IoU 1/3); b[2,3) no overlap -> fp; a[3,6) IoU 1/2 but a is taken -> fp; b hits.
    c = f_score(pred, gt, 0.1)
    assert (c.tp, c.fp, c.fn) == (2, 2, 0)
    # @50: a[0,2) is below 0.5 -> fp, so a[3,6) (IoU exactly 0.5) takes the true a segment.
    c = f_score(pred, gt, 0.5)
    assert (c.tp, c.fp, c.fn) == (2, 2, 0)
    assert c.f1() == pytest.approx(200 / 3)
    assert edit_score(pred, gt) == pytest.approx(50.0)  # [a b a b] vs [a b]: 2 edits / 4


def test_background_excluded_from_segments_but_counted_in_accuracy():
    bg = "background"
    gt = [bg, bg, "a", "a", "a", bg]
    pred = ["a", "a", "a", "a", "a", bg]
    c = f_score(pred, gt, 0.5)  # IoU 3/5
    assert (c.tp, c.fp, c.fn) == (1, 0, 0)
    c = f_score(pred, gt, 0.65)
    assert (c.tp, c.fp, c.fn) == (0, 1, 1)
    assert evaluate([pred], [gt])["Acc"] == pytest.approx(400 / 6)
    # A custom background class.
    assert edit_score(["x", "a"], ["a"], background=["x"]) == 100.0


def test_counts_are_pooled_over_videos_not_averaged():
    v1 = seq("a4")  # perfect, one segment
    gt2, pred2 = seq("a6"), seq("b2 c2 d2")  # tp 0, fp 3, fn 1
    out = evaluate([v1, pred2], [v1, gt2])
    # pooled tp 1, fp 3, fn 1 -> P 1/4, R 1/2 -> F1 1/3 (the mean of per-video F1 would be 50)
    assert out["F1@50"] == pytest.approx(100 / 3)
    assert out["Edit"] == pytest.approx(50.0)  # mean of 100 and 0
    assert out["Acc"] == pytest.approx(40.0)  # 4 of 10 frames, pooled


def test_different_lengths():
    gt, pred = seq("a5 b5"), seq("a4 b4")
    assert edit_score(pred, gt) == 100.0
    c = f_score(pred, gt, 0.5)  # IoU(a) 4/5, IoU(b) = (8-5)/(10-4) = 0.5
    assert (c.tp, c.fp, c.fn) == (2, 0, 0)
    with pytest.raises(ValueError, match="frames"):
        frame_correct(pred, gt)


def test_no_segments_and_bad_input():
    bg = ["background"] * 3
    assert edit_score(bg, bg) == 100.0
    c = f_score(["a"] * 3, bg, 0.5)
    assert (c.tp, c.fp, c.fn) == (0, 1, 0)
    assert c.f1() == 0.0
    with pytest.raises(ValueError, match="overlap"):
        f_score(bg, bg, 50)
    with pytest.raises(ValueError, match="no video"):
        SegmentationScores().summary()


def test_per_class_counts_sum_to_overall():
    scores = SegmentationScores()
    scores.add(seq("a2 b1 a3 b4"), seq("a6 b4"))
    scores.add(seq("b3 c3"), seq("b3 a3"))
    table = scores.per_class()
    for k, counts in scores.counts.items():
        assert sum(v[0] for v in counts.per_class.values()) == counts.tp
        assert sum(v[1] for v in counts.per_class.values()) == counts.fp
        assert sum(v[2] for v in counts.per_class.values()) == counts.fn
        assert k in scores.overlaps
    assert table["c"]["Acc"] == 0.0  # c never occurs in the ground truth
    assert table["b"]["Acc"] == pytest.approx(100.0)
    assert table["a"]["Acc"] == pytest.approx(100 * 5 / 9)
