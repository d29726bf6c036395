"""The one minimum-jerk profile and the one slerp (mink's SO3.interpolate through mju_*) of the world layer."""

from __future__ import annotations

import numpy as np
import pytest

from robosubtask_env.interpolation import minimum_jerk, slerp


def _axis_angle(axis, angle: float) -> np.ndarray:
    axis = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    return np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * axis])


def test_minimum_jerk_rests_at_both_ends_and_is_symmetric():
    u = np.linspace(0.0, 1.0, 101)
    p = minimum_jerk(u)
    assert p[0] == 0.0 and p[-1] == 1.0 and np.all(np.diff(p) >= 0)
    assert np.allclose(p + p[::-1], 1.0)
    speed = np.gradient(p, u)
    assert speed[0] < 1e-3 and speed[-1] < 1e-3 and speed[50] == pytest.approx(1.875, rel=1e-3)
    assert minimum_jerk(-0.5) == 0.0 and minimum_jerk(2.0) == 1.0


def test_slerp_turns_at_constant_rate_along_the_shortest_arc():
    q0 = _axis_angle([0.3, -0.2, 1.0], 0.4)
    q1 = _axis_angle([1.0, 0.5, 0.0], 2.0)
    assert np.allclose(slerp(q0, q1, 0.0), q0) and np.allclose(slerp(q0, q1, 1.0), q1)
    angles = []
    for u in (0.25, 0.5, 0.75):
        q = slerp(q0, q1, u)
        assert np.linalg.norm(q) == pytest.approx(1.0)
        angles.append(2 * np.arccos(min(1.0, abs(float(np.dot(q0, q))))))
    assert np.allclose(np.diff([0.0, *angles]), angles[0])  # equal steps
    assert np.allclose(slerp(q0, -q1, 0.5), slerp(q0, q1, 0.5))  # q and -q are one rotation
    assert np.allclose(slerp(q0, q0, 0.3), q0)
    with pytest.raises(ValueError, match="fraction"):
        slerp(q0, q1, 1.5)
    # A rounding error past the end (minimum_jerk(1 - 1e-16) gives 1.0000000000000002) is the end itself:
    # it once stopped a pick & give demonstration.
    assert np.allclose(slerp(q0, q1, 1.0 + 2e-16), q1) and np.allclose(slerp(q0, q1, -2e-16), q0)


def test_slerp_gives_minks_so3_interpolation_to_the_last_bit():
    from mink.lie import SO3

    rng = np.random.default_rng(0)
    for i in range(500):
        q0 = rng.normal(size=4)
        q0 /= np.linalg.norm(q0)
        q1 = [rng.normal(size=4), q0 + 1e-7 * rng.normal(size=4), -q0, q0][i % 4]
        q1 = q1 / np.linalg.norm(q1)
        u = float(rng.uniform()) if i % 5 else float(i % 2)
        expected = SO3(wxyz=q0).interpolate(SO3(wxyz=q1), u).wxyz
        assert np.array_equal(slerp(q0, q1, u), expected), (q0, q1, u)
