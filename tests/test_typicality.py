"""segmenter.typicality: the input check that tells a demonstration-like feature sequence from one unlike any."""

import numpy as np
import pytest

from segmenter.typicality import (
    ACTIVITY_FACTOR,
    ACTIVITY_FACTORS,
    FALLBACK_MAX_TYPICALITY,
    MIN_ACTIVITY,
    TYPICALITY_FACTOR,
    check_input,
    input_bounds,
)

RNG = np.random.default_rng(0)
MEAN = RNG.normal(size=40).astype(np.float32)
STD = RNG.uniform(0.5, 2.0, size=40).astype(np.float32)


def _like_training(frames: int = 300) -> np.ndarray:
    return MEAN[:, None] + STD[:, None] * RNG.normal(size=(40, frames))


def test_features_drawn_from_the_training_statistics_pass():
    check = check_input(_like_training(), MEAN, STD)
    assert check.typicality == pytest.approx(1.0, abs=0.1) and check.activity == pytest.approx(1.0, abs=0.1)
    assert check.problem is None


def test_a_still_video_has_no_activity_whatever_its_features():
    still = np.repeat(_like_training(1), 300, axis=1)
    check = check_input(still, MEAN, STD)
    assert check.activity < MIN_ACTIVITY and "nothing moves" in check.problem


def test_features_far_from_the_training_statistics_are_refused():
    far = _like_training() + 3 * FALLBACK_MAX_TYPICALITY * STD[:, None]
    check = check_input(far, MEAN, STD)
    assert check.typicality > FALLBACK_MAX_TYPICALITY and "far outside" in check.problem


def test_dead_channels_do_not_count():
    std = STD.copy()
    std[:5] = 0.0
    feats = _like_training()
    feats[:5] = 1e6  # a channel constant in training says nothing about a new video
    assert check_input(feats, MEAN, std).problem is None


@pytest.mark.parametrize("shape", [(39, 300), (40, 0), (40,)])
def test_bad_shapes_name_the_problem(shape):
    with pytest.raises(ValueError, match="do not fit|shape"):
        check_input(np.zeros(shape), MEAN, STD)


def test_bounds_are_the_training_videos_largest_and_scale_the_limits():
    videos = [_like_training() for _ in range(3)]
    bounds = input_bounds(videos, MEAN, STD)
    assert bounds["typicality"] == max(check_input(v, MEAN, STD).typicality for v in videos)
    assert bounds["activity"] == max(check_input(v, MEAN, STD).activity for v in videos)
    check = check_input(_like_training(), MEAN, STD, bounds)
    assert check.max_typicality == pytest.approx(TYPICALITY_FACTOR * bounds["typicality"], abs=1e-3)
    assert check.max_activity == pytest.approx(ACTIVITY_FACTOR * bounds["activity"], abs=1e-3)
    assert check.problem is None


def test_features_that_change_far_more_than_in_training_are_refused():
    bounds = input_bounds([_like_training()], MEAN, STD)
    flicker = _like_training()
    flicker[:, ::20] += 40 * STD[:, None]  # one frame in 20 jumps far: typical median frame, huge changes
    check = check_input(flicker, MEAN, STD, bounds)
    assert check.typicality < check.max_typicality < check.activity
    assert "change far more" in check.problem
    assert check_input(flicker, MEAN, STD).problem is None  # no stored bounds: no activity limit


def test_the_activity_limit_is_the_extractors_own():
    bounds = input_bounds([_like_training()], MEAN, STD)
    moving = _like_training()
    moving *= 1.6  # 1.6x the training video's activity: within the grid factor, beyond the hand one
    grid, hand = check_input(moving, MEAN, STD, bounds), check_input(moving, MEAN, STD, bounds, "hand")
    assert hand.max_activity == pytest.approx(ACTIVITY_FACTORS["hand"] * bounds["activity"], abs=1e-3)
    assert hand.max_activity < grid.activity == hand.activity < grid.max_activity
    assert grid.problem is None and "change far more" in hand.problem


def test_no_training_videos_is_an_error():
    with pytest.raises(ValueError, match="at least one"):
        input_bounds([], MEAN, STD)
