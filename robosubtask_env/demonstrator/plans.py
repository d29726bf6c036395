"""Per-task scripts of the demonstrator: the labelled hand segments of one demonstration.

A script acts on the instances it is given (:class:`Act`: the task and its chain arguments, e.g.
``pick_pour(source=green_bottle, target=red_cup, place=blue_coaster)``); a single-task demonstration is the act
whose arguments are the task's own roles (:func:`single_task_act`), a chain demonstration one act per task,
played in a row from and back to one rest pose (:func:`build_chain_trajectory`). On a crowded table (facts with
``obstacles``) carries pass over what stands in the way, pours and wipes keep clear of it and the mop goes
back where it stood (:mod:`~robosubtask_env.demonstrator.clearance`).

Each task's sequence from :data:`~robosubtask_env.subtasks.TASK_SEQUENCES` is played as movements of the
grasp frame (see :mod:`~robosubtask_env.demonstrator.hand`): reach the object through a random via-point and
a pre-grasp point, close the fingers (the weld attaches the object), lift, move, pour by rolling the wrist
about the forearm axis, place and let go, hand over to the partner, wipe in strokes over the dirt, retract to
a rest pose. Durations come from :class:`Variation`; a segment's share of its sub-task's duration is fixed per
kind of movement, and short pauses with the current label are inserted at random (hesitations).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from robosubtask_env.catalog import get_kind
from robosubtask_env.chain import ROLE_OF_ARG
from robosubtask_env.demonstrator.clearance import HAND_DEPTH, HAND_RADIUS, Obstacles
from robosubtask_env.demonstrator.trajectory import Event, HandPose, Segment
from robosubtask_env.demonstrator.variation import Variation
from robosubtask_env.placement import yaw_quat

#: Where the demonstrator's shoulder is (world x, y): across the table from the camera, a little to the left.
SHOULDER_XY = np.array([1.3, 0.15])
#: Longest video (s); a script that would run longer is slowed less (durations scaled down).
MAX_DURATION = 25.0
MIN_DURATION = 3.0
#: Wrist roll (rad) at the start of a pour (it then deepens by 5-15 degrees) and the least gap (m) kept
#: between the bottle and the cup's rim.
POUR_ANGLE = (np.deg2rad(115.0), np.deg2rad(130.0))
POUR_CLEARANCE = 0.015


def approach_yaw(target_xy: np.ndarray) -> float:
    """Yaw of a hand reaching ``target_xy`` from the shoulder (x axis along the reach)."""
    d = np.asarray(target_xy[:2]) - SHOULDER_XY
    return float(np.arctan2(d[1], d[0]))


def roll_quat(yaw: float, roll: float) -> np.ndarray:
    """Hand orientation: yaw about world z, then a roll about the hand's own x axis (a wrist rotation)."""
    out = np.empty(4)
    q_yaw = yaw_quat(yaw)
    q_roll = np.array([np.cos(roll / 2), np.sin(roll / 2), 0.0, 0.0])
    # Hamilton product q_yaw * q_roll written out (q_yaw has only w, z; q_roll only w, x).
    out[:] = [q_yaw[0] * q_roll[0], q_yaw[0] * q_roll[1], q_yaw[3] * q_roll[1], q_yaw[3] * q_roll[0]]
    return out


@dataclass
class SceneFacts:
    """What a script needs to know about the scene at the start (world positions, m).

    Attributes:
        objects, markers: instance -> position; ``kinds``: object instance -> catalogue kind; ``yaws``: object
            instance -> yaw (rad) where it stands.
        patches: dirt patch instance -> (x, y, yaw) of its centre.
        receiver_site: the partner's hand, for a hand-over.
        mop: the scene's mop instance.
        obstacles: the standing instances to keep clear of (the chain scene), ``None`` on a single-task table
            (whose scripts stay exactly as they were); with it, cleaning puts the mop back where it stood.
    """

    objects: dict[str, np.ndarray]
    markers: dict[str, np.ndarray]
    kinds: dict[str, str] = field(default_factory=dict)
    yaws: dict[str, float] = field(default_factory=dict)
    patches: dict[str, tuple[float, float, float]] = field(default_factory=dict)
    receiver_site: np.ndarray | None = None
    mop: str = "mop"
    obstacles: Obstacles | None = None


@dataclass(frozen=True)
class Act:
    """One task of a demonstration: its name and ``args`` (chain argument -> scene instance)."""

    task: str
    args: dict[str, str]


def single_task_act(task: str) -> Act:
    """The act of a single-task demonstration: each chain argument is the single-task spec's role."""
    if task not in ROLE_OF_ARG:
        raise ValueError(f"no demonstration script for task {task!r}; known: {', '.join(ROLE_OF_ARG)}")
    return Act(task, {arg: role for role, arg in ROLE_OF_ARG[task].items()})


class ScriptBuilder:
    """Appends segments from the hand's current pose; inserts random hesitation pauses."""

    def __init__(
        self, start: HandPose, variation: Variation, rng: np.random.Generator, facts: SceneFacts
    ) -> None:
        self.pose = start
        self.var = variation
        self.rng = rng
        self.facts = facts
        self.segments: list[Segment] = []

    def carry(
        self,
        end: np.ndarray,
        vias: list[np.ndarray],
        held: str | None = None,
        exclude: tuple[str, ...] = (),
    ) -> list[np.ndarray]:
        """``vias`` of a move from the current pose to ``end``, raised over what stands in the way on a crowded
        table (carrying ``held``, or the empty hand); unchanged on a single-task table."""
        obstacles = self.facts.obstacles
        if obstacles is None:
            return vias
        if held is None:
            radius, depth = HAND_RADIUS, HAND_DEPTH
        else:
            kind = get_kind(self.facts.kinds[held])
            radius, depth = kind.footprint_radius, kind.grasp_height
        skip = (*exclude, *((held,) if held else ()))
        return obstacles.carry_vias(self.pose.pos, np.asarray(end, dtype=float), vias, radius, depth, skip)

    def go(
        self,
        label: str,
        end: HandPose,
        duration: float,
        vias: list[np.ndarray] | None = None,
        events: tuple[Event, ...] = (),
        radius: float = 0.03,
        pause: bool = True,
    ) -> None:
        via_arr = np.asarray(vias, dtype=float).reshape(-1, 3) if vias else np.zeros((0, 3))
        self.segments.append(Segment(label, self.pose, end, duration, via_arr, events, radius))
        self.pose = end
        if pause and self.rng.random() < self.var.pause_prob:
            self.segments.append(Segment(label, end, end, float(self.rng.uniform(0.15, 0.6)), radius=radius))

    def wander(self, a: np.ndarray, b: np.ndarray, lift: tuple[float, float]) -> np.ndarray:
        """A random via-point between ``a`` and ``b``, raised by ``lift`` (m) and pushed sideways a little."""
        mid = a + self.rng.uniform(0.35, 0.65) * (b - a)
        mid[:2] += self.rng.normal(0.0, 0.03, size=2)
        mid[2] = max(a[2], b[2]) + self.rng.uniform(*lift)
        return mid


def rest_pose(rng: np.random.Generator) -> HandPose:
    """Where the demonstrator's hand rests before and after the task: on its side of the table."""
    pos = np.array([rng.uniform(0.82, 0.9), rng.uniform(-0.05, 0.2), rng.uniform(0.06, 0.12)])
    return HandPose(pos, yaw_quat(approach_yaw(pos[:2] - np.array([0.3, 0.0])) + rng.normal(0, 0.1)), 0.15)


def grasp_pose(base: np.ndarray, kind: str, grip: float = 0.0) -> HandPose:
    """The hand at an object's grasp point (``base``: where it stands), turned along the reach."""
    point = base + np.array([0.0, 0.0, get_kind(kind).grasp_height])
    return HandPose(point, yaw_quat(approach_yaw(point)), grip)


def _reach_and_pick(b: ScriptBuilder, facts: SceneFacts, role: str, kind: str) -> None:
    var, rng = b.var, b.rng
    radius = get_kind(kind).grasp_width / 2
    grasp = grasp_pose(facts.objects[role], kind)
    yaw = approach_yaw(grasp.pos)
    pre = grasp.pos - rng.uniform(0.06, 0.1) * np.array([np.cos(yaw), np.sin(yaw), 0.0])
    pre[2] += rng.uniform(0.01, 0.04)
    duration = var.duration("reach", rng)  # drawn before the via-point, as always
    vias = b.carry(pre, [b.wander(b.pose.pos, pre, (0.04, 0.12))], exclude=(role,))
    b.go("reach", grasp, duration, [*vias, pre], radius=radius)
    pick = var.duration("pick", rng)
    b.go(
        "pick", grasp.moved(grip=1.0), 0.4 * pick, events=(Event("attach", role),), radius=radius, pause=False
    )
    lifted = grasp.pos + np.array([0.0, 0.0, rng.uniform(0.08, 0.14)])
    b.go("pick", grasp.moved(pos=lifted, grip=1.0), 0.6 * pick, radius=radius)


def _place(b: ScriptBuilder, role: str, kind: str, spot: np.ndarray, move_label: str = "move") -> None:
    var, rng = b.var, b.rng
    radius = get_kind(kind).grasp_width / 2
    height = get_kind(kind).grasp_height
    above = spot + np.array([0.0, 0.0, height + rng.uniform(0.04, 0.08)])
    quat = yaw_quat(approach_yaw(above))
    duration = var.duration("move", rng)
    vias = b.carry(above, [b.wander(b.pose.pos, above, (0.02, 0.06))], held=role)
    b.go(move_label, HandPose(above, quat, 1.0), duration, vias, radius=radius)
    place = var.duration("place", rng)
    down = spot + np.array([0.0, 0.0, height + 0.001])
    b.go(
        "place",
        HandPose(down, quat, 1.0),
        0.5 * place,
        events=(Event("release", role),),
        radius=radius,
        pause=False,
    )
    b.go("place", HandPose(down, quat, 0.0), 0.2 * place, radius=radius, pause=False)
    back = down - 0.06 * np.array([np.cos(approach_yaw(down)), np.sin(approach_yaw(down)), 0.0])
    back[2] += 0.02
    b.go("place", HandPose(back, quat, 0.0), 0.3 * place, radius=radius)


def retract_to(b: ScriptBuilder, rest: HandPose) -> None:
    """Back to the rest pose through a random via-point (over what stands in the way on a crowded table)."""
    duration = b.var.duration("retract", b.rng)
    vias = b.carry(rest.pos, [b.wander(b.pose.pos, rest.pos, (0.02, 0.08))])
    b.go("retract", rest, duration, vias, pause=False)


def script_pick_place(b: ScriptBuilder, facts: SceneFacts, rest: HandPose, args: dict[str, str]) -> None:
    obj = args["object"]
    kind = facts.kinds[obj]
    _reach_and_pick(b, facts, obj, kind)
    _place(b, obj, kind, facts.markers[args["target"]])
    retract_to(b, rest)


def _pour_spot(container: np.ndarray, side: float, mid: float, neck: float) -> tuple[np.ndarray, float]:
    """The grasp-point spot (x, y) whose rolled bottle opening sits over the container's centre at the mid-pour
    angle ``mid``, on ``side`` of the hand, and the hand's yaw there."""
    yaw = approach_yaw(container)
    for _ in range(3):
        left = np.array([-np.sin(yaw), np.cos(yaw), 0.0])
        grasp_xy = container[:2] + side * neck * np.sin(mid) * left[:2]
        yaw = approach_yaw(grasp_xy)
    return grasp_xy, yaw


def _bottle_axis(grasp: np.ndarray, yaw: float, roll: float, kind_name: str) -> np.ndarray:
    """Points along a held bottle's axis, base to opening, with its grasp point at ``grasp``."""
    kind = get_kind(kind_name)
    up = np.empty(3)
    quat = roll_quat(yaw, roll)
    # The bottle's axis is the hand frame's z axis rotated by the wrist roll about the hand's x axis.
    w, x, y, z = quat
    up[:] = [2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)]
    s = np.linspace(-kind.grasp_height, kind.height - kind.grasp_height, 6)
    return grasp + s[:, None] * up


def _clear_pour_side(
    b: ScriptBuilder, source: str, target: str, side: float, mid: float, neck: float, poses: tuple
) -> float:
    """On a crowded table, the drawn ``side`` of the pour if the bottle clears every neighbour there (upright
    beside the container, rolled, deepest), else the other side when that one is clear."""
    obstacles = b.facts.obstacles
    if obstacles is None:
        return side
    kind = b.facts.kinds[source]
    radius = get_kind(kind).footprint_radius
    container = b.facts.objects[target]
    for candidate in (side, -side):
        grasp_xy, yaw = _pour_spot(container, candidate, mid, neck)
        points = [
            _bottle_axis(np.array([grasp_xy[0], grasp_xy[1], z]), yaw, candidate * roll, kind)
            for z, roll in poses
        ]
        if obstacles.axis_clear(np.vstack(points), radius, (source, target)):
            return candidate
    return side


def script_pick_pour(b: ScriptBuilder, facts: SceneFacts, rest: HandPose, args: dict[str, str]) -> None:
    var, rng = b.var, b.rng
    source = args["source"]
    kind = get_kind(facts.kinds[source])
    radius = kind.grasp_width / 2
    _reach_and_pick(b, facts, source, facts.kinds[source])
    cup = facts.objects[args["target"]]
    cup_top = cup[2] + get_kind(facts.kinds[args["target"]]).height
    angle = float(rng.uniform(*POUR_ANGLE))
    deepest = angle + np.deg2rad(rng.uniform(5, 15))
    side = 1.0 if rng.random() < 0.5 else -1.0
    neck = kind.height - kind.grasp_height
    rim = kind.grasp_width / 2
    mid = 0.5 * (angle + deepest)
    # Upright beside the cup the bottle's base must clear the rim; rolled, the opening's lowest rim point.
    high = cup_top + POUR_CLEARANCE + kind.grasp_height
    low = cup_top + POUR_CLEARANCE + max(rim * np.sin(a) - neck * np.cos(a) for a in (angle, deepest))
    checked = ((high, 0.0), (low, angle), (low, deepest))
    side = _clear_pour_side(b, source, args["target"], side, mid, neck, checked)
    grasp_xy, yaw = _pour_spot(cup, side, mid, neck)
    start = np.array([grasp_xy[0], grasp_xy[1], high])
    pour_pos = np.array([grasp_xy[0], grasp_xy[1], low])
    upright = yaw_quat(yaw)
    duration = var.duration("move", rng)
    vias = b.carry(start, [b.wander(b.pose.pos, start, (0.03, 0.08))], held=source, exclude=(args["target"],))
    b.go("move", HandPose(start, upright, 1.0), duration, vias, radius=radius)
    pour = var.duration("pour", rng)
    b.go(
        "pour", HandPose(pour_pos, roll_quat(yaw, side * angle), 1.0), 0.3 * pour, radius=radius, pause=False
    )
    b.go(
        "pour",
        HandPose(pour_pos, roll_quat(yaw, side * deepest), 1.0),
        0.4 * pour,
        radius=radius,
        pause=False,
    )
    b.go("pour", HandPose(start, upright, 1.0), 0.3 * pour, radius=radius)
    _place(b, source, facts.kinds[source], facts.markers[args["place"]])
    retract_to(b, rest)


def script_pick_give(b: ScriptBuilder, facts: SceneFacts, rest: HandPose, args: dict[str, str]) -> None:
    var, rng = b.var, b.rng
    obj = args["object"]
    kind = get_kind(facts.kinds[obj])
    radius = kind.grasp_width / 2
    _reach_and_pick(b, facts, obj, facts.kinds[obj])
    give = var.duration("give", rng)
    assert facts.receiver_site is not None
    target = facts.receiver_site + np.array([0.0, 0.0, kind.grasp_height + 0.01])
    quat = yaw_quat(approach_yaw(target))
    vias = b.carry(target, [b.wander(b.pose.pos, target, (0.02, 0.06))], held=obj)
    b.go(
        "give",
        HandPose(target, quat, 1.0),
        0.5 * give,
        vias,
        events=(Event("handover", obj),),
        radius=radius,
        pause=False,
    )
    b.go("give", HandPose(target, quat, 0.0), 0.2 * give, radius=radius, pause=False)
    back = target + np.array([0.06, 0.05, 0.03])
    b.go("give", HandPose(back, quat, 0.0), 0.3 * give, radius=radius)
    retract_to(b, rest)
