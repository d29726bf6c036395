"""A free layout's carry pose above a pour start that is out of reach comes down until it is reachable
(chain seed 30: the pose above a far pour start was 1 cm out of reach and the move failed), and stays where
it was asked for when it is reachable."""

from __future__ import annotations

import numpy as np

from robosubtask_env.reachability import reachable
from skills.primitives.transport import RISE_STEP, _reachable_rise

#: Near the far edge of the arm's reach: reachable at this height, not 25 cm higher.
FAR = np.array([1.0, 0.0, 0.35])


def test_an_unreachable_rise_comes_down_to_the_highest_reachable_one() -> None:
    assert reachable(FAR).reachable and not reachable(FAR + [0.0, 0.0, 0.25]).reachable
    rise = _reachable_rise(FAR, None, 0.25)
    assert 0.0 < rise < 0.25
    assert reachable(FAR + [0.0, 0.0, rise]).reachable
    assert not reachable(FAR + [0.0, 0.0, rise + RISE_STEP]).reachable


def test_a_reachable_rise_is_kept() -> None:
    assert _reachable_rise(FAR, None, 0.05) == 0.05
