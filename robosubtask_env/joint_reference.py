"""The arm's joint reference: a pinch-site target in the world -> joint targets the Gen3 can follow.

Each control step, :meth:`JointReference.step` turns the target into the arm's base frame, takes one mink IK
step from the current reference (:class:`~robosubtask_env.ik.ArmIK`) and clamps the step to the joint speed
limits and :data:`MAX_JOINT_ACCEL`; the env then ramps the position actuators from the old reference to the
new one. The reference, not the measured joints, is what the next step starts from, so a contact that holds
an arm back does not bend the commanded trajectory, unless the lag exceeds :data:`RESYNC_TOLERANCE`.
"""

from __future__ import annotations

import mujoco
import numpy as np

from robosubtask_env import gen3
from robosubtask_env.ik import ArmIK

#: If a joint lags its reference by more than this (rad), e.g. blocked by a contact, the IK reference is
#: re-synchronised with the measured joints so targets do not wind up.
RESYNC_TOLERANCE = 0.25
#: The joint reference is also limited in acceleration (rad/s^2), so that the measured joint speeds, not only
#: the commanded ones, stay within the Gen3's limits (a jump in commanded speed makes the PD loop overshoot).
MAX_JOINT_ACCEL = 8.0


def _quat_of(rot: np.ndarray) -> np.ndarray:
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, rot.flatten())
    return quat


def base_from_world(
    pos: np.ndarray, quat: np.ndarray, base_pos: np.ndarray, base_rot: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """A world pose (position, quaternion w, x, y, z) in the frame of a base at ``base_pos`` / ``base_rot``."""
    inv = np.empty(4)
    mujoco.mju_negQuat(inv, _quat_of(base_rot))
    local_quat = np.empty(4)
    mujoco.mju_mulQuat(local_quat, inv, quat)
    return base_rot.T @ (pos - base_pos), local_quat


def world_from_base(
    pos: np.ndarray, quat: np.ndarray, base_pos: np.ndarray, base_rot: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The inverse of :func:`base_from_world`."""
    world_quat = np.empty(4)
    mujoco.mju_mulQuat(world_quat, _quat_of(base_rot), quat)
    return base_rot @ pos + base_pos, world_quat


class JointReference:
    """The commanded joint positions and speeds of the arm, advanced one control period at a time.

    Args:
        control_dt: the control period (s).
    """

    def __init__(self, control_dt: float) -> None:
        self.dt = float(control_dt)
        self.ik = ArmIK(self.dt)
        self.q = np.zeros(7)
        self.qd = np.zeros(7)

    def reset(self, q_arm: np.ndarray) -> None:
        """Start from the measured joints, at rest."""
        self.q = np.array(q_arm, dtype=float)
        self.qd = np.zeros(7)
        self.ik.reset(self.q)

    def restore(self, q: np.ndarray, qd: np.ndarray) -> None:
        """Take over a saved reference (an unpickled env)."""
        self.q, self.qd = np.array(q, dtype=float), np.array(qd, dtype=float)
        self.ik.reset(self.q)

    def resync_if_lagging(self, q_measured: np.ndarray) -> None:
        """Re-start from the measured joints when one lags the reference by more than the tolerance."""
        if np.max(np.abs(q_measured - self.q)) > RESYNC_TOLERANCE:
            self.reset(q_measured.copy())

    def step(self, q_to: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Move the reference towards ``q_to`` within the speed and acceleration limits: (from, to)."""
        q_from = self.q.copy()
        speed = np.clip(
            (q_to - q_from) / self.dt,
            self.qd - MAX_JOINT_ACCEL * self.dt,
            self.qd + MAX_JOINT_ACCEL * self.dt,
        )
        self.qd = np.clip(speed, -gen3.VELOCITY_LIMITS, gen3.VELOCITY_LIMITS)
        self.q = q_from + self.qd * self.dt
        self.ik.reset(self.q)
        return q_from, self.q

    def solve(self, base_pos: np.ndarray, base_quat: np.ndarray) -> np.ndarray:
        """One IK step towards a pinch-site pose in the arm's base frame (unclamped joint targets)."""
        return self.ik.solve(base_pos, base_quat)

    def pinch_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """The pinch site's pose at the reference, in the base frame."""
        return self.ik.pinch_pose()
