"""The composite segmentation loss, summed over stages.

Per stage: class-weighted cross-entropy + lambda * truncated T-MSE + gamma * transition term, where

* T-MSE is the mean over valid frame pairs and classes of min(|log p_t - log p_(t-1)|, tau)^2, with the
  previous frame detached (MS-TCN's smoothing loss);
* the transition term is the mean over valid frame pairs of w_t * ||P_t - P_(t-1)||_1 with
  w_t = P_(t-1)^T M P_t, M the (C, C) mask of transitions that the task grammar forbids.

Setting ``lam`` or ``gamma`` to 0 gives the loss ablations (CE; CE + T-MSE; CE + T-MSE + transition).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import torch
from torch.nn import functional as F


@dataclass
class LossConfig:
    """Weights of the loss terms; the defaults are the paper's."""

    lam: float = 0.15
    gamma: float = 0.25
    tau: float = 4.0
    class_weighted: bool = True

    def to_dict(self) -> dict:
        """Plain-dict form for checkpoints."""
        return asdict(self)


#: Named loss ablations, as in the paper's loss table.
LOSS_PRESETS: dict[str, LossConfig] = {
    "ce": LossConfig(lam=0.0, gamma=0.0),
    "ce+tmse": LossConfig(gamma=0.0),
    "full": LossConfig(),
    "mstcn": LossConfig(gamma=0.0, class_weighted=False),  # the baselines' original loss
}


def truncated_tmse(logits: torch.Tensor, mask: torch.Tensor, tau: float) -> torch.Tensor:
    """Truncated temporal MSE of one stage's logits (B, C, T) over valid frame pairs."""
    logp = F.log_softmax(logits, dim=1)
    diff = (logp[:, :, 1:] - logp.detach()[:, :, :-1]).abs().clamp(max=tau) ** 2
    pair = mask[:, :, 1:] * mask[:, :, :-1]
    denom = pair.sum() * logits.shape[1]
    return (diff * pair).sum() / denom.clamp(min=1.0)


def transition_penalty(logits: torch.Tensor, mask: torch.Tensor, forbidden: torch.Tensor) -> torch.Tensor:
    """Mean over valid frame pairs of (P_(t-1)^T M P_t) * ||P_t - P_(t-1)||_1."""
    p = F.softmax(logits, dim=1)
    prev, cur = p[:, :, :-1], p[:, :, 1:]
    w = torch.einsum("bit,ij,bjt->bt", prev, forbidden.to(p.dtype), cur)
    l1 = (cur - prev).abs().sum(dim=1)
    pair = (mask[:, 0, 1:] * mask[:, 0, :-1]).to(p.dtype)
    return (w * l1 * pair).sum() / pair.sum().clamp(min=1.0)


def segmentation_loss(
    stage_logits: torch.Tensor,
    targets: torch.Tensor,
    mask: torch.Tensor,
    config: LossConfig,
    class_weights: torch.Tensor | None = None,
    forbidden: torch.Tensor | None = None,
) -> torch.Tensor:
    """Sum over stages of the composite loss.

    Args:
        stage_logits: (S, B, C, T) logits.
        targets: (B, T) class indices; padded frames may hold anything.
        mask: (B, 1, T) with 1 on real frames.
        config: term weights.
        class_weights: (C,) cross-entropy weights, used when ``config.class_weighted``.
        forbidden: (C, C) forbidden-transition mask, needed when ``config.gamma > 0``.

    Raises:
        ValueError: if the transition term is on but no mask is given.
    """
    if config.gamma > 0 and forbidden is None:
        raise ValueError("the transition term (gamma > 0) needs a transition mask")
    valid = mask[:, 0] > 0
    tgt = torch.where(valid, targets, torch.full_like(targets, -100))
    weight = class_weights if config.class_weighted else None
    total = stage_logits.new_zeros(())
    for logits in stage_logits:
        logits = logits.float()
        total = total + F.cross_entropy(logits, tgt, weight=weight, ignore_index=-100)
        if config.lam > 0:
            total = total + config.lam * truncated_tmse(logits, mask, config.tau)
        if config.gamma > 0:
            total = total + config.gamma * transition_penalty(logits, mask, forbidden)
    return total
