"""The hand extractor: shapes, determinism, bad input, tracking a moving blob, and robustness to a view shift."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from segmenter.extract import EXTRACTORS, GridExtractor, get_extractor
from segmenter.extract.hand import (
    MOTION_CHANNELS,
    STREAM_DIM,
    WHERE_CHANNELS,
    GridHandExtractor,
    HandExtractor,
    table_box,
)

H, W = 120, 160
TABLE = (20, 45, 140, 115)  # x0, y0, x1, y1 of the synthetic table


def scene(path: list[tuple[float, float]], seed: int = 0) -> np.ndarray:
    """Frames of a dark wall, a lit wooden table with two still objects, and a skin-coloured blob + arm moving
    along ``path`` (blob centres in pixels), with mild sensor noise."""
    rng = np.random.default_rng(seed)
    base = np.full((H, W, 3), 40, np.uint8)
    x0, y0, x1, y1 = TABLE
    base[y0:y1, x0:x1] = (190, 150, 110)
    cv2.circle(base, (40, 100), 5, (200, 30, 30), -1)
    cv2.rectangle(base, (110, 95), (120, 105), (30, 160, 40), -1)
    frames = []
    for cx, cy in path:
        img = base.copy()
        cv2.line(img, (0, 0), (int(cx), int(cy)), (220, 40, 200), 6)  # the sleeve, from the image corner
        cv2.circle(img, (int(round(cx)), int(round(cy))), 7, (230, 180, 150), -1)
        noisy = img.astype(np.float32) + rng.normal(0, 2.0, img.shape)
        frames.append(np.clip(noisy, 0, 255).astype(np.uint8))
    return np.stack(frames)


def reach_path(n: int = 60) -> list[tuple[float, float]]:
    """Rest, then a reach from (40, 60) to (120, 90), then rest."""
    rest = n // 6
    move = n - 2 * rest
    xs = [40.0] * rest + list(np.linspace(40, 120, move)) + [120.0] * rest
    ys = [60.0] * rest + list(np.linspace(60, 90, move)) + [90.0] * rest
    return list(zip(xs, ys))


def warp(frames: np.ndarray, dx: float, dy: float, degrees: float) -> np.ndarray:
    """The clip seen by a camera shifted by (dx, dy) pixels and rolled by ``degrees``."""
    m = cv2.getRotationMatrix2D((W / 2, H / 2), degrees, 1.0)
    m[:, 2] += (dx, dy)
    return np.stack([cv2.warpAffine(f, m, (W, H), borderMode=cv2.BORDER_REFLECT) for f in frames])


def test_shapes_and_registration():
    clip = scene(reach_path(30))
    where, motion = HandExtractor()(clip)
    assert where.shape == motion.shape == (STREAM_DIM, 30)
    assert where.dtype == motion.dtype == np.float32
    assert np.isfinite(where).all() and np.isfinite(motion).all()
    assert len(WHERE_CHANNELS) == len(MOTION_CHANNELS) == STREAM_DIM
    assert {"hand", "grid+hand"} <= set(EXTRACTORS)
    both = get_extractor("grid+hand")
    assert isinstance(both, GridHandExtractor) and isinstance(get_extractor("hand"), HandExtractor)
    rgb, flow = both(clip)
    assert both.dims == (768 + STREAM_DIM, 768 + STREAM_DIM) == (rgb.shape[0], flow.shape[0])
    grid_rgb, grid_flow = GridExtractor()(clip)
    np.testing.assert_array_equal(rgb[:768], grid_rgb)
    np.testing.assert_array_equal(flow[768:], motion)


def test_one_frame_clip():
    where, motion = HandExtractor()(scene([(50.0, 60.0)]))
    assert where.shape == motion.shape == (STREAM_DIM, 1)
    assert np.isfinite(where).all() and np.isfinite(motion).all()


def test_deterministic_and_independent_of_the_clip_before():
    a, b = scene(reach_path(40), seed=1), scene(reach_path(40)[::-1], seed=2)
    first = HandExtractor()(a)
    extractor = HandExtractor()
    extractor(b)
    after_other = extractor(a)
    again = extractor(a)
    for x, y, z in zip(first, after_other, again, strict=True):
        np.testing.assert_array_equal(x, y)
        np.testing.assert_array_equal(x, z)


@pytest.mark.parametrize(
    ("frames", "message"),
    [
        (np.zeros((5, H, W), np.uint8), r"\(T, H, W, 3\)"),
        (np.zeros((0, H, W, 3), np.uint8), "non-empty"),
        (np.zeros((5, H, W, 3), np.float32), "uint8"),
        (np.zeros((5, 2, 2, 3), np.uint8), "at least 4 x 4"),
    ],
)
def test_bad_input_is_named(frames, message):
    with pytest.raises(ValueError, match=message):
        HandExtractor()(frames)


def test_table_box_finds_the_table():
    frame = cv2.resize(scene([(40.0, 60.0)])[0], (96, 72), interpolation=cv2.INTER_AREA)
    x0, y0, x1, y1 = table_box(frame)
    tx0, ty0, tx1, ty1 = (v * 96 / W for v in TABLE)
    assert tx0 - 1 <= x0 < x1 <= tx1 + 1 and ty0 - 1 <= y0 < y1 <= ty1 + 1  # inside the table
    assert (x1 - x0) * (y1 - y0) > 0.6 * (tx1 - tx0) * (
        ty1 - ty0
    )  # most of it: the blurred rim stops the fill
    assert table_box(np.full((72, 96, 3), 90, np.uint8)) == (0.0, 0.0, 96.0, 72.0)  # all one colour: no table


def test_hand_track_follows_the_blob():
    path = reach_path(60)
    where, motion = HandExtractor()(scene(path))
    hand_x = where[WHERE_CHANNELS.index("hand_x")]
    from_start = where[WHERE_CHANNELS.index("from_start_dist")]
    true_x = (np.array([p[0] for p in path]) - TABLE[0]) / (TABLE[2] - TABLE[0])
    moving = slice(15, 50)
    assert np.corrcoef(hand_x[moving], true_x[moving])[0, 1] > 0.95
    assert abs(hand_x[-1] - true_x[-1]) < 0.1  # the tracker ends on the blob, in table widths
    assert from_start[-1] > 0.5 > from_start[5]  # moved 80 of 120 table pixels from where it started
    energy = motion[MOTION_CHANNELS.index("energy")]
    assert energy[30] > 10 * max(energy[3], 1e-6)  # motion while reaching, none at rest
    assert motion[MOTION_CHANNELS.index("hand_vx")][30] > 0  # moving right


def relative_change(a: tuple[np.ndarray, ...], b: tuple[np.ndarray, ...]) -> float:
    """How much features ``b`` differ from ``a`` (both streams), as a share of ``a``'s own variation over time."""
    x, y = np.concatenate(a), np.concatenate(b)
    return float(np.linalg.norm(y - x) / np.linalg.norm(x - x.mean(axis=1, keepdims=True)))


@pytest.mark.parametrize(("dx", "dy", "degrees"), [(4.0, -3.0, 3.0), (0.0, 0.0, -3.0), (6.0, 4.0, 0.0)])
def test_view_shift_changes_hand_features_less_than_grid_features(dx, dy, degrees):
    clip = scene(reach_path(60))
    shifted = warp(clip, dx, dy, degrees)
    hand, grid = HandExtractor(), GridExtractor()
    hand_change = relative_change(hand(clip), hand(shifted))
    grid_change = relative_change(grid(clip), grid(shifted))
    assert hand_change < 0.5 * grid_change, (hand_change, grid_change)
