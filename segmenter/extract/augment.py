"""Seeded image augmentation for the frame encoder, on uint8 batches, in plain torch.

One random affine warp per image (zoom, rotation, translation, horizontal flip: the camera moved) resamples
the stored frame to the encoder's input size, then photometric changes (brightness, per-channel gain,
channel order, contrast, saturation, grey, blur, noise: other light, skin, sleeve and table colours) and a random grey
occluder (clutter). Every draw comes from the ``torch.Generator`` passed in.
"""

from __future__ import annotations

import torch
import torch.nn.functional as F

from segmenter.extract.encoder import INPUT_HEIGHT, INPUT_WIDTH, PIXEL_MEAN, PIXEL_STD

#: Zoom (output covers 1/zoom of the frame side), rotation (degrees), shift (fraction of the half-side).
ZOOM = (1.0, 1.35)
ROTATION_DEG = 8.0
SHIFT = 0.12
FLIP_P = 0.5
#: Photometric ranges: overall gain, per-channel gain, contrast, saturation, additive bias.
BRIGHTNESS = (0.35, 1.7)
CHANNEL_GAIN = (0.7, 1.3)
CONTRAST = (0.6, 1.4)
SATURATION = (0.2, 1.8)
BIAS = 0.08
GREY_P = 0.15
#: Probability of permuting the colour channels (unseen table, sleeve and skin colours).
SHUFFLE_P = 0.3
BLUR_P = 0.5
BLUR_SIGMA = (0.3, 1.2)
NOISE_SIGMA = 0.03
#: Probability and side range (fraction of the image side) of one grey occluding rectangle.
OCCLUDE_P = 0.3
OCCLUDE_SIDE = (0.1, 0.3)
#: Side range of the coloured clutter patches (``augment(..., clutter=K)``: 0-K per image, distractor-like).
CLUTTER_SIDE = (0.05, 0.15)


def _uniform(n: int, lo: float, hi: float, gen: torch.Generator) -> torch.Tensor:
    return lo + (hi - lo) * torch.rand(n, generator=gen)


def _warp(images: torch.Tensor, gen: torch.Generator) -> torch.Tensor:
    """Random zoom / rotation / shift / flip, resampled to (INPUT_HEIGHT, INPUT_WIDTH)."""
    n = images.shape[0]
    scale = 1.0 / _uniform(n, *ZOOM, gen)
    angle = torch.deg2rad(_uniform(n, -ROTATION_DEG, ROTATION_DEG, gen))
    flip = torch.where(torch.rand(n, generator=gen) < FLIP_P, -1.0, 1.0)
    shift = _uniform(2 * n, -SHIFT, SHIFT, gen).view(n, 2)
    theta = torch.zeros(n, 2, 3)
    theta[:, 0, 0] = scale * torch.cos(angle) * flip
    theta[:, 0, 1] = -scale * torch.sin(angle)
    theta[:, 1, 0] = scale * torch.sin(angle) * flip
    theta[:, 1, 1] = scale * torch.cos(angle)
    theta[:, :, 2] = shift
    grid = F.affine_grid(theta, [n, 3, INPUT_HEIGHT, INPUT_WIDTH], align_corners=False)
    return F.grid_sample(images, grid, mode="bilinear", padding_mode="reflection", align_corners=False)


def _blur(images: torch.Tensor, gen: torch.Generator) -> torch.Tensor:
    """Gaussian blur (5-tap, separable) with a random sigma on a random subset of the images."""
    n = images.shape[0]
    pick = torch.rand(n, generator=gen) < BLUR_P
    if not pick.any():
        return images
    sigma = _uniform(int(pick.sum()), *BLUR_SIGMA, gen)
    taps = torch.arange(-2, 3, dtype=torch.float32)
    kernel = torch.exp(-(taps[None] ** 2) / (2 * sigma[:, None] ** 2))
    kernel = kernel / kernel.sum(dim=1, keepdim=True)
    sub = images[pick]
    m = sub.shape[0]
    # one kernel per image: fold the batch into channels and convolve grouped
    flat = sub.reshape(1, m * 3, *sub.shape[2:])
    kx = kernel.repeat_interleave(3, dim=0).view(m * 3, 1, 1, 5)
    flat = F.conv2d(F.pad(flat, (2, 2, 0, 0), mode="reflect"), kx, groups=m * 3)
    flat = F.conv2d(F.pad(flat, (0, 0, 2, 2), mode="reflect"), kx.transpose(2, 3), groups=m * 3)
    out = images.clone()
    out[pick] = flat.view_as(sub)
    return out


def _occlude(images: torch.Tensor, gen: torch.Generator) -> None:
    """Paint one grey rectangle into a random subset of the images (in place)."""
    n, _, h, w = images.shape
    for i in torch.nonzero(torch.rand(n, generator=gen) < OCCLUDE_P).flatten().tolist():
        side_h = max(1, int(h * float(_uniform(1, *OCCLUDE_SIDE, gen))))
        side_w = max(1, int(w * float(_uniform(1, *OCCLUDE_SIDE, gen))))
        top = int(torch.randint(0, h - side_h + 1, (1,), generator=gen))
        left = int(torch.randint(0, w - side_w + 1, (1,), generator=gen))
        images[i, :, top : top + side_h, left : left + side_w] = float(_uniform(1, 0.2, 0.8, gen))


def _clutter(images: torch.Tensor, gen: torch.Generator, most: int) -> None:
    """Paint 0..``most`` small rectangles of random colour into every image (in place): extra objects."""
    n, _, h, w = images.shape
    for i in range(n):
        for _ in range(int(torch.randint(0, most + 1, (1,), generator=gen))):
            side_h = max(1, int(h * float(_uniform(1, *CLUTTER_SIDE, gen))))
            side_w = max(1, int(w * float(_uniform(1, *CLUTTER_SIDE, gen))))
            top = int(torch.randint(0, h - side_h + 1, (1,), generator=gen))
            left = int(torch.randint(0, w - side_w + 1, (1,), generator=gen))
            colour = torch.rand(3, 1, 1, generator=gen)
            images[i, :, top : top + side_h, left : left + side_w] = colour


def augment(batch: torch.Tensor, gen: torch.Generator, clutter: int = 0) -> torch.Tensor:
    """uint8 (B, 3, H, W) frames -> float32 (B, 3, INPUT_HEIGHT, INPUT_WIDTH) augmented, normalised inputs.

    ``clutter`` > 0 also paints up to that many coloured patches per image (0 draws nothing for them, so
    the other draws are those of an augmentation without clutter)."""
    n = batch.shape[0]
    x = _warp(batch.float() / 255.0, gen)
    gain = _uniform(n, *BRIGHTNESS, gen).view(n, 1, 1, 1) * _uniform(3 * n, *CHANNEL_GAIN, gen).view(
        n, 3, 1, 1
    )
    x = x * gain
    perms = torch.stack([torch.randperm(3, generator=gen) for _ in range(n)])
    keep = torch.rand(n, generator=gen) >= SHUFFLE_P
    perms[keep] = torch.arange(3)
    x = torch.gather(x, 1, perms.view(n, 3, 1, 1).expand_as(x))
    mean = x.mean(dim=(1, 2, 3), keepdim=True)
    x = (x - mean) * _uniform(n, *CONTRAST, gen).view(n, 1, 1, 1) + mean
    grey = x.mean(dim=1, keepdim=True)
    sat = _uniform(n, *SATURATION, gen).view(n, 1, 1, 1)
    sat = torch.where(torch.rand(n, 1, 1, 1, generator=gen) < GREY_P, torch.zeros_like(sat), sat)
    x = grey + (x - grey) * sat
    x = x + _uniform(3 * n, -BIAS, BIAS, gen).view(n, 3, 1, 1)
    x = _blur(x, gen)
    x = x + NOISE_SIGMA * torch.rand(n, 1, 1, 1, generator=gen) * torch.randn(x.shape, generator=gen)
    _occlude(x, gen)
    if clutter > 0:
        _clutter(x, gen, clutter)
    x = x.clamp(0.0, 1.0)
    mean_t = torch.tensor(PIXEL_MEAN).view(1, 3, 1, 1)
    std_t = torch.tensor(PIXEL_STD).view(1, 3, 1, 1)
    return (x - mean_t) / std_t
