"""MS-TCN, MS-TCN++ and RoboSubtaskNet, all built from one :class:`ModelConfig`.

Every model maps features (B, D, T) and a frame mask (B, 1, T) to per-stage logits (S, B, C, T); stage
s > 0 refines the softmax of stage s - 1. Padded frames come out as zeros.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import torch
from torch import nn
from torch.nn import functional as F

from .fusion import AttentionFusion
from .layers import DilatedResidualLayer, DualDilatedLayer, dilation_schedule

#: Model names accepted by :func:`build_model`.
MODEL_NAMES: tuple[str, ...] = ("mstcn", "mstcnpp", "robosubtasknet")

#: RoboSubtaskNet's default: both streams projected to 64 channels before the gate (docs/segmenter.md).
DEFAULT_FUSION_DIM = 64


@dataclass
class ModelConfig:
    """Architecture hyper-parameters; stored in checkpoints as a plain dict."""

    name: str
    input_dim: int
    num_classes: int
    stages: int = 4  # total stages, the first included
    layers: int = 10  # layers per (refinement) stage
    channels: int = 64
    dropout: float = 0.5
    dilations: str = "exp"
    pg_layers: int = 11  # MS-TCN++ prediction-generation layers
    fusion_dim: int | None = None  # RoboSubtaskNet: project each stream to this size before the gate

    def to_dict(self) -> dict:
        """Plain-dict form for checkpoints."""
        return asdict(self)

    @classmethod
    def defaults(cls, name: str, input_dim: int, num_classes: int, **overrides) -> ModelConfig:
        """The published defaults of model ``name`` with optional overrides.

        Raises:
            ValueError: for an unknown model name.
        """
        if name not in MODEL_NAMES:
            raise ValueError(f"unknown model {name!r}; choose from {', '.join(MODEL_NAMES)}")
        base = {
            "mstcn": {},
            "mstcnpp": {"stages": 4},
            "robosubtasknet": {"dilations": "fib-release", "fusion_dim": DEFAULT_FUSION_DIM},
        }[name]
        base.update({k: v for k, v in overrides.items() if v is not None})
        if base.get("fusion_dim") == 0:  # 0: the gate acts on the raw feature streams
            base["fusion_dim"] = None
        return cls(name=name, input_dim=input_dim, num_classes=num_classes, **base)


class _Stage(nn.Module):
    """1x1 conv in, a stack of residual layers, 1x1 conv to class logits (all masked)."""

    def __init__(self, in_dim: int, num_classes: int, layers: list[nn.Module], channels: int):
        super().__init__()
        self.conv_in = nn.Conv1d(in_dim, channels, 1)
        self.layers = nn.ModuleList(layers)
        self.conv_out = nn.Conv1d(channels, num_classes, 1)

    def forward(self, x: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        out = self.conv_in(x) * mask
        for layer in self.layers:
            out = layer(out, mask)
        return self.conv_out(out) * mask


class SingleStage(_Stage):
    """An MS-TCN stage: dilated residual layers with the given dilations."""

    def __init__(self, in_dim: int, num_classes: int, dilations: list[int], channels: int, dropout: float):
        super().__init__(
            in_dim, num_classes, [DilatedResidualLayer(d, channels, dropout) for d in dilations], channels
        )


class PredictionGeneration(_Stage):
    """MS-TCN++ first stage: layer i fuses dilations 2^(L-1-i) and 2^i."""

    def __init__(self, in_dim: int, num_classes: int, num_layers: int, channels: int, dropout: float):
        layers = [
            DualDilatedLayer(2 ** (num_layers - 1 - i), 2**i, channels, dropout) for i in range(num_layers)
        ]
        super().__init__(in_dim, num_classes, layers, channels)


class MultiStageModel(nn.Module):
    """A first stage, then refinement stages on the previous stage's softmax; optional fusion in front."""

    def __init__(self, config: ModelConfig) -> None:
        super().__init__()
        if config.stages < 1 or config.layers < 1:
            raise ValueError(f"stages and layers must be positive, got {config.stages}, {config.layers}")
        self.config = config
        c = config
        self.fusion: AttentionFusion | None = None
        in_dim = c.input_dim
        if c.name == "robosubtasknet":
            if c.input_dim % 2:
                raise ValueError(f"fusion needs an even input size (two streams), got {c.input_dim}")
            self.fusion = AttentionFusion(c.input_dim // 2, c.fusion_dim)
            in_dim = self.fusion.out_dim
        dil = dilation_schedule(c.dilations, c.layers)
        if c.name == "mstcnpp":
            first: nn.Module = PredictionGeneration(in_dim, c.num_classes, c.pg_layers, c.channels, c.dropout)
        else:
            first = SingleStage(in_dim, c.num_classes, dil, c.channels, c.dropout)
        self.stages = nn.ModuleList(
            [first]
            + [
                SingleStage(c.num_classes, c.num_classes, dil, c.channels, c.dropout)
                for _ in range(c.stages - 1)
            ]
        )

    def forward(self, x: torch.Tensor, mask: torch.Tensor) -> torch.Tensor:
        """Per-stage logits (S, B, C, T) of features ``x`` (B, D, T) under ``mask`` (B, 1, T)."""
        if x.shape[1] != self.config.input_dim:
            raise ValueError(f"model expects {self.config.input_dim} feature channels, got {x.shape[1]}")
        if self.fusion is not None:
            x = self.fusion(x, mask)
        out = self.stages[0](x, mask)
        outputs = [out]
        for stage in self.stages[1:]:
            out = stage(F.softmax(out, dim=1) * mask, mask)
            outputs.append(out)
        return torch.stack(outputs)

    @property
    def last_alpha(self) -> torch.Tensor | None:
        """Fusion gate (B, D, T) of the last forward pass (RoboSubtaskNet only)."""
        return None if self.fusion is None else self.fusion.last_alpha


def build_model(config: ModelConfig | dict) -> MultiStageModel:
    """Instantiate a model from a :class:`ModelConfig` or its dict form."""
    if isinstance(config, dict):
        config = ModelConfig(**config)
    return MultiStageModel(config)


def count_parameters(model: nn.Module) -> int:
    """Number of trainable parameters."""
    return sum(p.numel() for p in model.parameters() if p.requires_grad)
