"""Composite loss terms: hand-computed values, truncation, masking, ablation presets."""

import pytest
import torch
from torch.nn import functional as F

from segmenter.grammar import transition_mask, transition_mask_from_sequences, violations
from segmenter.losses import LOSS_PRESETS, LossConfig, segmentation_loss, transition_penalty, truncated_tmse


def onehot_logits(idx, classes=3, scale=40.0):
    t = torch.full((1, classes, len(idx)), -scale)
    for i, c in enumerate(idx):
        t[0, c, i] = scale
    return t


def test_transition_mask_from_grammar():
    m = transition_mask_from_sequences(["a", "b", "c"], [("a", "b", "c")])
    assert m.tolist() == [[0, 0, 1], [1, 0, 0], [1, 1, 0]]
    assert violations(["a", "b", "a", "c"], m, ["a", "b", "c"]) == 2
    with pytest.raises(ValueError, match="duplicate"):
        transition_mask(["a", "a"], [])


def test_transition_penalty_hand_value():
    forbidden = torch.tensor(transition_mask(["a", "b", "c"], [("a", "b")]))
    mask = torch.ones(1, 1, 2)
    # a -> c is forbidden: w = 1, ||P_1 - P_0||_1 = 2
    assert float(transition_penalty(onehot_logits([0, 2]), mask, forbidden)) == pytest.approx(2.0, abs=1e-4)
    assert float(transition_penalty(onehot_logits([0, 1]), mask, forbidden)) == pytest.approx(0.0, abs=1e-4)
    assert float(transition_penalty(onehot_logits([2, 2]), mask, forbidden)) == pytest.approx(0.0, abs=1e-4)
    # uniform -> uniform: w = 6/9 but no change, so zero
    assert float(transition_penalty(torch.zeros(1, 3, 2), mask, forbidden)) == 0.0


def test_tmse_is_truncated_at_tau():
    logits = onehot_logits([0, 1], scale=100.0)
    mask = torch.ones(1, 1, 2)
    # |log p| jumps by ~200 for two classes and ~0 for the third: mean of (tau^2, tau^2, 0)
    assert float(truncated_tmse(logits, mask, tau=4.0)) == pytest.approx(32 / 3, rel=1e-4)
    assert float(truncated_tmse(torch.zeros(1, 3, 5), torch.ones(1, 1, 5), 4.0)) == 0.0


def test_padding_does_not_change_the_loss():
    torch.manual_seed(0)
    logits = torch.randn(2, 1, 3, 6)
    targets = torch.tensor([[0, 0, 1, 1, 2, 2]])
    forbidden = torch.tensor(transition_mask(["a", "b", "c"], [("a", "b"), ("b", "c")]))
    cfg = LossConfig()
    base = segmentation_loss(logits, targets, torch.ones(1, 1, 6), cfg, torch.ones(3), forbidden)
    padded = torch.cat([logits, 50 * torch.randn(2, 1, 3, 4)], dim=3)
    tpad = torch.cat([targets, torch.tensor([[1, 2, 0, 1]])], dim=1)
    mpad = torch.cat([torch.ones(1, 1, 6), torch.zeros(1, 1, 4)], dim=2)
    torch.testing.assert_close(segmentation_loss(padded, tpad, mpad, cfg, torch.ones(3), forbidden), base)


def test_presets_and_class_weights():
    torch.manual_seed(1)
    logits = torch.randn(3, 2, 4, 8)
    targets = torch.randint(0, 4, (2, 8))
    mask = torch.ones(2, 1, 8)
    weights = torch.tensor([1.0, 2.0, 0.5, 3.0])
    ce = sum(F.cross_entropy(s, targets, weight=weights) for s in logits)
    torch.testing.assert_close(segmentation_loss(logits, targets, mask, LOSS_PRESETS["ce"], weights), ce)
    plain = sum(F.cross_entropy(s, targets) for s in logits)
    tm = sum(truncated_tmse(s, mask, 4.0) for s in logits)
    torch.testing.assert_close(
        segmentation_loss(logits, targets, mask, LOSS_PRESETS["mstcn"], weights), plain + 0.15 * tm
    )
    with pytest.raises(ValueError, match="transition mask"):
        segmentation_loss(logits, targets, mask, LOSS_PRESETS["full"], weights)
