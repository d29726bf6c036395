"""segmenter.typicality: the input check that tells a demonstration-like feature sequence from one unlike any."""

import numpy as np
import pytest

from segmenter.typicality import MAX_TYPICALITY, MIN_ACTIVITY, check_input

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
    far = _like_training() + 3 * MAX_TYPICALITY * STD[:, None]
    check = check_input(far, MEAN, STD)
    assert check.typicality > MAX_TYPICALITY and "far outside" in check.problem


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
