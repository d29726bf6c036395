"""Behaviour of the Cartesian (position) and quaternion DMPs: reproduction, generalisation, timing, errors."""

from __future__ import annotations

import json

import numpy as np
import pytest
from demo_shapes import tilt_demo, wipe_demo

from skills import (
    CartesianDMP,
    OrientationDMP,
    quat_conjugate,
    quat_from_rotvec,
    quat_multiply,
    quat_to_rotvec,
    transport_demo,
)

DT = 1e-3
START = np.array([0.40, -0.20, 0.30])
GOAL = np.array([0.60, 0.20, 0.10])


def rmse(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.sum((a - b) ** 2, axis=1))))


@pytest.fixture(scope="module")
def demo() -> tuple[np.ndarray, np.ndarray]:
    return transport_demo(START, GOAL, lift=0.15, duration=2.0, dt=DT)


@pytest.fixture(scope="module")
def dmp(demo) -> CartesianDMP:
    return CartesianDMP(n_basis=30).fit(DT, demo[1])


@pytest.mark.parametrize("n_basis", [20, 30])
def test_reproduces_demo_below_1mm(demo, n_basis):
    t, x_demo = demo
    model = CartesianDMP(n_basis=n_basis).fit(DT, x_demo)
    t_out, x, xd, xdd = model.rollout(dt=DT)
    assert t_out.shape == t.shape and x.shape == x_demo.shape == xd.shape == xdd.shape
    assert rmse(x, x_demo) < 1e-3
    assert model.tau == pytest.approx(t[-1])


def test_fit_from_times_equals_fit_from_dt_and_coarse_demo_works(demo):
    t, x_demo = demo
    by_dt = CartesianDMP().fit(DT, x_demo)
    by_times = CartesianDMP().fit(t + 5.0, x_demo)  # an offset clock must not matter
    np.testing.assert_allclose(by_times.weights, by_dt.weights, rtol=1e-6, atol=1e-9)
    t10, x10 = transport_demo(START, GOAL, lift=0.15, duration=2.0, dt=0.01)
    _, x, _, _ = CartesianDMP().fit(t10, x10).rollout(dt=DT)
    assert rmse(x[::10], x10) < 1e-3


@pytest.mark.parametrize(
    ("start", "goal"),
    [
        ([0.30, 0.10, 0.20], [0.50, -0.30, 0.40]),
        ([0.60, 0.20, 0.10], [0.40, -0.20, 0.30]),  # swapped: the goal lies across the start
        ([0.50, 0.00, 0.25], [0.52, 0.01, 0.25]),
    ],
)
def test_new_goal_reached_within_1mm_by_1_5_tau(dmp, start, goal):
    t, x, xd, _ = dmp.rollout(start=start, goal=goal, tau=dmp.tau, dt=DT, duration=1.5 * dmp.tau)
    assert t[-1] == pytest.approx(1.5 * dmp.tau)
    np.testing.assert_allclose(x[0], start)
    assert np.linalg.norm(x[-1] - np.asarray(goal)) < 1e-3
    assert np.linalg.norm(xd[-1]) < 1e-2


def test_goal_across_start_keeps_shape_instead_of_mirroring(demo, dmp):
    _, x_demo = demo
    bump = x_demo[:, 2] - np.linspace(x_demo[0, 2], x_demo[-1, 2], len(x_demo))
    start, goal = GOAL.copy(), START.copy()  # displacement reversed in every axis
    _, x, _, _ = dmp.rollout(start=start, goal=goal)
    bump_new = x[:, 2] - np.linspace(start[2], goal[2], len(x))
    assert bump.max() > 0.1
    # The demonstrated upward arc stays upward (Ijspeert's (g - x0) scaling would flip it downwards).
    assert bump_new.max() > 0.5 * bump.max()
    assert bump_new.min() > -0.02


def test_stretching_tau_changes_timing_not_shape(dmp):
    _, x1, xd1, _ = dmp.rollout(tau=2.0, dt=DT)
    _, x2, xd2, _ = dmp.rollout(tau=4.0, dt=DT)
    assert len(x2) == 2 * len(x1) - 1
    assert np.max(np.linalg.norm(x2[::2] - x1, axis=1)) < 5e-4  # same path at twice the time
    np.testing.assert_allclose(xd2[::2], xd1 / 2.0, atol=2e-3)
    mid = len(x1) // 2
    assert np.linalg.norm(x2[mid] - x1[mid]) > 0.05  # but slower: at t = 1 s it is elsewhere


def test_goal_equal_to_start_still_moves_as_demonstrated():
    centre = np.array([0.50, 0.00, 0.10])
    _, loop = wipe_demo(centre, radius=0.05, loops=2, duration=4.0, dt=DT)
    assert np.linalg.norm(loop[-1] - loop[0]) < 1e-9
    model = CartesianDMP(n_basis=30).fit(DT, loop)
    here = np.array([0.35, 0.12, 0.20])
    _, x, _, _ = model.rollout(start=here, goal=here)
    assert np.ptp(x[:, 0]) > 0.09  # circles of radius 5 cm, not a collapse to a point
    assert rmse(x, loop - loop[0] + here) < 1e-3


def test_goal_equal_to_start_follows_the_linear_decomposition(demo, dmp):
    # y(t) = x(t) - x0 is linear in the displacement: y = (g - x0) h(t) + F(t); with g = x0 only F is left.
    _, x_demo = demo
    _, x_same, _, _ = dmp.rollout(start=START, goal=START)
    shapeless = CartesianDMP.from_dict({**dmp.to_dict(), "weights": np.zeros((30, 3)).tolist()})
    _, h, _, _ = shapeless.rollout(start=np.zeros(3), goal=np.ones(3))
    _, x_rep, _, _ = dmp.rollout()
    expected = (x_rep - START) - (GOAL - START) * h
    assert np.max(np.abs(x_same - START - expected)) < 1e-9
    assert np.max(np.linalg.norm(x_same - START, axis=1)) > 0.05


def test_online_step_matches_rollout_and_follows_a_moving_goal(dmp):
    _, x_ref, _, _ = dmp.rollout(dt=DT)
    state = dmp.initial_state(START, GOAL)
    for k in range(1, 101):  # 20 ms control period, sub-stepped internally at 1 ms
        state = dmp.step(state, 0.02)
        assert state.t == pytest.approx(0.02 * k)
    np.testing.assert_allclose(state.x, x_ref[2000], atol=1e-12)
    moved = GOAL + np.array([0.05, -0.03, 0.02])
    jumps = {}
    for goal_alpha in (None, 10.0):
        model = CartesianDMP.from_dict({**dmp.to_dict(), "goal_alpha": goal_alpha})
        state, nominal = model.initial_state(START, GOAL), model.initial_state(START, GOAL)
        jump = 0.0
        for k in range(150):  # the goal moves at t = 0.8 s, as when servoing updates it
            state = model.step(state, 0.02, goal=moved if k >= 40 else None)
            nominal = model.step(nominal, 0.02)
            if 40 <= k < 43:
                jump = max(jump, float(np.linalg.norm(state.xdd - nominal.xdd)))
        assert np.linalg.norm(state.x - moved) < 1e-3
        assert np.linalg.norm(nominal.x - GOAL) < 1e-3
        jumps[goal_alpha] = jump
    assert jumps[None] > 1.0  # an unfiltered goal step kicks the acceleration ...
    assert jumps[10.0] < 0.5 * jumps[None]  # ... the goal filter spreads it out


def test_lwr_regression_improves_with_more_basis_functions(demo):
    _, x_demo = demo
    errors = [
        rmse(CartesianDMP(n_basis=n, regression="lwr").fit(DT, x_demo).rollout()[1], x_demo)
        for n in (30, 100)
    ]
    assert errors[1] < errors[0] and errors[1] < 2e-3


def test_dict_and_file_round_trip(tmp_path, dmp):
    data = json.loads(json.dumps(dmp.to_dict()))
    copy = CartesianDMP.from_dict(data)
    goal = GOAL + 0.1
    np.testing.assert_array_equal(copy.rollout(goal=goal)[1], dmp.rollout(goal=goal)[1])
    path = dmp.save(tmp_path / "reach.json")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["reach.json"]  # no temporary file left behind
    loaded = CartesianDMP.load(path)
    np.testing.assert_array_equal(loaded.weights, dmp.weights)
    with pytest.raises(FileNotFoundError, match="missing.json"):
        CartesianDMP.load(tmp_path / "missing.json")
    with pytest.raises(ValueError, match="not a CartesianDMP"):
        CartesianDMP.from_dict({**data, "type": "OrientationDMP"})
    with pytest.raises(ValueError, match="lacks weights"):
        CartesianDMP.from_dict({k: v for k, v in data.items() if k != "weights"})


def test_bad_input_is_a_clear_error(demo, dmp):
    _, x_demo = demo
    with pytest.raises(ValueError, match="at least 3 samples"):
        CartesianDMP().fit(DT, x_demo[:2])
    bad = x_demo.copy()
    bad[7, 1] = np.nan
    with pytest.raises(ValueError, match="NaN.*sample 7"):
        CartesianDMP().fit(DT, bad)
    with pytest.raises(ValueError, match="2-D"):
        CartesianDMP().fit(DT, x_demo[:, 0])
    with pytest.raises(ValueError, match="velocities have 2 dimensions"):
        CartesianDMP().fit(DT, x_demo, velocities=np.zeros((len(x_demo), 2)))
    with pytest.raises(ValueError, match="times must have shape"):
        CartesianDMP().fit(np.arange(10) * DT, x_demo)
    with pytest.raises(ValueError, match="strictly increasing"):
        CartesianDMP().fit(np.zeros(len(x_demo)), x_demo)
    with pytest.raises(ValueError, match="dt must be a positive"):
        CartesianDMP().fit(-1.0, x_demo)
    with pytest.raises(ValueError, match=r"goal must have shape \(3,\)"):
        dmp.rollout(goal=[0.1, 0.2])
    with pytest.raises(ValueError, match="start contains NaN"):
        dmp.rollout(start=[0.1, np.nan, 0.2])
    with pytest.raises(ValueError, match="tau must be a positive"):
        dmp.rollout(tau=0.0)
    with pytest.raises(ValueError, match="not been fitted"):
        CartesianDMP().rollout()
    with pytest.raises(ValueError, match="n_basis"):
        CartesianDMP(n_basis=1)


def test_cross_check_against_movement_primitives(demo, dmp):
    mp = pytest.importorskip("movement_primitives.dmp")
    t, x_demo = demo
    reference = mp.DMP(n_dims=3, execution_time=float(t[-1]), dt=DT, n_weights_per_dim=30, int_dt=DT)
    reference.imitate(t, x_demo)
    _, y = reference.open_loop(step_function="euler")
    _, x, _, _ = dmp.rollout(dt=DT)
    assert rmse(y, x_demo) < 1e-3  # the reference reproduces the demo too ...
    assert rmse(x, y) < 1e-3  # ... and both reproductions agree


# ---------------------------------------------------------------------------- orientation


def test_quaternion_helpers_are_consistent():
    rng = np.random.default_rng(0)
    axes = rng.normal(size=(50, 3))
    r = axes / np.linalg.norm(axes, axis=1, keepdims=True) * rng.uniform(0.0, 3.0, size=(50, 1))
    q = quat_from_rotvec(r)
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0)
    np.testing.assert_allclose(quat_to_rotvec(q), r, atol=1e-10)
    np.testing.assert_allclose(quat_to_rotvec(-q), r, atol=1e-10)  # q and -q are the same rotation
    ident = quat_multiply(q, quat_conjugate(q))
    np.testing.assert_allclose(ident, np.tile([1.0, 0, 0, 0], (50, 1)), atol=1e-12)


@pytest.fixture(scope="module")
def tilt() -> tuple[np.ndarray, np.ndarray, OrientationDMP]:
    q0 = np.array([0.0, 1.0, 0.0, 0.0])  # tool pointing down
    _, quats = tilt_demo(q0, axis=(0.0, 1.0, 0.0), angle=1.6, duration=3.0, dt=DT)
    return q0, quats, OrientationDMP(n_basis=30).fit(DT, quats)


def angle_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.linalg.norm(quat_to_rotvec(quat_multiply(a, quat_conjugate(b))), axis=-1)


def test_orientation_dmp_reproduces_and_generalises(tilt):
    q0, quats, model = tilt
    _, q, omega, _ = model.rollout(dt=DT)
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0, atol=1e-12)
    assert np.degrees(angle_between(q, quats).max()) < 0.2
    # goal == start: the tilt is still performed (the demo's own start equals its goal)
    assert angle_between(q, q0[None]).max() == pytest.approx(1.6, abs=0.01)
    goal = quat_multiply(quat_from_rotvec([0.0, 0.0, 0.6]), q0)
    _, q_new, _, _ = model.rollout(goal=goal, duration=1.5 * model.tau)
    assert np.degrees(angle_between(q_new[-1], goal)) < 0.05
    assert angle_between(q_new, q0[None]).max() > 1.4


def test_orientation_round_trip_and_bad_input(tilt, tmp_path):
    _, quats, model = tilt
    copy = OrientationDMP.load(model.save(tmp_path / "pour.json"))
    np.testing.assert_array_equal(copy.rollout()[1], model.rollout()[1])
    with pytest.raises(ValueError, match="quaternions has 3 dimensions"):
        OrientationDMP().fit(DT, quats[:, :3])
    zero = quats.copy()
    zero[5] = 0.0
    with pytest.raises(ValueError, match="zero quaternion"):
        OrientationDMP().fit(DT, zero)
    with pytest.raises(ValueError, match=r"goal must be a \(w, x, y, z\) quaternion"):
        model.rollout(goal=[1.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="not a OrientationDMP"):
        OrientationDMP.from_dict({**model.to_dict(), "type": "CartesianDMP"})


def test_single_quaternion_fast_paths_match_the_batched_ones():
    rng = np.random.default_rng(1)
    a, b = rng.normal(size=(2, 6, 4))
    a /= np.linalg.norm(a, axis=1, keepdims=True)
    r = rng.normal(size=(6, 3))
    r[0] = 1e-10  # the small-angle branch
    for i in range(6):
        np.testing.assert_allclose(quat_multiply(a[i], b[i]), quat_multiply(a, b)[i], atol=1e-14)
        np.testing.assert_allclose(quat_to_rotvec(a[i]), quat_to_rotvec(a)[i], atol=1e-12)
        np.testing.assert_allclose(quat_from_rotvec(r[i]), quat_from_rotvec(r)[i], atol=1e-14)


@pytest.mark.parametrize("goal_alpha", [None, 10.0])
def test_step_equals_one_acceleration_per_sub_step_to_the_last_bit(dmp, goal_alpha):
    """step() evaluates the basis for all its sub-steps at once; the result is the plain sub-step loop's."""
    model = CartesianDMP.from_dict({**dmp.to_dict(), "goal_alpha": goal_alpha})
    tilt = OrientationDMP(n_basis=20).fit(*tilt_demo([1.0, 0.0, 0.0, 0.0], duration=1.0))
    for m, goal in ((model, GOAL + [0.03, -0.02, 0.01]), (tilt, None)):
        state = m.initial_state(m.demo_start, m.demo_goal, tau=1.3 * m.tau)
        ref = state
        for _ in range(12):
            state = m.step(state, 0.05, goal=goal, tau=1.3 * m.tau)
            target = ref.goal if goal is None else np.asarray(goal, dtype=float)
            n_sub = int(np.ceil(0.05 / m.integration_dt - 1e-9))
            h, x, xd, xdd, g, s = 0.05 / n_sub, ref.x, ref.xd, ref.xdd, ref.goal, ref.s
            decay = np.exp(-m.alpha_s * h / (1.3 * m.tau))
            for _ in range(n_sub):
                g = (
                    target
                    if m.goal_alpha is None
                    else m._advance(g, m._error(target, g), h * m.goal_alpha / (1.3 * m.tau))
                )
                xdd = m.acceleration(x, xd, s, ref.start, g, 1.3 * m.tau)
                xd = xd + h * xdd
                x = m._advance(x, xd, h)
                s *= decay
            assert (
                np.array_equal(state.x, x) and np.array_equal(state.xd, xd) and np.array_equal(state.xdd, xdd)
            )
            assert state.s == s and np.array_equal(state.goal, g)
            ref = state
