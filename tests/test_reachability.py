"""Plan-stage reachability (robosubtask_env.reachability, used by the skills through skills.reachability): Pinocchio's Gen3 against MuJoCo, reachable and unreachable goals."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from robosubtask_env import gen3
from robosubtask_env.reachability import (
    ORIENTATION_TOLERANCE,
    POSITION_TOLERANCE,
    Pose,
    ReachabilityChecker,
    reachable,
)
from robosubtask_env.scene import compile_scene
from robosubtask_env.task import REACH_BAND
from robosubtask_env.tasks import PICK_PLACE

#: Tool pointing straight down (the grasp orientation of the skills) and pointing along +x.
DOWN = np.array([0.0, 1.0, 0.0, 0.0])
FORWARD = np.array([np.cos(np.pi / 4), 0.0, np.sin(np.pi / 4), 0.0])


@pytest.fixture(scope="module")
def table() -> ReachabilityChecker:
    return ReachabilityChecker()


@pytest.fixture(scope="module")
def free() -> ReachabilityChecker:
    """No work surface: pure kinematics with joint limits."""
    return ReachabilityChecker(surface_z=None)


@pytest.fixture(scope="module")
def scene():
    model = compile_scene(PICK_PLACE)
    return model, mujoco.MjData(model), gen3.arm_qpos_indices(model)


def _mujoco_pinch(scene, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    model, data, adr = scene
    data.qpos[adr] = q
    mujoco.mj_kinematics(model, data)
    site = data.site(gen3.PINCH_SITE)
    return site.xpos.copy(), site.xmat.reshape(3, 3).copy()


def _quat(rot: np.ndarray) -> np.ndarray:
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, rot.flatten())
    return quat


def _angle(r_a: np.ndarray, r_b: np.ndarray) -> float:
    return float(np.arccos(np.clip((np.trace(r_a.T @ r_b) - 1.0) / 2.0, -1.0, 1.0)))


def test_pinocchio_forward_kinematics_matches_the_task_scene(free, scene):
    rng = np.random.default_rng(0)
    for q in rng.uniform(free.lower, free.upper, size=(100, 7)):
        pos, rot = free.forward(q)
        ref_pos, ref_rot = _mujoco_pinch(scene, q)
        assert np.linalg.norm(pos - ref_pos) < 1e-3
        assert _angle(rot, ref_rot) < 1e-3


def test_fk_of_random_in_limit_configurations_is_reachable(free, scene):
    rng = np.random.default_rng(1)
    for q in rng.uniform(free.lower, free.upper, size=(40, 7)):
        pos, rot = free.forward(q)
        result = free.reachable(pos, _quat(rot))
        assert result.reachable, result.reason
        assert result.position_residual <= POSITION_TOLERANCE
        assert result.orientation_residual <= ORIENTATION_TOLERANCE
        assert np.all(result.q >= free.lower) and np.all(result.q <= free.upper)
        # The joints it returns reach the goal in MuJoCo too (an independent model of the same arm).
        got_pos, got_rot = _mujoco_pinch(scene, result.q)
        assert np.linalg.norm(got_pos - pos) < 2e-3 and _angle(got_rot, rot) < 2e-2


def test_goals_over_the_table_are_reachable_with_the_tool_down(table):
    # Where the task layouts put objects (REACH_BAND of the arm's axis, any bearing over the table), at grasp
    # and lift heights.
    goals = [
        Pose(np.array([r * np.cos(a), r * np.sin(a), z]), DOWN)
        for r in REACH_BAND
        for a in np.radians([-60.0, -30.0, 0.0, 30.0, 60.0])
        for z in (0.03, 0.1)
    ]
    assert table.check(goals) == []
    assert reachable([0.45, 0.1, 0.15]).reachable  # position only, shared default checker


def test_far_and_under_the_table_goals_fail_without_ik(table):
    far = table.reachable([1.2, 0.0, 0.2], DOWN)
    assert not far.reachable and "reach" in far.reason and far.iterations == 0
    assert far.position_residual == pytest.approx(
        np.linalg.norm([1.2, 0, 0.2] - table.shoulder) - table.reach
    )
    under = table.reachable([0.5, 0.0, -0.05])
    assert not under.reachable and "below the work surface" in under.reason and under.iterations == 0


def test_tool_pointing_up_from_the_table_fails_on_the_flange(table, free):
    up = np.array([0.0, 0.0, 0.0, 1.0])  # tool z axis up: the flange would sit 12 cm under the goal
    result = table.reachable([0.5, 0.0, 0.05], up)
    assert not result.reachable and "flange would be 70 mm below" in result.reason and result.iterations == 0
    low = table.reachable([0.5, 0.0, 0.25], up)  # the flange clears the table, but not the wrist behind it
    assert not low.reachable and "wrist below the work surface" in low.reason
    assert free.reachable([0.5, 0.0, 0.25], up).reachable  # kinematically fine without the table
    assert table.reachable([0.5, 0.0, 0.4], up).reachable


def test_goal_that_needs_joint_4_past_its_limit_fails():
    goal = ReachabilityChecker(surface_z=None).shoulder + [0.2, 0.0, 0.1]
    limited = ReachabilityChecker(surface_z=None)
    result = limited.reachable(goal, FORWARD)
    assert not result.reachable and "within the limits" in result.reason
    assert result.position_residual > 0.02
    widened = ReachabilityChecker(surface_z=None)
    widened.lower[3], widened.upper[3] = -3.1, 3.1  # J4 is +-2.66 rad on the Gen3
    solved = widened.reachable(goal, FORWARD)
    assert solved.reachable and abs(solved.q[3]) > 2.66


def test_check_reports_the_unreachable_goals_in_order(table):
    goals = [
        Pose([0.5, 0.0, 0.2], DOWN),
        Pose([1.5, 0.0, 0.2]),
        Pose([0.4, 0.2, 0.1]),
        Pose([0.4, 0.0, -0.1]),
    ]
    bad = table.check(goals)
    assert [u.index for u in bad] == [1, 3]
    assert "goal 1 at [1.5, 0.0, 0.2] is unreachable" in bad[0].reason


def test_same_seed_same_solution():
    goal = ([0.4, -0.2, 0.1], [0.0, 0.7071, 0.7071, 0.0])
    a, b = ReachabilityChecker(seed=3).reachable(*goal), ReachabilityChecker(seed=3).reachable(*goal)
    np.testing.assert_array_equal(a.q, b.q)


def test_bad_goals_are_named():
    with pytest.raises(ValueError, match="position"):
        Pose([0.1, np.nan, 0.2])
    with pytest.raises(ValueError, match="quat"):
        Pose([0.1, 0.0, 0.2], [0.0, 0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="position"):
        reachable([0.1, 0.2])
