"""A free layout's carry near the far edge of the reach (skills.primitives.transport): an object that cannot be
lifted straight up there first rises on a slant towards the arm's base (chain seed 30: crossed at the pour start's
height instead, the bottle swept a cup aside); where the pose above a pour start had to come down for reach, the
carry first crosses level to the farthest reachable fraction of the way (not on a slope from the lift); the pour
start is come down to only once the arm is still (chain seed 6: the bottle landed on the bowl's rim while the arm
still swung from the crossing)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

import skills.primitives.transport as transport
from robosubtask_env.catalog import get_kind
from robosubtask_env.reachability import reachable
from skills.primitives.grasping import grasp_height

#: Near the far edge of the reach: reachable at this height, not 20 cm higher (tests/test_move_rise.py's).
FAR = np.array([1.0, 0.0, 0.35])
BOTTLE = get_kind("bottle")
HOLD = grasp_height(BOTTLE)  # the pinch above the held bottle's base (m)


@pytest.fixture
def moves(monkeypatch):
    """The transports asked for (goal positions), none executed."""
    asked: list[np.ndarray] = []

    def record(ctx, dmp, goal, quat=None, **kwargs):
        asked.append(np.asarray(goal, dtype=float))
        ctx.target_pos = np.asarray(goal, dtype=float).copy()

    monkeypatch.setattr(transport, "transport_to", record)
    return asked


def _ctx(pos: np.ndarray) -> SimpleNamespace:
    return SimpleNamespace(target_pos=pos.copy(), target_quat=None)


def test_an_object_not_liftable_where_it_is_rises_on_a_slant_towards_the_base(moves) -> None:
    safe = FAR[2] - HOLD + 0.2  # its base 20 cm higher: out of reach straight above
    assert not reachable(FAR + [0.0, 0.0, 0.2]).reachable
    transport.off_the_edge(_ctx(FAR), None, BOTTLE, safe, 0.2)
    assert len(moves) == 1
    point = moves[0]
    assert point[2] == pytest.approx(FAR[2] + 0.2)  # at the safe height ...
    assert 0.0 < FAR[0] - point[0] <= max(transport.EDGE_STEPS) and point[1] == pytest.approx(
        0.0
    )  # ... inward
    assert reachable(point).reachable


def test_an_object_liftable_where_it_is_is_left_to_the_carry(moves) -> None:
    transport.off_the_edge(_ctx(FAR), None, BOTTLE, FAR[2] - HOLD + 0.05, 0.2)
    transport.off_the_edge(_ctx(FAR), None, BOTTLE, FAR[2] - HOLD - 0.05, 0.2)  # already above
    assert moves == []


def test_a_lowered_approach_crosses_level_first(moves) -> None:
    here = np.array([0.4, 0.0, 0.5])
    goal = np.array([1.1, 0.1, 0.2])  # beyond the reach at the lift's height: the 0.9 point is not within it
    transport._cross_level(_ctx(here), None, goal, None, 0.2)
    assert len(moves) == 1
    point = moves[0]
    assert point[2] == pytest.approx(here[2])  # level: no slope from the lift
    f = (point[0] - here[0]) / (goal[0] - here[0])
    assert f == pytest.approx((point[1] - here[1]) / (goal[1] - here[1]))  # on the way
    assert any(abs(f - g) < 1e-9 for g in transport.CROSS_FRACTIONS) and f < max(transport.CROSS_FRACTIONS)
    assert reachable(point).reachable
    for g in transport.CROSS_FRACTIONS:  # the farthest reachable one
        if g > f + 1e-9:
            level = here + g * (goal - here)
            level[2] = here[2]
            assert not reachable(level).reachable


def test_hold_still_waits_for_the_joints_and_no_longer() -> None:
    acts: list[np.ndarray] = []
    speeds = iter([0.5, 0.2, 0.01])

    class Ctx(SimpleNamespace):
        def act(self, pos, quat=None, gripper=None):
            acts.append(pos)
            self.obs = {"robot": {"qvel": np.full(7, next(speeds))}}

    ctx = Ctx(target_pos=FAR, target_quat=None, obs={"robot": {"qvel": np.full(7, 1.0)}})
    transport.hold_still(ctx)
    assert len(acts) == 3 and all(np.array_equal(a, FAR) for a in acts)
    ctx.obs = {"robot": {"qvel": np.zeros(7)}}
    transport.hold_still(ctx)
    assert len(acts) == 3
