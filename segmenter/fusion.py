"""Attention fusion of the RGB and flow streams (RoboSubtaskNet).

alpha_t = sigmoid(W_a [f_rgb; f_flow] + b_a) in [0, 1]^D and
f_fused = alpha_t * f_rgb + (1 - alpha_t) * f_flow, so D (not 2D) channels go on.
The last gate is kept in :attr:`AttentionFusion.last_alpha` for inspection.
"""

from __future__ import annotations

import torch
from torch import nn


class AttentionFusion(nn.Module):
    """Per-frame, per-channel convex gate between two equally sized streams."""

    def __init__(self, stream_dim: int) -> None:
        super().__init__()
        self.stream_dim = stream_dim
        self.gate = nn.Conv1d(2 * stream_dim, stream_dim, 1)  # W_a, b_a applied at every frame
        self.last_alpha: torch.Tensor | None = None

    def forward(self, x: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        """Fuse ``x`` = [f_rgb; f_flow] of shape (B, 2D, T) into (B, D, T).

        Raises:
            ValueError: if ``x`` does not have 2D channels.
        """
        if x.shape[1] != 2 * self.stream_dim:
            raise ValueError(f"fusion expects {2 * self.stream_dim} input channels, got {x.shape[1]}")
        rgb, flow = x[:, : self.stream_dim], x[:, self.stream_dim :]
        alpha = torch.sigmoid(self.gate(x))
        self.last_alpha = alpha.detach()
        return (alpha * rgb + (1.0 - alpha) * flow) * mask
