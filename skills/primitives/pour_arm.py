"""A free layout's pour: the arm's links along the tilt, clear of the table and of the objects the camera knows of.

The pour's yaw (:func:`skills.primitives.pour_pose.choose_pour_yaw`) keeps the held bottle and the gripper clear
of the known objects, but not the arm behind them: tilting a bottle by 95 degrees where the container stands
near the arm's base folds the elbow down. On the from-video benchmark's execution layout 1530823330 (a bowl at
the table's edge 0.56 m to the left of the base, the syrup 22 cm in front of it) the forearm came down to the
table through the syrup and knocked it off; the real arm's elbow differs by 20 cm from that of an IK solved
afresh for the same pinch poses (the 7-DoF arm's redundant elbow depends on the way there), so no check at the
yaw's choice, before the carry, foresees it.

So at the pour start, before the tilt, the pour's own path is played on a copy of the env's joint reference (its
IK, its speed and acceleration limits, from its current state: the real arm follows it within its tracking lag)
and the links from the upper arm to the bracelet, as segments of radius :data:`LINK_RADIUS` between their
origins, are checked against every known object (its footprint up to its height). When they would touch one
(closer than zero to its footprint) while the played reference follows the pour within :data:`MAX_LAG`, other
ways are played the same way: the same start come back to from each of :data:`RELOCATE_LIFTS` above it, then
the next candidate yaws of the search (:func:`~skills.primitives.pour_pose.pour_yaws`, those clear for the
bottle and the gripper, at most :data:`MAX_ALTERNATIVES`), each with the way to its start (up, across, down);
the first whose links keep :data:`ARM_GAP` from the known objects and stay off the table, and whose reference
follows the pour within :data:`MAX_LAG`, is gone to, the pour skill's deadline moved on by the way's length.
Without one the pour stays as it was, and any other pour is not changed at all.

What is left alone and why (episodes that succeed on main 19899eb and failed with a first version): chain seed
2020's pour, whose links pass 3 mm inside :data:`ARM_GAP` of a known object, was moved to the bowl's other side,
where the wrist hit the syrup; on execution layout 1787553869 the played reference lagged the pour by 17 cm and
put the forearm 2 cm into the table (the real arm, which re-syncs its reference when it lags, poured well), and
the way chosen instead put the forearm on the teal bottle; with the way counted against the pour's own time,
the pours moved on chain seeds 48 and 2037 ran out of it at the end of the tilt and their retries knocked the
bowl.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator

import numpy as np
from numpy.typing import NDArray

from robosubtask_env.catalog import get_kind
from robosubtask_env.interpolation import minimum_jerk, slerp
from robosubtask_env.joint_reference import JointReference, base_from_world
from skills.primitives.base import ExecutionContext
from skills.primitives.memory import PourStart
from skills.primitives.motion import follow
from skills.primitives.pour_pose import pour_poses, pour_yaws

__all__ = ["ARM_GAP", "LINK_RADIUS", "arm_margin", "clear_arm_pour", "played_links", "relocation"]

#: The arm's bodies whose origins bound the checked segments (the upper arm to the bracelet; the gripper and the
#: held bottle are the yaw's own checks).
LINK_BODIES = (
    "half_arm_1_link",
    "half_arm_2_link",
    "forearm_link",
    "spherical_wrist_1_link",
    "spherical_wrist_2_link",
    "bracelet_link",
)
#: A link's radius (m) about the segment between two origins (the Gen3's links are 4-5 cm in radius).
LINK_RADIUS = 0.045
#: ... and the gap (m) it keeps from a known object's footprint (up to the object's height).
ARM_GAP = 0.01
#: Points per segment; the links are looked at every this many control periods of the played path.
SEGMENT_POINTS = 5
SAMPLE_EVERY = 3
#: Candidate yaws played after the first one, at most.
MAX_ALTERNATIVES = 4
#: The ways to a start tried: up by each of these (m), across and down at this speed (m/s), then held still for
#: this many control periods.
RELOCATE_LIFTS = (0.1, 0.2)
RELOCATE_SPEED = 0.1
SETTLE_STEPS = 10
#: A way is taken only if the played reference stays within this distance (m) of the pour's path (an IK
#: pushed to its joint limits lags it by decimetres: the bottle then sweeps the container).
MAX_LAG = 0.03
#: The pour's last hold at its start (control periods, at most: :class:`~skills.primitives.tools.Pour`).
CONVERGE_STEPS = 20

#: A pour's pinch path for a yaw: (yaw, start quaternion) -> (positions (n, 3), quaternions (n, 4)).
PathOf = Callable[[float, NDArray], tuple[NDArray, NDArray]]


def _links(ik, base_pos: NDArray, base_rot: NDArray) -> NDArray:
    """Points (n, 3, world) along the segments between :data:`LINK_BODIES`' origins at the IK's reference."""
    data = ik.configuration.data
    origins = [base_rot @ data.xpos[ik.model.body(name).id] + base_pos for name in LINK_BODIES]
    f = np.linspace(0.0, 1.0, SEGMENT_POINTS)[:, None]
    return np.vstack([a + f * (b - a) for a, b in zip(origins, origins[1:])])


def played_links(
    ctx: ExecutionContext, positions: NDArray, quats: NDArray, skip: int = 0
) -> tuple[NDArray, float]:
    """The arm's link points (n, 3, world), every :data:`SAMPLE_EVERY` control periods, with one pinch target of
    ``positions``/``quats`` (world) sent per period from the env's joint reference as it is now; and the largest
    distance (m) between the reference's pinch and its target after the first ``skip`` targets."""
    env = ctx.env
    base_pos, base_rot = env._base_pose()
    ref = JointReference(float(env.control_dt))
    ref.reset(env.reference.q)
    ref.qd = env.reference.qd.copy()
    points, lag = [], 0.0
    for k, (pos, quat) in enumerate(zip(positions, quats)):
        goal = base_from_world(pos, quat, base_pos, base_rot)
        ref.step(ref.solve(*goal))
        if k >= skip:
            lag = max(lag, float(np.linalg.norm(ref.pinch_pose()[0] - goal[0])))
        if k % SAMPLE_EVERY == 0 or k == len(positions) - 1:
            points.append(_links(ref.ik, base_pos, base_rot))
    return np.vstack(points), lag


def arm_margin(ctx: ExecutionContext, points: NDArray, exclude: tuple[str, ...], table: bool = True) -> float:
    """How far (m) link points keep beyond :data:`ARM_GAP` from the known objects but ``exclude`` (their
    footprints up to their heights) and off the table (a link resting on it, 1 mm above, passes: chain seed 28's
    pour, a success, comes down that far; ``table=False``: the objects only); negative: too close."""
    margins = [float(points[:, 2].min()) - LINK_RADIUS if table else np.inf]
    for est in ctx.goals.obstacles(ctx):
        kind = ctx.env.spec_task.objects.get(est.role)
        if est.role in exclude or kind is None:
            continue
        kind = get_kind(kind)
        low = points[points[:, 2] - LINK_RADIUS < kind.height]  # objects stand on the table
        if len(low):
            d = float(np.linalg.norm(low[:, :2] - est.position[:2], axis=1).min())
            margins.append(d - LINK_RADIUS - kind.footprint_radius - ARM_GAP)
    return min(margins)


def relocation(
    here: NDArray, here_quat: NDArray, start: NDArray, quat: NDArray, lift: float, dt: float
) -> tuple:
    """Pinch positions and quaternions, one per control period of ``dt`` (s), from ``here`` up by ``lift`` (m),
    across to above ``start`` (turning to ``quat``) and down to it (minimum jerk each, at
    :data:`RELOCATE_SPEED`), then held for :data:`SETTLE_STEPS`."""
    up = here + [0.0, 0.0, lift]
    above = np.array([start[0], start[1], max(up[2], start[2])])
    positions, quats = [], []
    for a, b, q_a, q_b in (
        (here, up, here_quat, here_quat),
        (up, above, here_quat, quat),
        (above, start, quat, quat),
    ):
        n = int(np.ceil(np.linalg.norm(b - a) / RELOCATE_SPEED / dt))
        for k in range(1, n + 1):
            f = float(minimum_jerk(k / n))
            positions.append(a + f * (b - a))
            quats.append(slerp(q_a, q_b, f))
    positions += [start] * SETTLE_STEPS
    quats += [quat] * SETTLE_STEPS
    return np.array(positions), np.array(quats)


def _ways(ctx: ExecutionContext, role: str, pour) -> Iterator[tuple[float, float]]:
    """(yaw, lift) of the ways to try: the pour's own start come back to from :data:`RELOCATE_LIFTS` above it,
    then each of the next clear candidate yaws (at most :data:`MAX_ALTERNATIVES`) from those lifts."""
    for lift in RELOCATE_LIFTS:
        yield pour.yaw, lift
    tried = 0
    for yaw, clear in pour_yaws(ctx, role, pour.cup):
        if abs(yaw - pour.yaw) < 1e-9 or not clear:
            continue
        if tried == MAX_ALTERNATIVES:
            return
        tried += 1
        for lift in RELOCATE_LIFTS:
            yield yaw, lift


def clear_arm_pour(ctx: ExecutionContext, role: str, path_of: PathOf) -> tuple[NDArray, NDArray]:
    """The pour path to follow from the pour start: the one of ``ctx.memory.pour``'s yaw when the arm's links
    stay clear along it, else (see the module docstring) the first way and pour that keep them clear with the
    reference within :data:`MAX_LAG` of the pour's path, the arm brought to its start and ``ctx.memory.pour``
    updated; else the first."""
    pour = ctx.memory.pour
    here, here_quat = ctx.target_pos.copy(), ctx.target_quat.copy()
    first = path_of(pour.yaw, here_quat)
    exclude = (role, pour.cup.role)
    points, lag = played_links(ctx, *first)
    if lag > MAX_LAG or arm_margin(ctx, points, exclude, table=False) >= -ARM_GAP:
        return first
    dt = float(ctx.env.control_dt)
    for yaw, lift in _ways(ctx, role, pour):
        (start, quat), _ = pour_poses(ctx, role, pour.cup, yaw)
        way = relocation(here, here_quat, start, quat, lift, dt)
        path = path_of(yaw, quat)
        points, lag = played_links(
            ctx, np.vstack([way[0], path[0]]), np.vstack([way[1], path[1]]), len(way[0])
        )
        if ctx.steps + len(way[0]) + len(path[0]) + CONVERGE_STEPS > ctx.max_steps:
            break  # no time left in the episode for the way and the pour
        if lag <= MAX_LAG and arm_margin(ctx, points, exclude) >= 0.0:
            # the way there is a move of its own: the pour keeps the time its skill gives it
            if ctx.skill_deadline is not None:
                ctx.skill_deadline += len(way[0])
            follow(ctx, way[0], way[1], gripper=1.0)
            ctx.memory.pour = PourStart(cup=pour.cup, mouth_offset=pour.mouth_offset, yaw=yaw)
            return path
    return first
