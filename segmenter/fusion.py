"""Attention fusion of the RGB and flow streams (RoboSubtaskNet).

alpha_t = sigmoid(W_a [f_rgb; f_flow] + b_a) in [0, 1]^D and
f_fused = alpha_t * f_rgb + (1 - alpha_t) * f_flow, so D (not 2D) channels go on.
The last gate is kept in :attr:`AttentionFusion.last_alpha` for inspection.

With ``fusion_dim`` set, each stream is first projected by its own 1x1 convolution to ``fusion_dim``
channels and the gate acts on the projections: the same convex per-channel gate, on D = ``fusion_dim``
instead of the raw feature size. On 768-channel grid streams the raw gate alone is a 1536 -> 768 map of
1.2 M weights (the whole MS-TCN has 0.8 M) trained per frame with no temporal context; projected to 64 it
is 0.1 M (docs/segmenter.md).
"""

from __future__ import annotations

import torch
from torch import nn


class AttentionFusion(nn.Module):
    """Per-frame, per-channel convex gate between two equally sized streams.

    Args:
        stream_dim: channels of each input stream.
        fusion_dim: if given, both streams are projected to this many channels before the gate.
    """

    def __init__(self, stream_dim: int, fusion_dim: int | None = None) -> None:
        super().__init__()
        if fusion_dim is not None and fusion_dim < 1:
            raise ValueError(f"fusion_dim must be positive, got {fusion_dim}")
        self.stream_dim = stream_dim
        self.out_dim = stream_dim if fusion_dim is None else fusion_dim
        self.project: nn.ModuleList | None = None
        if fusion_dim is not None:
            self.project = nn.ModuleList([nn.Conv1d(stream_dim, fusion_dim, 1) for _ in range(2)])
        self.gate = nn.Conv1d(2 * self.out_dim, self.out_dim, 1)  # W_a, b_a applied at every frame
        self.last_alpha: torch.Tensor | None = None

    def forward(self, x: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        """Fuse ``x`` = [f_rgb; f_flow] of shape (B, 2 * stream_dim, T) into (B, out_dim, T).

        Raises:
            ValueError: if ``x`` does not have 2 * stream_dim channels.
        """
        if x.shape[1] != 2 * self.stream_dim:
            raise ValueError(f"fusion expects {2 * self.stream_dim} input channels, got {x.shape[1]}")
        rgb, flow = x[:, : self.stream_dim], x[:, self.stream_dim :]
        if self.project is not None:
            rgb, flow = self.project[0](rgb), self.project[1](flow)
        alpha = torch.sigmoid(self.gate(torch.cat([rgb, flow], dim=1)))
        self.last_alpha = alpha.detach()
        return (alpha * rgb + (1.0 - alpha) * flow) * mask
