"""Move, give and retract: carrying a held object somewhere, handing it over, and going back to the ready pose.

``move`` carries the held object along the arc-shaped transport DMP to the next step's start: above a place
marker (object base a few centimetres over it) or, when the target is a container, to the pour start pose
(see :func:`skills.primitives.pour_pose.pour_start`). ``give`` presents the object at the human hand and opens
once it is there, so the hand takes it; ``retract`` returns the tool to the ready pose and waits until the
arm is still there.
"""

from __future__ import annotations

import numpy as np

from robosubtask_env.catalog import get_kind
from skills.dmp_orientation import quat_conjugate, quat_multiply, quat_to_rotvec
from skills.primitives.base import Binding, ExecutionContext, Skill, SkillFailure
from skills.primitives.grasping import grasp_height, require_held
from skills.primitives.motion import reachable_lift, transport_to
from skills.primitives.pour_pose import pour_start
from skills.primitives.pour_view import look_around
from skills.reachability import reachable

__all__ = [
    "RISE_STEP",
    "SAFE_HEIGHT",
    "Give",
    "Move",
    "Retract",
    "carry_height",
    "hold_still",
    "off_the_edge",
    "rise_and_cross",
    "way_rise",
]

#: How much lower (m) than the hand's grasp point ``give`` may present an object whose usual pose is out of
#: reach (the hand takes an object whose base is within 8 cm of that point).
HAND_DROP = 0.06
#: In a free layout a carry pose above the goal that is out of reach comes down in steps of this much (m).
RISE_STEP = 0.01
#: The carried object's base height (m) on the way, clear of the objects standing around (``move``'s
#: ``safe_height``; in a free layout the travel height above every standing object, :func:`carry_height`).
SAFE_HEIGHT = 0.13
#: In a free layout the pour start is come down to this many times slower than a carry, from above it held until
#: the arm is still (joints below :data:`STILL_SPEED` rad/s, at most :data:`STILL_STEPS` control steps): a start at
#: the far edge of the reach, 18 mm beside the bowl's rim, was come down to while the arm still swung 1.5 cm from
#: the crossing, and the bottle's base landed on the rim (the bowl tipped 70 degrees, chain seed 6).
DESCENT_SLOWDOWN = 0.5
STILL_SPEED = 0.05
STILL_STEPS = 30
#: ... and where the pose above it had to come down for reach, the carry crosses at its height to the farthest of
#: these fractions of the way that is within reach before it descends, not on a slope from the lift: a start at
#: the far edge had the bottle's base sink to the rim of a cup 5 cm beside the way (chain seed 30).
CROSS_FRACTIONS = (0.9, 0.8, 0.7, 0.6, 0.5)
#: ... and a carry that starts where its object cannot be lifted straight up to the safe height (a pour start at
#: the far edge of the reach) first rises on a slant towards the arm's base, by the first of these horizontal
#: distances (m) whose end is within reach: crossed at the pour start's height, the bottle's base swept a cup
#: 6 cm aside on its way to the next coaster (chain seed 30).
EDGE_STEPS = (0.02, 0.04, 0.06, 0.08, 0.1, 0.12)
#: A pour's carry (free layout) whose height reachable over both of its ends leaves the base below the top of a
#: known object standing near the way (its footprint and the carried one's within this gap (m) of the straight
#: line), plus the same gap, is carried at the height reachable over its start alone: the reach-limited end is
#: come down to by the crossing (:func:`rise_and_cross`'s ``reach_down``). At the table's lateral edge carries to
#: the pour start came in with their bases 10-12 cm high and swept a bottle standing 10 cm from the start over
#: (execution layouts 2289473672, 2383560814).
WAY_GAP = 0.02


def _located(ctx: ExecutionContext, role: str):
    """The estimate of a static role made earlier in the episode (see ``Binding.scan``), else a new one."""
    estimates = ctx.memory.estimates
    if role not in estimates:
        estimates[role] = ctx.goals.locate(ctx, role)
    return estimates[role]


def carry_height(
    ctx: ExecutionContext,
    kind,
    goal: np.ndarray,
    quat: np.ndarray | None,
    safe: float,
    reach_down: bool = False,
) -> float:
    """The carried object's base height on the way: ``safe``, or in a free layout the
    travel height above every standing object where the arm reaches that over both ends (else a little
    lower; the check before the transport). With ``reach_down`` (a pour start), a height below an object near
    the way (:data:`WAY_GAP`) is raised to the highest the arm reaches over the start alone."""
    if not ctx.memory.free_layout or ctx.memory.travel_height is None:
        return safe
    travel = max(safe, ctx.memory.travel_height)
    here = np.array([ctx.target_pos[0], ctx.target_pos[1], grasp_height(kind)])
    there = np.array([goal[0], goal[1], grasp_height(kind)])
    lifts = [travel, travel - 0.03, travel - 0.06, safe, safe - 0.03]
    there_quat = ctx.target_quat if quat is None else quat  # a transport without one keeps the current
    lift = reachable_lift([(here, ctx.target_quat), (there, there_quat)], lifts)
    low = float(ctx.target_pos[2] - grasp_height(kind)) if lift is None else lift
    if reach_down and low < _way_top(ctx, kind, goal) + WAY_GAP:
        higher = reachable_lift([(here, ctx.target_quat)], [h for h in lifts if h > low])
        return low if higher is None else higher
    return low


def way_rise(ctx: ExecutionContext, kind, goal: np.ndarray, quat: np.ndarray | None, safe: float) -> float:
    """The base height (m) a free layout's carry to a place (not a pour) first rises to: ``safe``, or where the
    height reachable over both ends (:func:`carry_height`) is below the top of a known object near the way
    (:data:`WAY_GAP`) and the goal alone is reached higher, that height, which :func:`off_the_edge` then rises to
    on its slant towards the arm's base: from a pour start at the far edge of the reach (execution layout
    3495426590, 0.68 m out) the carry to a coaster crossed with the bottle's base at 15 cm and swept the
    18-cm mop standing on the way over."""
    low = carry_height(ctx, kind, goal, quat, safe)
    if (
        not ctx.memory.free_layout
        or ctx.memory.travel_height is None
        or low >= _way_top(ctx, kind, goal) + WAY_GAP
    ):
        return safe
    travel = max(safe, ctx.memory.travel_height)
    there = np.array([goal[0], goal[1], grasp_height(kind)])
    lifts = [h for h in (travel, travel - 0.03, travel - 0.06) if h > low]
    higher = reachable_lift([(there, ctx.target_quat if quat is None else quat)], lifts)
    return safe if higher is None else higher


def _way_top(ctx: ExecutionContext, kind, goal: np.ndarray) -> float:
    """The highest top (m) of the known objects standing near the straight way from the pinch to ``goal``."""
    a, b = ctx.target_pos[:2], np.asarray(goal[:2], dtype=float)
    span = max(float((b - a) @ (b - a)), 1e-9)
    top = 0.0
    for est in ctx.goals.obstacles(ctx):
        other = ctx.env.spec_task.objects.get(est.role)
        if other is None or est.role == ctx.memory.held:
            continue
        other = get_kind(other)
        p = est.position[:2]
        nearest = a + float(np.clip((p - a) @ (b - a) / span, 0.0, 1.0)) * (b - a)
        if np.linalg.norm(p - nearest) < other.footprint_radius + kind.footprint_radius + WAY_GAP:
            top = max(top, other.height)
    return top


def _reachable_rise(goal: np.ndarray, quat: np.ndarray | None, rise: float) -> float:
    """``rise`` (m), or where the pose that far above ``goal`` is out of reach the highest of every
    :data:`RISE_STEP` below it that is not (0: straight to the goal; the check before the transport). A pour
    start near the far edge of the reach had its carry pose above it 1 cm out of reach (chain seed 30)."""
    lifts = [rise - k * RISE_STEP for k in range(int(rise / RISE_STEP) + 1)]
    return reachable_lift([(goal, quat)], lifts) or 0.0


def rise_and_cross(
    ctx: ExecutionContext,
    dmp,
    kind,
    goal: np.ndarray,
    quat,
    safe: float,
    speed: float,
    cross: bool,
    reach_down: bool = False,
) -> None:
    """Lift the held object straight up until its base is at ``safe`` (clear of containers next to it) and,
    with ``cross``, carry it at that height to above ``goal``, so that nothing is swept aside on the way; the
    last leg down to ``goal`` is the caller's. With ``reach_down``, a pose above ``goal`` that is out of reach
    comes down until it is not (:func:`_reachable_rise`)."""
    base_z = ctx.target_pos[2] - grasp_height(kind)
    if base_z < safe:
        up = ctx.target_pos + np.array([0.0, 0.0, safe - base_z])
        transport_to(ctx, dmp, up, None, speed=speed, gripper=1.0, tolerance=0.01)
    if cross:
        above = goal.copy()
        above[2] = max(goal[2], safe + grasp_height(kind))
        if reach_down:
            level = above[2]
            above[2] = goal[2] + _reachable_rise(goal, quat, above[2] - goal[2])
            if above[2] < level - RISE_STEP / 2:
                _cross_level(ctx, dmp, goal, quat, speed)
        transport_to(ctx, dmp, above, quat, speed=speed, gripper=1.0)


def off_the_edge(ctx: ExecutionContext, dmp, kind, safe: float, speed: float) -> None:
    """Where the held object cannot be lifted straight up to ``safe`` (its base height, m), rise to it on a slant
    towards the arm's base (:data:`EDGE_STEPS`; none within reach: stay, the carry's own fallback follows)."""
    here = ctx.target_pos.copy()
    lift = safe - (here[2] - grasp_height(kind))
    if lift <= 0.0 or reachable(here + [0.0, 0.0, lift], ctx.target_quat).reachable:
        return
    inward = -here[:2] / max(float(np.linalg.norm(here[:2])), 1e-6)  # the arm's base is at the origin
    for step in EDGE_STEPS:
        point = here + np.array([*(step * inward), lift])
        if reachable(point, ctx.target_quat).reachable:
            transport_to(ctx, dmp, point, None, speed=speed, gripper=1.0, tolerance=0.01)
            return


def _cross_level(ctx: ExecutionContext, dmp, goal: np.ndarray, quat, speed: float) -> None:
    """Carry at the current height to the farthest of :data:`CROSS_FRACTIONS` of the way to above ``goal`` that
    is within reach (none: stay; the check before the transport)."""
    here = ctx.target_pos.copy()
    for f in CROSS_FRACTIONS:
        point = here + f * (goal - here)
        point[2] = here[2]
        if reachable(point, quat).reachable:
            transport_to(ctx, dmp, point, quat, speed=speed, gripper=1.0, tolerance=0.01)
            return


def hold_still(ctx: ExecutionContext, gripper: float | None = None) -> None:
    """Hold the current target until every joint is slower than :data:`STILL_SPEED` (at most :data:`STILL_STEPS`)."""
    for _ in range(STILL_STEPS):
        if np.max(np.abs(ctx.obs["robot"]["qvel"])) <= STILL_SPEED:
            return
        ctx.act(ctx.target_pos, ctx.target_quat, gripper)


class Move(Skill):
    """Carry the held object to above the target place, or to the pour start pose beside a container.

    A held object whose base is below ``safe_height`` is first lifted straight up to it; the pour start is
    approached from above, at that height, so the bottle never sweeps into the cup.
    """

    name = "move"
    behaviour = "move"
    default_params = {"clearance": 0.03, "safe_height": SAFE_HEIGHT, "speed": 0.22, "timeout_s": 12.0}

    def run(self, ctx: ExecutionContext, binding: Binding) -> None:
        role, target = binding.object, binding.target
        if role is None or target is None:
            raise SkillFailure("move needs an object and a target")
        if ctx.memory.held != role:
            raise SkillFailure(f"move: {role} is not held")
        kind = get_kind(ctx.env.spec_task.objects[role])
        target_kind = ctx.env.spec_task.objects.get(target)
        est = _located(ctx, target)
        require_held(ctx, role)
        pours = target_kind is not None and get_kind(target_kind).container is not None
        if pours:
            look_around(ctx, est)
            goal, quat = pour_start(ctx, role, est)
        else:
            goal = est.position + np.array([0.0, 0.0, grasp_height(kind) + self.params["clearance"]])
            quat = None
        if ctx.memory.free_layout:
            rise = float(self.params["safe_height"])
            if not pours:
                rise = way_rise(ctx, kind, goal, quat, rise)
            off_the_edge(ctx, self.dmps["transport"], kind, rise, self.params["speed"])
        safe = carry_height(
            ctx, kind, goal, quat, float(self.params["safe_height"]), pours and ctx.memory.free_layout
        )
        rise_and_cross(
            ctx,
            self.dmps["transport"],
            kind,
            goal,
            quat,
            safe,
            float(self.params["speed"]),
            cross=pours or ctx.memory.free_layout,
            reach_down=pours and ctx.memory.free_layout,
        )
        speed = float(self.params["speed"])
        if pours and ctx.memory.free_layout:
            hold_still(ctx, gripper=1.0)
            speed *= DESCENT_SLOWDOWN
        transport_to(ctx, self.dmps["transport"], goal, quat, speed=speed, gripper=1.0)
        require_held(ctx, role)


class Give(Skill):
    """Present the held object at the human hand, open so that the hand takes it, back away."""

    name = "give"
    behaviour = "give"
    default_params = {"open_steps": 8, "back_off": 0.1, "speed": 0.2, "timeout_s": 14.0}

    def run(self, ctx: ExecutionContext, binding: Binding) -> None:
        role = binding.object
        if ctx.memory.held != role:
            raise SkillFailure(f"give: {role} is not held")
        hand = _located(ctx, "hand")
        require_held(ctx, role)
        kind = get_kind(ctx.env.spec_task.objects[role])
        goal = hand.position + np.array([0.0, 0.0, grasp_height(kind)])
        # A tall object handed to a high hand may put the pinch out of reach: present it up to HAND_DROP lower
        # (its base stays within the hand's take radius; the check before the transport).
        lower = reachable_lift([(goal, ctx.target_quat)], [0.0, -0.02, -0.04, -HAND_DROP])
        goal[2] += lower or 0.0
        if ctx.memory.free_layout:  # up first and over the standing objects, as a move carries it
            safe = carry_height(ctx, kind, goal, None, SAFE_HEIGHT)
            rise_and_cross(ctx, self.dmps["transport"], kind, goal, None, safe, self.params["speed"], True)
        transport_to(ctx, self.dmps["transport"], goal, None, speed=self.params["speed"], gripper=1.0)
        ctx.wait(int(self.params["open_steps"]), gripper=0.0)
        ctx.memory.held = None
        ctx.memory.moved(role, None)  # the human holds it: it no longer stands where it was located
        # Back away from the hand (it lies on the -y side) towards the robot and up; where that is out of reach
        # (a tall object handed over high), level (the check before the transport).
        away = ctx.target_pos + self.params["back_off"] * np.array([0.0, 0.8, 0.6])
        if not reachable(away, ctx.target_quat).reachable:
            away = ctx.target_pos + self.params["back_off"] * np.array([0.0, 1.0, 0.0])
        transport_to(
            ctx, self.dmps["transport"], away, None, speed=self.params["speed"], gripper=0.0, tolerance=0.03
        )


class Retract(Skill):
    """Return the tool to its ready pose and wait until the arm is still there.

    Post-condition (proprioceptive): the pinch site within ``pos_tolerance`` m and ``rot_tolerance`` rad of
    the ready pose and every joint slower than ``rest_speed`` rad/s; the IK's posture task meanwhile draws
    the redundant elbow back towards the ready configuration.
    """

    name = "retract"
    behaviour = "retract"
    default_params = {
        "speed": 0.3,
        "pos_tolerance": 0.01,
        "rot_tolerance": 0.1,
        "rest_speed": 0.1,
        "timeout_s": 10.0,
    }

    def run(self, ctx: ExecutionContext, binding: Binding) -> None:
        transport_to(ctx, self.dmps["transport"], ctx.ready_pos, ctx.ready_quat, speed=self.params["speed"])
        pos_err = rot_err = np.inf
        for _ in range(80):
            pos_err = float(np.linalg.norm(ctx.ee_pos - ctx.ready_pos))
            rot_err = float(
                np.linalg.norm(quat_to_rotvec(quat_multiply(ctx.ee_quat, quat_conjugate(ctx.ready_quat))))
            )
            still = np.max(np.abs(ctx.obs["robot"]["qvel"])) <= self.params["rest_speed"]
            if pos_err <= self.params["pos_tolerance"] and rot_err <= self.params["rot_tolerance"] and still:
                return
            ctx.act(ctx.ready_pos, ctx.ready_quat)
        raise SkillFailure(
            f"the tool did not come to rest at the ready pose ({pos_err * 1000:.1f} mm, {rot_err:.3f} rad off)"
        )
