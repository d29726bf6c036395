"""The one minimum-jerk profile and the one slerp (mink's SO3.interpolate through mju_*) of the world layer."""

from __future__ import annotations

import numpy as np
import pytest

from robosubtask_env.interpolation import Turn, minimum_jerk, slerp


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
        assert np.array_equal(Turn(q0, q1)(u), expected), (q0, q1, u)  # the prepared turn, too


def test_minimum_jerk_of_one_number_is_numpys_scalar_arithmetic_to_the_last_bit():
    def numpy_scalar(
        x: float,
    ) -> np.float64:  # what the function computed for one number before its fast path
        u = np.clip(np.asarray(x, dtype=float), 0.0, 1.0)
        return u**3 * (10.0 - 15.0 * u + 6.0 * u**2)

    rng = np.random.default_rng(1)
    u = np.concatenate([rng.uniform(-0.2, 1.2, 20000), 10.0 ** -rng.uniform(0, 12, 2000), [0.0, 1.0, 0.5]])
    got = np.array([minimum_jerk(float(x)) for x in u])
    assert np.array_equal(got, [numpy_scalar(float(x)) for x in u])
    assert np.array_equal(minimum_jerk(np.float64(0.37)), numpy_scalar(0.37))
    assert (
        isinstance(minimum_jerk(0.3), np.floating) and minimum_jerk(-1.0) == 0.0 and minimum_jerk(3.0) == 1.0
    )


def test_a_prepared_turn_keeps_its_own_start_and_checks_its_fraction():
    q0, q1 = _axis_angle([0.3, -0.2, 1.0], 0.4), _axis_angle([1.0, 0.5, 0.0], 2.0)
    turn = Turn(q0, q1)
    expected = slerp(q0, q1, 0.3)
    q0[:] = 0.0  # the caller's array changes afterwards: the turn does not
    assert np.array_equal(turn(0.3), expected) and np.allclose(turn(1.0), q1)
    with pytest.raises(ValueError, match="fraction"):
        turn(-0.1)
