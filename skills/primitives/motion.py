"""DMP-driven Cartesian motions tracked through the env, and the programmed demonstrations skills learn from.

The transport DMP is learnt once on a canonical demonstration: a move of :data:`DEMO_DISTANCE` along +x,
optionally raised by a vertical arc. At run time the motion is expressed in a *travel frame* whose x axis is
the start-to-goal direction (scaled so that the move's length matches the demonstration's) and whose z axis
is as close to world up as possible, scaled down with the horizontal travel when it is shorter than the
demonstration's (so short and vertical moves carry no arc); the DMP is rolled out there from the origin to
the demonstration's goal and mapped back. Because the Hoffmann/Pastor forcing term is an absolute shape, this keeps the demonstrated
profile and arc whatever the direction and length of the move. Orientation, when it changes, follows a
minimum-jerk slerp (:func:`robosubtask_env.interpolation.slerp`) on the same clock.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from robosubtask_env.interpolation import minimum_jerk, slerp
from robosubtask_env.placement import yaw_quat
from skills.demos import transport_demo
from skills.dmp import CartesianDMP
from skills.dmp_orientation import quat_conjugate, quat_multiply, quat_to_rotvec
from skills.primitives.base import ExecutionContext, SkillFailure
from skills.reachability import reachable

__all__ = [
    "DEMO_DISTANCE",
    "converge",
    "fit_transport_dmp",
    "follow",
    "reachable_lift",
    "transport_path",
    "transport_to",
    "yaw_rotation",
]

#: Horizontal length of the canonical transport demonstration (m).
DEMO_DISTANCE = 0.3
#: Mean tool rotation rate of a transport (rad/s): faster turns saturate the wrist joints and the IK then
#: trades position for orientation, so the tool sags below its path.
MAX_TURN_RATE = 0.6


def fit_transport_dmp(lift: float = 0.0, n_basis: int = 30) -> CartesianDMP:
    """A transport DMP learnt from the canonical demonstration with a vertical arc of ``lift`` m."""
    t, x = transport_demo([0.0, 0.0, 0.0], [DEMO_DISTANCE, 0.0, 0.0], lift=lift, duration=1.0, dt=2e-3)
    return CartesianDMP(n_basis=n_basis).fit(t, x)


def transport_path(
    dmp: CartesianDMP, start: NDArray, goal: NDArray, tau: float, dt: float
) -> NDArray[np.float64]:
    """Positions every ``dt`` of a motion from ``start`` to ``goal`` lasting ``tau`` s (see module docstring)."""
    start, goal = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
    delta = goal - start
    length = float(np.linalg.norm(delta))
    n = int(round(tau / dt)) + 1
    if length < 1e-6:
        return np.tile(start, (n, 1))
    ex = delta / length
    up = np.array([0.0, 0.0, 1.0])
    if abs(ex[2]) > 0.95:  # a nearly vertical move: bend any arc towards the arm's base side (-x)
        up = np.array([-1.0, 0.0, 0.0])
    ez = up - np.dot(up, ex) * ex
    ez /= np.linalg.norm(ez)
    # The demonstrated arc keeps its height on long moves and shrinks with the horizontal travel of short or
    # steep ones (a lift of a few centimetres must not swing the tool sideways).
    arc = min(1.0, float(np.hypot(delta[0], delta[1])) / DEMO_DISTANCE)
    frame = np.column_stack([ex * (length / DEMO_DISTANCE), np.cross(ez, ex), ez * arc])
    _, local, _, _ = dmp.rollout(start=np.zeros(3), goal=[DEMO_DISTANCE, 0.0, 0.0], tau=tau, dt=dt)
    return start + local[:n] @ frame.T


def yaw_rotation(quat: NDArray, yaw: float) -> NDArray[np.float64]:
    """``quat`` turned by ``yaw`` rad about the world z axis."""
    return quat_multiply(yaw_quat(yaw), quat)


def follow(
    ctx: ExecutionContext,
    positions: NDArray,
    quats: NDArray | None = None,
    gripper: float | None = None,
) -> None:
    """Send one target per control step along ``positions`` (and ``quats``)."""
    for i, pos in enumerate(positions):
        ctx.act(pos, None if quats is None else quats[i], gripper)


def converge(
    ctx: ExecutionContext,
    goal: NDArray,
    quat: NDArray | None = None,
    tolerance: float = 0.004,
    max_steps: int = 30,
    gripper: float | None = None,
) -> float:
    """Hold the target ``goal`` until the pinch site is within ``tolerance`` m; return the final error."""
    err = float(np.linalg.norm(ctx.ee_pos - goal))
    for _ in range(max_steps):
        if err <= tolerance:
            break
        ctx.act(goal, quat, gripper)
        err = float(np.linalg.norm(ctx.ee_pos - goal))
    return err


def transport_to(
    ctx: ExecutionContext,
    dmp: CartesianDMP,
    goal: NDArray,
    quat: NDArray | None = None,
    speed: float = 0.25,
    min_duration: float = 0.6,
    gripper: float | None = None,
    tolerance: float = 0.005,
    settle_steps: int = 30,
) -> None:
    """Move the pinch site to ``goal`` along the transport DMP, turning to ``quat``; then settle.

    Raises:
        SkillFailure: if the goal is out of the arm's reach (:mod:`skills.reachability`, before moving) or
            the pinch site does not reach it within ``tolerance`` after settling.
    """
    goal = np.asarray(goal, dtype=float)
    start = ctx.target_pos.copy()
    q0 = ctx.target_quat.copy()
    q1 = q0 if quat is None else np.asarray(quat, dtype=float)
    check = reachable(goal, q1)  # Pinocchio IK within the joint limits: a clear failure, not a timeout
    if not check.reachable:
        raise SkillFailure(f"goal {np.round(goal, 3).tolist()} is out of the arm's reach: {check.reason}")
    angle = float(np.linalg.norm(quat_to_rotvec(quat_multiply(q1, quat_conjugate(q0)))))
    dt = ctx.env.control_dt
    tau = max(min_duration, float(np.linalg.norm(goal - start)) / speed, angle / MAX_TURN_RATE)
    path = transport_path(dmp, start, goal, tau, dt)[1:]
    u = minimum_jerk(np.arange(1, len(path) + 1) / len(path))
    quats = np.array([slerp(q0, q1, float(k)) for k in u])
    follow(ctx, path, quats, gripper)
    err = converge(ctx, goal, q1, tolerance, settle_steps, gripper)
    if err > tolerance:
        raise SkillFailure(f"could not reach {np.round(goal, 3).tolist()} (still {err * 1000:.1f} mm away)")


def reachable_lift(goals: list[tuple[NDArray, NDArray | None]], lifts: list[float]) -> float | None:
    """The first of ``lifts`` (m) at which every (position, quaternion) of ``goals`` raised by it is within the
    arm's reach (:mod:`skills.reachability`); ``None`` if none is."""
    for lift in lifts:
        if all(reachable(np.asarray(p, dtype=float) + [0.0, 0.0, lift], q).reachable for p, q in goals):
            return lift
    return None
