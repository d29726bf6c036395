"""The pour's pinch path (:func:`skills.primitives.tools.pour_path`): in a free layout the pinch keeps the
finger-swing margin over the container's rim on the way back too (the arm lags the commanded tilt there, so a
margin that shrank with the command let the lower finger catch the rim), and the single tasks' path is
untouched by the margin."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from skills.dmp_orientation import quat_conjugate, quat_multiply, quat_to_rotvec
from skills.primitives.base import SkillFailure
from skills.primitives.pour_pose import END_INSET, POUR_END_OFFSET, end_offset
from skills.primitives.tools import FINGER_SWING, RIM_GAP, Rim, fit_tilt_dmp, pour_path, slow_return

ANGLE = 1.65
Q0 = np.array([0.5, 0.5, -0.5, 0.5])  # a side grasp's tool orientation (any unit quaternion will do)
MOUTH = (np.array([0.5, 0.1, 0.18]), np.array([0.5, 0.035, 0.14]))
RIM = 0.09
OFFSET = 0.026
CUP = Rim(height=RIM, centre=np.array([0.5, 0.0]), radius=0.046, bottle_radius=0.031, bottle_length=0.131)


def _path(rim: Rim | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    _, quats, _, _ = fit_tilt_dmp(ANGLE).rollout(start=Q0, goal=Q0, tau=7.0, dt=0.02)
    tilt = np.array([abs(quat_to_rotvec(quat_multiply(q, quat_conjugate(Q0)))[0]) for q in quats])
    positions, targets = pour_path(quats, Q0, MOUTH, OFFSET, 0.0, ANGLE, rim)
    return positions, targets, tilt


def test_the_rim_margin_holds_its_peak_on_the_way_back() -> None:
    positions, _, tilt = _path(CUP)
    top = int(np.argmax(tilt))
    full = RIM + RIM_GAP + FINGER_SWING * np.sin(min(tilt[top], np.pi / 2))
    assert tilt[-1] < 0.1 * tilt[top]  # the path does come back upright
    back = positions[top:, 2]
    assert np.all(back >= full - 1e-9), (back.min(), full)
    # ... which the current tilt alone would not ask for: the margin is lower for the tilts on the way back.
    assert np.any(RIM + RIM_GAP + FINGER_SWING * np.sin(tilt[top:]) < full - 0.02)


def test_without_a_rim_the_path_is_the_mouth_path() -> None:
    free, targets_free, _ = _path(CUP)
    fixed, targets_fixed, tilt = _path(None)
    np.testing.assert_array_equal(targets_free, targets_fixed)  # the margin moves the pinch, never turns it
    assert np.all(free[:, 2] >= fixed[:, 2]) and np.any(free[:, 2] > fixed[:, 2] + 0.01)
    np.testing.assert_allclose(fixed[0], MOUTH[0] - OFFSET * np.array([0.0, 0.0, 1.0]), atol=1e-3)
    at_full = int(np.argmax(tilt))
    assert np.linalg.norm(fixed[at_full, :2] - MOUTH[1][:2]) < OFFSET + 1e-3  # the mouth is at its end point


BOWL = Rim(height=0.05, centre=np.array([0.5, 0.0]), radius=0.074, bottle_radius=0.031, bottle_length=0.131)


def _underside_over_rim(rim: Rim, tilt: float, along: float, z: float) -> float | None:
    """Sampled: the height (m) of the bottle's underside where it is over the rim's outer edge (None: nowhere)."""
    s, c = np.sin(tilt), np.cos(tilt)
    u = np.linspace(-OFFSET, rim.bottle_length, 4001)
    a = along - rim.bottle_radius * c + u * s
    h = z - rim.bottle_radius * s - u * c
    if not (a.min() <= rim.radius <= a.max()):
        return None
    return float(np.interp(rim.radius, a, h))


def test_the_body_floor_puts_the_underside_just_over_the_rim() -> None:
    for tilt in (0.4, 0.8, 1.2, 1.6):
        for along in (0.04, 0.06, 0.08):
            z = BOWL.body_floor(tilt, along, OFFSET)
            over = _underside_over_rim(BOWL, tilt, along, z)
            if (
                over is None
                and along - BOWL.bottle_radius * np.cos(tilt) - OFFSET * np.sin(tilt) > BOWL.radius
            ):
                assert z == -np.inf  # wholly beside the rim
            elif over is None:  # wholly over the container: its base corner clears the rim
                base = z - BOWL.bottle_radius * np.sin(tilt) - BOWL.bottle_length * np.cos(tilt)
                assert abs(base - (BOWL.height + RIM_GAP)) < 1e-9
            else:
                assert abs(over - (BOWL.height + RIM_GAP)) < 1e-4, (tilt, along, over)
    assert BOWL.body_floor(1.6, 0.074 + 0.031 + 0.03, OFFSET) == -np.inf  # the bottle is wholly beside it


def test_a_bowl_pour_keeps_the_bottle_over_its_rim() -> None:
    _, quats, _, _ = fit_tilt_dmp(ANGLE).rollout(start=Q0, goal=Q0, tau=7.0, dt=0.02)
    tilt = np.array([abs(quat_to_rotvec(quat_multiply(q, quat_conjugate(Q0)))[0]) for q in quats])
    centre = np.array([0.5, 0.0, 0.005])
    side = np.array([0.0, 1.0, 0.0])  # the pour direction of yaw 0
    mouth = (centre + 0.119 * side + [0, 0, 0.045 + 0.137], centre + 0.043 * side + [0, 0, 0.045 + 0.05])
    clear, old = [], []
    for rim in (BOWL, None):
        positions, _ = pour_path(quats, Q0, mouth, OFFSET, 0.0, ANGLE, rim)
        for t, p in zip(tilt, positions):
            over = _underside_over_rim(BOWL, float(t), float(p[1] - centre[1]), float(p[2]))
            if over is not None:
                (clear if rim is not None else old).append(over - BOWL.height)
    assert min(clear) >= RIM_GAP - 1e-4, min(clear)
    assert min(old) < 0.0  # the mouth path alone brings the bottle down onto this rim


def test_a_free_layouts_mouth_ends_a_fixed_inset_inside_any_containers_wall() -> None:
    objects = {"red_cup": "cup", "yellow_bowl": "bowl", "box": "box"}
    ctx = SimpleNamespace(env=SimpleNamespace(spec_task=SimpleNamespace(objects=objects)))
    ctx.memory = SimpleNamespace(free_layout=False)
    assert end_offset(ctx, "yellow_bowl") == POUR_END_OFFSET  # the single tasks keep theirs
    ctx.memory.free_layout = True
    cup, bowl = end_offset(ctx, "red_cup"), end_offset(ctx, "yellow_bowl")
    assert cup[0] == pytest.approx(0.042 - END_INSET) and bowl[0] == pytest.approx(0.07 - END_INSET)
    assert cup[1] == bowl[1] == POUR_END_OFFSET[1]
    with pytest.raises(SkillFailure, match="box is not a container"):
        end_offset(ctx, "box")


def test_the_return_is_resampled_slower_and_the_rest_kept() -> None:
    _, quats, _, _ = fit_tilt_dmp(ANGLE).rollout(start=Q0, goal=Q0, tau=7.0, dt=0.02)
    positions, targets = pour_path(quats, Q0, MOUTH, OFFSET, 0.0, ANGLE, CUP)
    slow_p, slow_q = slow_return(positions, targets, quats, Q0, 2)
    n_back = len(slow_p) - len(positions)  # the return got this many more steps
    assert (
        0.2 * len(positions) < n_back < 0.4 * len(positions)
    )  # the demonstration's return: 30 % of the pour
    keep = len(positions) - n_back - 1
    np.testing.assert_array_equal(slow_p[:keep], positions[:keep])
    np.testing.assert_allclose(slow_p[-1], positions[-1]) and np.testing.assert_allclose(
        slow_q[-1], targets[-1]
    )
    step, slow_step = (
        np.linalg.norm(np.diff(p[-n_back:], axis=0), axis=1).max() for p in (positions, slow_p)
    )
    assert slow_step <= 0.55 * step
    np.testing.assert_allclose(np.linalg.norm(slow_q, axis=1), 1.0)
