"""Per-task scripts of the demonstrator: the labelled hand segments of one demonstration.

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
from robosubtask_env.demonstrator.trajectory import Event, HandPose, Segment, Trajectory
from robosubtask_env.demonstrator.variation import Variation
from robosubtask_env.placement import yaw_quat
from robosubtask_env.subtasks import TASK_SEQUENCES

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
    """What a script needs to know about the scene at the start (world positions, m)."""

    objects: dict[str, np.ndarray]
    markers: dict[str, np.ndarray]
    dirt_centre: tuple[float, float, float] | None = None
    receiver_site: np.ndarray | None = None
    extra: dict[str, float] = field(default_factory=dict)


class ScriptBuilder:
    """Appends segments from the hand's current pose; inserts random hesitation pauses."""

    def __init__(self, start: HandPose, variation: Variation, rng: np.random.Generator) -> None:
        self.pose = start
        self.var = variation
        self.rng = rng
        self.segments: list[Segment] = []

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


def _grasp_pose(base: np.ndarray, kind: str, grip: float = 0.0) -> HandPose:
    point = base + np.array([0.0, 0.0, get_kind(kind).grasp_height])
    return HandPose(point, yaw_quat(approach_yaw(point)), grip)


def _reach_and_pick(b: ScriptBuilder, facts: SceneFacts, role: str, kind: str) -> None:
    var, rng = b.var, b.rng
    radius = get_kind(kind).grasp_width / 2
    grasp = _grasp_pose(facts.objects[role], kind)
    yaw = approach_yaw(grasp.pos)
    pre = grasp.pos - rng.uniform(0.06, 0.1) * np.array([np.cos(yaw), np.sin(yaw), 0.0])
    pre[2] += rng.uniform(0.01, 0.04)
    b.go(
        "reach",
        grasp,
        var.duration("reach", rng),
        [b.wander(b.pose.pos, pre, (0.04, 0.12)), pre],
        radius=radius,
    )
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
    b.go(
        move_label,
        HandPose(above, quat, 1.0),
        var.duration("move", rng),
        [b.wander(b.pose.pos, above, (0.02, 0.06))],
        radius=radius,
    )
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


def _retract(b: ScriptBuilder, rest: HandPose) -> None:
    b.go(
        "retract",
        rest,
        b.var.duration("retract", b.rng),
        [b.wander(b.pose.pos, rest.pos, (0.02, 0.08))],
        pause=False,
    )


def script_pick_place(b: ScriptBuilder, facts: SceneFacts, rest: HandPose) -> None:
    _reach_and_pick(b, facts, "object", "syrup")
    _place(b, "object", "syrup", facts.markers["place"])
    _retract(b, rest)


def script_pick_pour(b: ScriptBuilder, facts: SceneFacts, rest: HandPose) -> None:
    var, rng = b.var, b.rng
    kind = get_kind("bottle")
    radius = kind.grasp_width / 2
    _reach_and_pick(b, facts, "source", "bottle")
    cup = facts.objects["target"]
    cup_top = cup[2] + get_kind("cup").height
    angle = float(rng.uniform(*POUR_ANGLE))
    deepest = angle + np.deg2rad(rng.uniform(5, 15))
    side = 1.0 if rng.random() < 0.5 else -1.0
    neck = kind.height - kind.grasp_height
    rim = kind.grasp_width / 2
    # The grasp-point spot whose rolled bottle opening sits over the cup's centre (mid-pour angle).
    mid = 0.5 * (angle + deepest)
    yaw = approach_yaw(cup)
    for _ in range(3):
        left = np.array([-np.sin(yaw), np.cos(yaw), 0.0])
        grasp_xy = cup[:2] + side * neck * np.sin(mid) * left[:2]
        yaw = approach_yaw(grasp_xy)
    # Upright beside the cup the bottle's base must clear the rim; rolled, the opening's lowest rim point.
    high = cup_top + POUR_CLEARANCE + kind.grasp_height
    low = cup_top + POUR_CLEARANCE + max(rim * np.sin(a) - neck * np.cos(a) for a in (angle, deepest))
    start = np.array([grasp_xy[0], grasp_xy[1], high])
    pour_pos = np.array([grasp_xy[0], grasp_xy[1], low])
    upright = yaw_quat(yaw)
    b.go(
        "move",
        HandPose(start, upright, 1.0),
        var.duration("move", rng),
        [b.wander(b.pose.pos, start, (0.03, 0.08))],
        radius=radius,
    )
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
    _place(b, "source", "bottle", facts.markers["place"])
    _retract(b, rest)


def script_pick_give(b: ScriptBuilder, facts: SceneFacts, rest: HandPose) -> None:
    var, rng = b.var, b.rng
    kind = get_kind("box")
    radius = kind.grasp_width / 2
    _reach_and_pick(b, facts, "object", "box")
    give = var.duration("give", rng)
    assert facts.receiver_site is not None
    target = facts.receiver_site + np.array([0.0, 0.0, kind.grasp_height + 0.01])
    quat = yaw_quat(approach_yaw(target))
    vias = [b.wander(b.pose.pos, target, (0.02, 0.06))]
    b.go(
        "give",
        HandPose(target, quat, 1.0),
        0.5 * give,
        vias,
        events=(Event("handover", "object"),),
        radius=radius,
        pause=False,
    )
    b.go("give", HandPose(target, quat, 0.0), 0.2 * give, radius=radius, pause=False)
    back = target + np.array([0.06, 0.05, 0.03])
    b.go("give", HandPose(back, quat, 0.0), 0.3 * give, radius=radius)
    _retract(b, rest)


def script_cleaning(b: ScriptBuilder, facts: SceneFacts, rest: HandPose) -> None:
    var, rng = b.var, b.rng
    kind = get_kind("mop")
    radius = kind.grasp_width / 2
    mop = facts.objects["mop"]
    grasp = _grasp_pose(mop, "mop")
    yaw = approach_yaw(grasp.pos)
    pre = grasp.pos - rng.uniform(0.06, 0.1) * np.array([np.cos(yaw), np.sin(yaw), 0.0])
    pre[2] += rng.uniform(0.02, 0.05)
    reach = var.duration("reach", rng)
    b.go(
        "reach", grasp, 0.8 * reach, [b.wander(b.pose.pos, pre, (0.04, 0.1)), pre], radius=radius, pause=False
    )
    b.go(
        "reach",
        grasp.moved(grip=1.0),
        0.2 * reach,
        events=(Event("attach", "mop"),),
        radius=radius,
        pause=False,
    )
    assert facts.dirt_centre is not None
    cx, cy, patch_yaw = facts.dirt_centre
    rot = np.array([[np.cos(patch_yaw), -np.sin(patch_yaw)], [np.sin(patch_yaw), np.cos(patch_yaw)]])
    height = kind.grasp_height - 0.004  # press the head lightly onto the table

    def spot(px: float, py: float) -> np.ndarray:
        xy = np.array([cx, cy]) + rot @ np.array([px, py])
        return np.array([xy[0], xy[1], height])

    strokes = int(rng.integers(3, 6))
    rows = (-0.045, 0.045) if rng.random() < 0.5 else (0.045, -0.045)
    reach_x = float(rng.uniform(0.07, 0.085))
    path = []
    x_sign = 1.0 if rng.random() < 0.5 else -1.0
    for k in range(strokes):
        row = rows[k % 2]
        path.append(spot(-x_sign * reach_x, row))
        path.append(spot(x_sign * reach_x, row))
        x_sign = -x_sign
    wipe = var.duration("wipe", rng)
    hold_quat = grasp.quat
    first = path[0]
    lifted = first + np.array([0.0, 0.0, 0.03])
    b.go(
        "wipe",
        HandPose(lifted, hold_quat, 1.0),
        0.2 * wipe,
        [b.wander(b.pose.pos, lifted, (0.02, 0.04))],
        radius=radius,
        pause=False,
    )
    b.go("wipe", HandPose(first, hold_quat, 1.0), 0.1 * wipe, radius=radius, pause=False)
    stroke_time = 0.7 * wipe / (len(path) - 1)
    for k, point in enumerate(path[1:], start=1):
        last = k == len(path) - 1
        events = (Event("release", "mop"),) if last else ()
        end = point.copy()
        if last:
            end[2] = kind.grasp_height + 0.002
        b.go("wipe", HandPose(end, hold_quat, 1.0), stroke_time, events=events, radius=radius, pause=False)
    b.go("retract", HandPose(b.pose.pos, hold_quat, 0.0), 0.5, radius=radius, pause=False)
    _retract(b, rest)


SCRIPTS = {
    "pick_place": script_pick_place,
    "pick_pour": script_pick_pour,
    "pick_give": script_pick_give,
    "cleaning": script_cleaning,
}


def build_trajectory(
    task: str, facts: SceneFacts, variation: Variation, rng: np.random.Generator
) -> tuple[Trajectory, HandPose]:
    """The labelled trajectory of one demonstration of ``task`` and the rest pose it starts from.

    Raises:
        ValueError: for an unknown task.
    """
    if task not in SCRIPTS:
        raise ValueError(f"no demonstration script for task {task!r}; known: {', '.join(SCRIPTS)}")
    rest = rest_pose(rng)
    builder = ScriptBuilder(rest, variation, rng)
    builder.go("reach", rest, float(rng.uniform(0.2, 0.5)), pause=False)  # the hand is still, then starts
    SCRIPTS[task](builder, facts, rest)
    traj = Trajectory(builder.segments)
    labels = [span[0] for span in traj.label_spans()]
    if tuple(labels) != TASK_SEQUENCES[task]:
        raise AssertionError(f"script of {task} produced {labels}, expected {TASK_SEQUENCES[task]}")
    if traj.duration > MAX_DURATION:
        scale = (MAX_DURATION - 0.05) / traj.duration
        for seg in traj.segments:
            seg.duration *= scale
        traj = Trajectory(traj.segments)
    return traj, rest
