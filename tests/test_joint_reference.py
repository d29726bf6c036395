"""The arm's joint reference: speed and acceleration limits, the lag re-sync, and the base-frame transforms."""

from __future__ import annotations

import mujoco
import numpy as np

from robosubtask_env import gen3
from robosubtask_env.joint_reference import (
    MAX_JOINT_ACCEL,
    RESYNC_TOLERANCE,
    JointReference,
    base_from_world,
    world_from_base,
)

DT = 0.05


def test_a_far_target_is_approached_within_the_acceleration_and_speed_limits() -> None:
    ref = JointReference(DT)
    ref.reset(np.zeros(7))
    far = np.full(7, 3.0)
    speeds = []
    for _ in range(40):
        q_from, q_to = ref.step(far)
        speeds.append((q_to - q_from) / DT)
    speeds = np.array(speeds)
    assert np.all(np.abs(np.diff(speeds, axis=0, prepend=0.0)) <= MAX_JOINT_ACCEL * DT + 1e-12)
    assert np.all(np.abs(speeds) <= gen3.VELOCITY_LIMITS + 1e-12)
    assert np.allclose(np.abs(speeds[-1]), gen3.VELOCITY_LIMITS)  # it got to full speed, not stuck


def test_a_lagging_arm_resyncs_the_reference_and_a_small_lag_does_not() -> None:
    ref = JointReference(DT)
    ref.reset(np.zeros(7))
    ref.step(np.full(7, 0.2))
    small = ref.q - 0.5 * RESYNC_TOLERANCE
    ref.resync_if_lagging(small)
    assert not np.allclose(ref.q, small) and np.any(ref.qd)
    big = ref.q - 2 * RESYNC_TOLERANCE
    ref.resync_if_lagging(big)
    assert np.allclose(ref.q, big) and not np.any(ref.qd)


def test_base_and_world_frames_round_trip() -> None:
    rng = np.random.default_rng(0)
    base_quat, quat = (q / np.linalg.norm(q) for q in rng.normal(size=(2, 4)))
    base_rot = np.empty(9)
    mujoco.mju_quat2Mat(base_rot, base_quat)
    base_rot = base_rot.reshape(3, 3)
    base_pos, pos = rng.uniform(-1, 1, (2, 3))
    local_pos, local_quat = base_from_world(pos, quat, base_pos, base_rot)
    assert np.allclose(local_pos, base_rot.T @ (pos - base_pos))
    back_pos, back_quat = world_from_base(local_pos, local_quat, base_pos, base_rot)
    assert np.allclose(back_pos, pos)
    assert np.isclose(abs(np.dot(back_quat, quat)), 1.0)
