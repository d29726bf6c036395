"""The two-stream Inflated 3D ConvNet (InceptionI3d, Carreira & Zisserman 2017) as a feature extractor.

The module and parameter names follow the public PyTorch conversion of the Kinetics checkpoints
(``rgb_imagenet.pt`` / ``flow_imagenet.pt``: ``Conv3d_1a_7x7.conv3d.weight``, ``Mixed_3b.b1b.bn.running_mean``,
``logits.conv3d.bias``, ...), so those files load with :func:`load_i3d`. Convolutions and pools use
TensorFlow's "SAME" padding, batch norms eps 1e-3. Input conventions: RGB scaled to [-1, 1]; flow (dx, dy)
clipped to [-20, 20] and divided by 20; 224 x 224 frames. The network halves time three times, so the
features after ``Mixed_5c`` (1024 channels, averaged over space) come at one per 8 frames.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import torch
import torch.nn.functional as F
from torch import nn

from segmenter.extract.flow import FlowEstimator, available_methods

#: Inception block name -> (input channels, [b0, b1a, b1b, b2a, b2b, b3b] output channels).
INCEPTION_BLOCKS: dict[str, tuple[int, tuple[int, int, int, int, int, int]]] = {
    "Mixed_3b": (192, (64, 96, 128, 16, 32, 32)),
    "Mixed_3c": (256, (128, 128, 192, 32, 96, 64)),
    "Mixed_4b": (480, (192, 96, 208, 16, 48, 64)),
    "Mixed_4c": (512, (160, 112, 224, 24, 64, 64)),
    "Mixed_4d": (512, (128, 128, 256, 24, 64, 64)),
    "Mixed_4e": (512, (112, 144, 288, 32, 64, 64)),
    "Mixed_4f": (528, (256, 160, 320, 32, 128, 128)),
    "Mixed_5b": (832, (256, 160, 320, 32, 128, 128)),
    "Mixed_5c": (832, (384, 192, 384, 48, 128, 128)),
}
FEATURE_DIM = 1024
TEMPORAL_STRIDE = 8
FLOW_CLIP = 20.0


def _same_padding(size: tuple[int, ...], kernel: tuple[int, ...], stride: tuple[int, ...]) -> list[int]:
    """F.pad amounts (last dim first) for TensorFlow's SAME padding of a (T, H, W) input."""
    pads: list[int] = []
    for n, k, s in zip(reversed(size), reversed(kernel), reversed(stride)):
        total = max(k - s, 0) if n % s == 0 else max(k - n % s, 0)
        pads += [total // 2, total - total // 2]
    return pads


class Unit3D(nn.Module):
    """Conv3d (SAME padding) + optional BatchNorm3d + optional ReLU; submodules ``conv3d`` and ``bn``."""

    def __init__(
        self,
        in_channels: int,
        out_channels: int,
        kernel: tuple[int, int, int] = (1, 1, 1),
        stride: tuple[int, int, int] = (1, 1, 1),
        batch_norm: bool = True,
        relu: bool = True,
        bias: bool = False,
    ) -> None:
        super().__init__()
        self.kernel, self.stride, self.relu = kernel, stride, relu
        self.conv3d = nn.Conv3d(in_channels, out_channels, kernel, stride, padding=0, bias=bias)
        self.bn = nn.BatchNorm3d(out_channels, eps=1e-3, momentum=0.01) if batch_norm else None

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        x = self.conv3d(F.pad(x, _same_padding(tuple(x.shape[2:]), self.kernel, self.stride)))
        if self.bn is not None:
            x = self.bn(x)
        return F.relu(x) if self.relu else x


class MaxPool3dSame(nn.Module):
    """Max pooling with SAME padding (zero padding: its inputs come after a ReLU)."""

    def __init__(self, kernel: tuple[int, int, int], stride: tuple[int, int, int]) -> None:
        super().__init__()
        self.kernel, self.stride = kernel, stride

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        x = F.pad(x, _same_padding(tuple(x.shape[2:]), self.kernel, self.stride))
        return F.max_pool3d(x, self.kernel, self.stride)


class InceptionBlock(nn.Module):
    """Four parallel branches (1x1; 1x1 -> 3x3; 1x1 -> 3x3; pool -> 1x1) concatenated on channels."""

    def __init__(self, in_channels: int, widths: tuple[int, int, int, int, int, int]) -> None:
        super().__init__()
        k3 = (3, 3, 3)
        self.b0 = Unit3D(in_channels, widths[0])
        self.b1a = Unit3D(in_channels, widths[1])
        self.b1b = Unit3D(widths[1], widths[2], k3)
        self.b2a = Unit3D(in_channels, widths[3])
        self.b2b = Unit3D(widths[3], widths[4], k3)
        self.b3a = MaxPool3dSame(k3, (1, 1, 1))
        self.b3b = Unit3D(in_channels, widths[5])
        self.out_channels = widths[0] + widths[2] + widths[4] + widths[5]

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return torch.cat(
            [self.b0(x), self.b1b(self.b1a(x)), self.b2b(self.b2a(x)), self.b3b(self.b3a(x))], dim=1
        )


class InceptionI3d(nn.Module):
    """InceptionI3d up to ``Mixed_5c`` plus the Kinetics ``logits`` layer.

    Args:
        in_channels: 3 for the RGB stream, 2 for the flow stream.
        num_classes: classes of the logits layer (400 in the public Kinetics checkpoints).
    """

    def __init__(self, in_channels: int = 3, num_classes: int = 400) -> None:
        super().__init__()
        self.in_channels = in_channels
        self.Conv3d_1a_7x7 = Unit3D(in_channels, 64, (7, 7, 7), (2, 2, 2))
        self.MaxPool3d_2a_3x3 = MaxPool3dSame((1, 3, 3), (1, 2, 2))
        self.Conv3d_2b_1x1 = Unit3D(64, 64)
        self.Conv3d_2c_3x3 = Unit3D(64, 192, (3, 3, 3))
        self.MaxPool3d_3a_3x3 = MaxPool3dSame((1, 3, 3), (1, 2, 2))
        self.MaxPool3d_4a_3x3 = MaxPool3dSame((3, 3, 3), (2, 2, 2))
        self.MaxPool3d_5a_2x2 = MaxPool3dSame((2, 2, 2), (2, 2, 2))
        for name, (cin, widths) in INCEPTION_BLOCKS.items():
            setattr(self, name, InceptionBlock(cin, widths))
        self.dropout = nn.Dropout(0.5)
        self.logits = Unit3D(FEATURE_DIM, num_classes, batch_norm=False, relu=False, bias=True)
        self._order = [
            "Conv3d_1a_7x7", "MaxPool3d_2a_3x3", "Conv3d_2b_1x1", "Conv3d_2c_3x3", "MaxPool3d_3a_3x3",
            "Mixed_3b", "Mixed_3c", "MaxPool3d_4a_3x3", "Mixed_4b", "Mixed_4c", "Mixed_4d", "Mixed_4e",
            "Mixed_4f", "MaxPool3d_5a_2x2", "Mixed_5b", "Mixed_5c",
        ]  # fmt: skip

    def mixed_5c(self, x: torch.Tensor) -> torch.Tensor:
        """(B, 1024, T/8, H/32, W/32) activations of ``Mixed_5c`` for a (B, C, T, H, W) clip."""
        if x.ndim != 5 or x.shape[1] != self.in_channels:
            raise ValueError(f"expected a (B, {self.in_channels}, T, H, W) clip, got {tuple(x.shape)}")
        for name in self._order:
            x = getattr(self, name)(x)
        return x

    def extract_features(self, x: torch.Tensor) -> torch.Tensor:
        """(B, 1024, ceil(T/8)) features: ``Mixed_5c`` averaged over space."""
        return self.mixed_5c(x).mean(dim=(3, 4))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        """(B, num_classes, T') class logits (spatial average, then the 1x1x1 logits convolution)."""
        feat = self.mixed_5c(x).mean(dim=(3, 4), keepdim=True)
        return self.logits(self.dropout(feat)).squeeze(-1).squeeze(-1)


def load_i3d(path: str | Path, in_channels: int) -> InceptionI3d:
    """An :class:`InceptionI3d` with the weights of a saved state dict (e.g. the public ``rgb_imagenet.pt``).

    Raises:
        FileNotFoundError: if ``path`` does not exist.
        ValueError: if the file is not a state dict of this architecture (names or shapes differ).
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"I3D weight file not found: {path}")
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # noqa: BLE001 - any unpickling failure means "not a weight file"
        raise ValueError(f"{path} is not a loadable PyTorch state dict: {exc}") from exc
    if isinstance(state, dict) and "state_dict" in state:
        state = state["state_dict"]
    if not isinstance(state, dict):
        raise ValueError(f"{path} does not hold a state dict")
    state = {k.removeprefix("module."): v for k, v in state.items()}
    num_classes = state["logits.conv3d.bias"].shape[0] if "logits.conv3d.bias" in state else 400
    model = InceptionI3d(in_channels, num_classes)
    try:
        missing, unexpected = model.load_state_dict(state, strict=False)
    except RuntimeError as exc:
        raise ValueError(f"{path}: weights do not fit InceptionI3d({in_channels} channels): {exc}") from exc
    missing = [k for k in missing if not k.endswith("num_batches_tracked")]
    if missing or unexpected:
        raise ValueError(
            f"{path}: not an InceptionI3d state dict (missing {missing[:3]}, unexpected {unexpected[:3]})"
        )
    return model.eval()


class I3DExtractor:
    """Two-stream I3D features, repeated to one column per frame (each covers 8 frames).

    Args:
        rgb_weights, flow_weights: state-dict files of the two streams.
        allow_random: build randomly initialised streams when no weight file is given (tests only).
        size: frames are resized to ``size`` x ``size``.
        chunk: frames per forward pass (a multiple of 8).
        seed: initialisation seed for random streams.

    Raises:
        ValueError: if a weight file is missing and ``allow_random`` is false, or ``chunk`` is not a
            multiple of 8.
    """

    name = "i3d"
    native_stride = TEMPORAL_STRIDE

    def __init__(
        self,
        rgb_weights: str | Path | None = None,
        flow_weights: str | Path | None = None,
        allow_random: bool = False,
        size: int = 224,
        chunk: int = 64,
        seed: int = 0,
    ) -> None:
        if chunk % TEMPORAL_STRIDE:
            raise ValueError(f"chunk must be a multiple of {TEMPORAL_STRIDE}, got {chunk}")
        if (rgb_weights is None or flow_weights is None) and not allow_random:
            raise ValueError(
                "the i3d extractor needs --i3d-rgb and --i3d-flow weight files (rgb/flow_imagenet.pt)"
            )
        torch.manual_seed(seed)
        self.rgb = load_i3d(rgb_weights, 3) if rgb_weights is not None else InceptionI3d(3).eval()
        self.flow_net = load_i3d(flow_weights, 2) if flow_weights is not None else InceptionI3d(2).eval()
        self.size, self.chunk = size, chunk
        self.flow = FlowEstimator("tvl1" if "tvl1" in available_methods() else "dis", dis_preset=1)

    @property
    def dims(self) -> tuple[int, int]:
        return FEATURE_DIM, FEATURE_DIM

    @property
    def frame_width(self) -> int:
        """Videos are decoded at most this wide for this extractor: a 16:9 frame keeps a short side of ``size``
        (the default 160 would make I3D upsample)."""
        return -(-self.size * 16 // 9)

    def _run(self, net: InceptionI3d, clip: np.ndarray, n_frames: int) -> np.ndarray:
        outs = []
        with torch.inference_mode():
            for start in range(0, len(clip), self.chunk):
                x = torch.from_numpy(np.ascontiguousarray(clip[start : start + self.chunk]))
                x = x.permute(3, 0, 1, 2).unsqueeze(0)  # (1, C, T, H, W)
                outs.append(net.extract_features(x)[0].numpy())
        feat = np.concatenate(outs, axis=1)
        return np.repeat(feat, TEMPORAL_STRIDE, axis=1)[:, :n_frames].astype(np.float32)

    def __call__(self, frames: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(1024, T) RGB and flow features of (T, H, W, 3) uint8 RGB frames."""
        frames = np.asarray(frames)
        if frames.ndim != 4 or frames.shape[-1] != 3 or len(frames) == 0:
            raise ValueError(f"frames must be a non-empty (T, H, W, 3) array, got {frames.shape}")
        s = self.size
        resized = np.stack([cv2.resize(f, (s, s), interpolation=cv2.INTER_LINEAR) for f in frames])
        rgb = resized.astype(np.float32) / 127.5 - 1.0
        flow = np.clip(self.flow.clip(resized), -FLOW_CLIP, FLOW_CLIP) / FLOW_CLIP
        n = len(frames)
        return self._run(self.rgb, rgb, n), self._run(self.flow_net, flow, n)
