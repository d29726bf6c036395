"""Where and which way the bottle pours: the pour start beside the container and the tilt that follows it.

The pour is laid out in a frame turned by ``yaw`` about the vertical: the bottle starts on the container's
``d = Rz(yaw) (0, 1)`` side (today's +y side is ``yaw = 0``, the -y side ``yaw = pi``), tilts about
``Rz(yaw) x`` towards the container, and the gripper is turned by ``yaw`` (modulo a half turn: the grasp is
symmetric) so that its closing axis stays perpendicular to the tilt axis.

The single tasks keep their two sides and their rule (the side clearer of the other located objects, the +y
side unless the -y side is clearly better), falling back to the search below only when that start is out of
reach. In a free layout (the chain scene: containers anywhere on the table) the yaw is searched over
:data:`YAW_CANDIDATES`: a candidate needs its start and its full-tilt pose within reach of the arm
(:mod:`skills.reachability`, before any transport); among those the one whose bottle start is clearest of
every known object (and whose gripper sweep over the container, and the bottle's base swinging out on its own
side as it tilts, are) wins, less a penalty for pouring along the
radial line from the arm's base (the single tasks pour across it), a heavy one for tilting towards the base.
"""

from __future__ import annotations

from collections.abc import Iterator

import mujoco
import numpy as np
from numpy.typing import NDArray

from robosubtask_env.catalog import get_kind
from skills.dmp_orientation import quat_from_rotvec, quat_multiply
from skills.primitives.base import ExecutionContext, SkillFailure
from skills.primitives.grasping import grasp_height
from skills.primitives.memory import ObjectEstimate, PourStart
from skills.primitives.motion import yaw_rotation
from skills.reachability import reachable

__all__ = [
    "POUR_END_OFFSET",
    "POUR_START_OFFSET",
    "YAW_CANDIDATES",
    "choose_pour_yaw",
    "end_offset",
    "mouth_point",
    "pour_direction",
    "pour_poses",
    "pour_start",
    "pour_yaws",
    "start_offset",
    "tilt_turn",
]

#: Mouth start point relative to the cup (m): horizontal offset towards the pour side and height above the rim.
POUR_START_OFFSET = (0.095, 0.09)
#: The bottle's start keeps this gap (m) from a container's rim: a wider container (the chain scene's bowl) moves
#: the start out; the single task's cup is the 95 mm above.
START_GAP = 0.018
#: ... and its base at least this high (m) above the table: a lower container (the bowl) raises the start;
#: with the single task's cup the base is just this high.
START_BASE_CLEARANCE = 0.025
#: Mouth end point at full tilt: horizontal offset towards the pour side and height above the rim.
POUR_END_OFFSET = (0.03, 0.05)
#: In a free layout the mouth ends this far (m) inside the container's near inner wall (the cup: 15 mm from its
#: centre, not the single task's 30): its pour is higher (the rim margin of :mod:`skills.primitives.tools`), and
#: from a mouth 12 mm inside the wall 20-30 % of the particles ended on the table on the near side (4 of 50
#: chains over the 15 % spill limit); the bowl's mouth ends 43 mm from its centre.
END_INSET = 0.027
#: Pour yaws a free layout tries (rad), every 15 degrees.
YAW_CANDIDATES = tuple(np.deg2rad(np.arange(0.0, 360.0, 15.0)))
#: The single tasks' -y side wins only when the +y side's gap is below this (m) and smaller.
SIDE_GAP = 0.02
#: Gaps to other objects (m) count up to this much in a free layout's score: beyond it a start is clear.
ENOUGH_GAP = 0.05
#: Score lost per unit of the pour side's radial component: the single tasks pour sideways (along y, across the
#: radial line from the arm's base); a bottle started outside the container tilts towards the base, which swings
#: the gripper back into the arm (knocked cups in trials), so that costs far more than one started inside it.
OUTWARD_PENALTY = 0.1
INWARD_PENALTY = 0.02
#: A free layout's candidate whose gap is below this (m) is taken only when no candidate has this much.
MIN_GAP = 0.01
#: Besides the bottle's start, the points of the pour's sweep that must be clear in a free layout: (distance
#: from the container along the pour side (m), radius (m)): the gripper swings over the container and beyond.
SWEEP = ((-0.08, 0.05), (-0.16, 0.05))
#: The full tilt (rad) whose pose the reach check tests (the tilt DMP's demonstration).
FULL_TILT = 1.65
#: In a free layout a candidate is clear only if the held bottle's base, which swings out on the bottle's side as
#: it tilts (at full tilt a bottle's length beyond the mouth's end point: 17-20 cm from the container's centre),
#: keeps this gap (m) from every other known object's footprint at these fractions of its way out: the start's gap
#: and :data:`SWEEP` look at the start and the far side only, and a red cup standing on that line 21 cm from the
#: bowl was knocked over by the bottle's base (chain seed 28).
BASE_SWING_GAP = 0.005
BASE_SWING_STEPS = (0.5, 1.0)


def _cos_sin(yaw: float) -> tuple[float, float]:
    """cos and sin of ``yaw``, exact at multiples of a quarter turn (the single tasks' sides are 0 and pi: their
    poses stay the numbers they were, to the last bit)."""
    c, s = float(np.cos(yaw)), float(np.sin(yaw))
    return (0.0 if abs(c) < 1e-12 else c), (0.0 if abs(s) < 1e-12 else s)


def pour_direction(yaw: float) -> NDArray[np.float64]:
    """The horizontal unit vector from the container to the bottle's start for ``yaw``."""
    c, s = _cos_sin(yaw)
    return np.array([-s, c, 0.0])


def mouth_point(cup: ObjectEstimate, cup_height: float, offset: tuple[float, float], yaw: float) -> NDArray:
    """The mouth's point ``offset`` (along the pour side, above the rim) from the container."""
    return cup.position + offset[0] * pour_direction(yaw) + np.array([0.0, 0.0, cup_height + offset[1]])


def start_offset(ctx: ExecutionContext, role: str, cup_role: str) -> tuple[float, float]:
    """The mouth's start offset from the container: :data:`POUR_START_OFFSET`, moved out so that the bottle
    keeps :data:`START_GAP` from a wider container's rim, and up so that its base keeps
    :data:`START_BASE_CLEARANCE` above the table beside a lower one (the cup keeps the offset as it is)."""
    bottle = get_kind(ctx.env.spec_task.objects[role])
    cup = get_kind(ctx.env.spec_task.objects[cup_role])
    wide = cup.footprint_radius + bottle.footprint_radius + START_GAP
    high = bottle.height + START_BASE_CLEARANCE - cup.height
    along, up = POUR_START_OFFSET
    return (wide if wide > along + 1e-9 else along, high if high > up + 1e-9 else up)


def end_offset(ctx: ExecutionContext, cup_role: str) -> tuple[float, float]:
    """The mouth's end offset from the container: :data:`POUR_END_OFFSET`, in a free layout with the
    horizontal part :data:`END_INSET` inside the container's inner wall."""
    if not ctx.memory.free_layout:
        return POUR_END_OFFSET
    shape = get_kind(ctx.env.spec_task.objects[cup_role]).container
    if shape is None:
        raise SkillFailure(f"{cup_role} is not a container: nothing can be poured into it")
    return (shape.radius - END_INSET, POUR_END_OFFSET[1])


def tilt_turn(rel: NDArray, yaw: float) -> NDArray[np.float64]:
    """The tilt ``rel`` (a rotation vector of the demonstration, about world x) laid out for ``yaw``."""
    c, s = _cos_sin(yaw)
    return quat_from_rotvec(np.array([c * rel[0] - s * rel[1], s * rel[0] + c * rel[1], rel[2]]))


def _gripper_quat(ctx: ExecutionContext, yaw: float) -> NDArray[np.float64]:
    base = ctx.ready_quat if ctx.memory.grasp_quat is None else ctx.memory.grasp_quat
    turn = (yaw + np.pi / 2) % np.pi - np.pi / 2  # the grasp is symmetric under a half turn
    return base.copy() if abs(turn) < 1e-9 else yaw_rotation(base, turn)


def pour_poses(ctx: ExecutionContext, role: str, cup: ObjectEstimate, yaw: float) -> tuple[tuple, tuple]:
    """(start, full tilt): pinch position and quaternion of each."""
    bottle = get_kind(ctx.env.spec_task.objects[role])
    cup_height = get_kind(ctx.env.spec_task.objects[cup.role]).height
    mouth_offset = bottle.height - grasp_height(bottle)
    q0 = _gripper_quat(ctx, yaw)
    offset = start_offset(ctx, role, cup.role)
    start = mouth_point(cup, cup_height, offset, yaw) - np.array([0.0, 0.0, mouth_offset])
    turn = tilt_turn(np.array([FULL_TILT, 0.0, 0.0]), yaw)
    up = np.empty(3)
    mujoco.mju_rotVecQuat(up, np.array([0.0, 0.0, 1.0]), turn)
    end = mouth_point(cup, cup_height, POUR_END_OFFSET, yaw) - mouth_offset * up
    return (start, q0), (end, quat_multiply(turn, q0))


def _reachable(ctx: ExecutionContext, role: str, cup: ObjectEstimate, yaw: float, tilt: bool = True) -> bool:
    """The start pose (and with ``tilt`` the full-tilt pose) within reach."""
    poses = pour_poses(ctx, role, cup, yaw)
    return all(reachable(p, q).reachable for p, q in (poses if tilt else poses[:1]))


def _gap(ctx: ExecutionContext, role: str, cup: ObjectEstimate, yaw: float) -> float:
    """The bottle's smallest gap (m) at its start to the other objects the resolver knows of."""
    bottle = get_kind(ctx.env.spec_task.objects[role])
    start = cup.position[:2] + start_offset(ctx, role, cup.role)[0] * pour_direction(yaw)[:2]
    gaps = [np.inf]
    known = ctx.goals.obstacles(ctx) if ctx.memory.free_layout else list(ctx.memory.estimates.values())
    for est in known:
        kind = ctx.env.spec_task.objects.get(est.role)
        if est.role in (role, cup.role) or kind is None:
            continue
        radius = get_kind(kind).footprint_radius
        gaps.append(float(np.linalg.norm(start - est.position[:2])) - radius - bottle.footprint_radius)
    return min(gaps)


def _sweep_gap(ctx: ExecutionContext, role: str, cup: ObjectEstimate, yaw: float) -> float:
    """A free layout's gap (m): the bottle's start and the gripper's sweep (:data:`SWEEP`) to the other
    known objects."""
    d = pour_direction(yaw)[:2]
    gaps = [_gap(ctx, role, cup, yaw)]
    for est in ctx.goals.obstacles(ctx):
        kind = ctx.env.spec_task.objects.get(est.role)
        if est.role in (role, cup.role) or kind is None:
            continue
        for along, radius in SWEEP:
            point = cup.position[:2] + along * d
            gap = float(np.linalg.norm(point - est.position[:2])) - radius - get_kind(kind).footprint_radius
            gaps.append(gap)
    return min(gaps)


def _base_swing_clear(ctx: ExecutionContext, role: str, cup: ObjectEstimate, yaw: float) -> bool:
    """A free layout's candidate whose bottle base, on its way out as the bottle tilts (:data:`BASE_SWING_STEPS`
    from the start to a bottle's length beyond the mouth's end point), keeps :data:`BASE_SWING_GAP` from every
    other known object."""
    bottle = get_kind(ctx.env.spec_task.objects[role])
    d = pour_direction(yaw)[:2]
    start = start_offset(ctx, role, cup.role)[0]
    out = end_offset(ctx, cup.role)[0] + bottle.height * float(np.sin(FULL_TILT))
    for est in ctx.goals.obstacles(ctx):
        kind = ctx.env.spec_task.objects.get(est.role)
        if est.role in (role, cup.role) or kind is None:
            continue
        reach = get_kind(kind).footprint_radius + bottle.footprint_radius + BASE_SWING_GAP
        for f in BASE_SWING_STEPS:
            point = cup.position[:2] + (start + f * (out - start)) * d
            if float(np.linalg.norm(point - est.position[:2])) < reach:
                return False
    return True


def choose_pour_yaw(ctx: ExecutionContext, role: str, cup: ObjectEstimate) -> float:
    """The pour's yaw (see the module docstring).

    Raises:
        SkillFailure: no candidate yaw has its start and full-tilt poses within reach.
    """
    if not ctx.memory.free_layout:
        plus, minus = _gap(ctx, role, cup, 0.0), _gap(ctx, role, cup, np.pi)
        yaw = 0.0 if plus >= min(minus, SIDE_GAP) else float(np.pi)
        if _reachable(ctx, role, cup, yaw, tilt=False):  # what the transport checks: the single tasks' rule
            return yaw
    for yaw, _ in pour_yaws(ctx, role, cup):
        return yaw
    raise SkillFailure(f"no pour pose beside {cup.role} is within the arm's reach")


def pour_yaws(ctx: ExecutionContext, role: str, cup: ObjectEstimate) -> Iterator[tuple[float, bool]]:
    """The candidate yaws within reach, best first, each with whether it is clear (its gap at least
    :data:`MIN_GAP` and, in a free layout, its base's swing clear): the order of the search of
    :func:`choose_pour_yaw` (ties: the lower yaw first); reach is checked as the candidates are taken."""
    outward = cup.position[:2] / max(float(np.linalg.norm(cup.position[:2])), 1e-6)  # the arm's base: origin
    keys = []
    for yaw in YAW_CANDIDATES:
        gap = _sweep_gap(ctx, role, cup, yaw)
        radial = float(pour_direction(yaw)[:2] @ outward)
        score = min(gap, ENOUGH_GAP) - OUTWARD_PENALTY * max(radial, 0.0) - INWARD_PENALTY * max(-radial, 0.0)
        clear = gap >= MIN_GAP and (not ctx.memory.free_layout or _base_swing_clear(ctx, role, cup, yaw))
        keys.append((clear, score, float(yaw)))
    for clear, _, yaw in sorted(keys, key=lambda k: (not k[0], -k[1])):  # stable: equal keys keep yaw order
        if _reachable(ctx, role, cup, yaw):
            yield yaw, clear


def pour_start(ctx: ExecutionContext, role: str, cup: ObjectEstimate) -> tuple[NDArray, NDArray]:
    """Pinch pose (world position, quaternion) with the held bottle upright and its mouth beside the cup;
    records the pour's layout in ``ctx.memory.pour``."""
    bottle = get_kind(ctx.env.spec_task.objects[role])
    yaw = choose_pour_yaw(ctx, role, cup)
    ctx.memory.pour = PourStart(cup=cup, mouth_offset=bottle.height - grasp_height(bottle), yaw=yaw)
    (start, quat), _ = pour_poses(ctx, role, cup, yaw)
    return start, quat
