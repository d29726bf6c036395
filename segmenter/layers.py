"""Building blocks: dilation schedules and the dilated residual layers of MS-TCN and MS-TCN++.

Every layer takes features (B, F, T) and a frame mask (B, 1, T) with 1 on real frames and 0 on padding,
and returns masked features of the same shape.
"""

from __future__ import annotations

import torch
from torch import nn
from torch.nn import functional as F

#: Names accepted by :func:`dilation_schedule`.
SCHEDULES: tuple[str, ...] = ("exp", "fib-paper", "fib-release")


def fibonacci(n: int) -> list[int]:
    """The first ``n`` Fibonacci numbers F_1..F_n = 1, 1, 2, 3, 5, ..."""
    seq = [1, 1]
    while len(seq) < n:
        seq.append(seq[-1] + seq[-2])
    return seq[:n]


def dilation_schedule(name: str, num_layers: int) -> list[int]:
    """Dilations of ``num_layers`` layers.

    * ``exp``: 2^l (MS-TCN), 1, 2, 4, 8, ...
    * ``fib-paper``: d_l = F_(l+1), l = 0, 1, ..., as written in the RoboSubtaskNet paper: 1, 1, 2, 3, 5, ...
    * ``fib-release``: the authors' released code, F_(l+2): 1, 2, 3, 5, 8, ...

    Raises:
        ValueError: for an unknown name or a non-positive layer count.
    """
    if num_layers < 1:
        raise ValueError(f"num_layers must be positive, got {num_layers}")
    if name == "exp":
        return [2**i for i in range(num_layers)]
    if name == "fib-paper":
        return fibonacci(num_layers)
    if name == "fib-release":
        return fibonacci(num_layers + 1)[1:]
    raise ValueError(f"unknown dilation schedule {name!r}; choose from {', '.join(SCHEDULES)}")


def receptive_field(dilations: list[int], kernel_size: int = 3) -> int:
    """Receptive field in frames of a stack of dilated convolutions."""
    return 1 + sum((kernel_size - 1) * d for d in dilations)


class DilatedResidualLayer(nn.Module):
    """Dilated conv (kernel 3) -> ReLU -> 1x1 conv -> dropout, added to the input (MS-TCN)."""

    def __init__(self, dilation: int, channels: int, dropout: float) -> None:
        super().__init__()
        self.conv_dilated = nn.Conv1d(channels, channels, 3, padding=dilation, dilation=dilation)
        self.conv_1x1 = nn.Conv1d(channels, channels, 1)
        self.dropout = nn.Dropout(dropout)

    def forward(self, x: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        out = self.dropout(self.conv_1x1(F.relu(self.conv_dilated(x))))
        return (x + out) * mask


class DualDilatedLayer(nn.Module):
    """MS-TCN++ prediction-generation layer: two dilated convs (two dilations) fused by a 1x1 conv."""

    def __init__(self, dilation_a: int, dilation_b: int, channels: int, dropout: float) -> None:
        super().__init__()
        self.conv_a = nn.Conv1d(channels, channels, 3, padding=dilation_a, dilation=dilation_a)
        self.conv_b = nn.Conv1d(channels, channels, 3, padding=dilation_b, dilation=dilation_b)
        self.fuse = nn.Conv1d(2 * channels, channels, 1)
        self.dropout = nn.Dropout(dropout)

    def forward(self, x: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        out = self.fuse(torch.cat([self.conv_a(x), self.conv_b(x)], dim=1))
        out = self.dropout(F.relu(out))
        return (x + out) * mask
