"""The cleaning script of the demonstrator: take the mop, wipe the named patch in strokes, let go.

On the single-task table the hand drops the mop at the end of its last stroke (the robot's cleaning episode
starts with the mop in the gripper, so it has no home). On a crowded table (facts with ``obstacles``: the chain
scene, where the mop stands among the other instances) the hand turns the mop's head along the patch, keeps its
strokes clear of the neighbours, and puts the mop back where it stood before retracting; the way back is
labelled ``retract`` (the paper's cleaning sequence is reach, wipe, retract).
"""

from __future__ import annotations

import numpy as np

from robosubtask_env.catalog import MOP_SHAPE, get_kind
from robosubtask_env.demonstrator.plans import (
    HandPose,
    SceneFacts,
    ScriptBuilder,
    approach_yaw,
    grasp_pose,
    retract_to,
)
from robosubtask_env.demonstrator.trajectory import Event
from robosubtask_env.placement import yaw_quat

#: A stroke's half-length (m) never drops below this: the head (6 cm half-length) still covers the patch's end
#: spots (7 cm + 8 mm jitter from its centre) with the dirt tracker's 4 mm margin.
LEAST_STROKE = 0.03


def _head_turn(mop_yaw: float, patch_yaw: float) -> float:
    """The hand's turn (rad) that brings the mop's head along the patch (the head is symmetric: within 90 deg)."""
    return float((patch_yaw - mop_yaw + np.pi / 2) % np.pi - np.pi / 2)


def script_cleaning(b: ScriptBuilder, facts: SceneFacts, rest: HandPose, args: dict[str, str]) -> None:
    var, rng = b.var, b.rng
    name = facts.mop
    crowded = facts.obstacles is not None
    kind = get_kind(facts.kinds[name])
    radius = kind.grasp_width / 2
    mop = facts.objects[name]
    grasp = grasp_pose(mop, facts.kinds[name])
    yaw = approach_yaw(grasp.pos)
    pre = grasp.pos - rng.uniform(0.06, 0.1) * np.array([np.cos(yaw), np.sin(yaw), 0.0])
    pre[2] += rng.uniform(0.02, 0.05)
    reach = var.duration("reach", rng)
    vias = b.carry(pre, [b.wander(b.pose.pos, pre, (0.04, 0.1))], exclude=(name,))
    b.go("reach", grasp, 0.8 * reach, [*vias, pre], radius=radius, pause=False)
    b.go(
        "reach",
        grasp.moved(grip=1.0),
        0.2 * reach,
        events=(Event("attach", name),),
        radius=radius,
        pause=False,
    )
    cx, cy, patch_yaw = facts.patches[args["patch"]]
    rot = np.array([[np.cos(patch_yaw), -np.sin(patch_yaw)], [np.sin(patch_yaw), np.cos(patch_yaw)]])
    height = kind.grasp_height - 0.004  # press the head lightly onto the table

    def spot(px: float, py: float) -> np.ndarray:
        xy = np.array([cx, cy]) + rot @ np.array([px, py])
        return np.array([xy[0], xy[1], height])

    strokes = int(rng.integers(3, 6))
    rows = (-0.045, 0.045) if rng.random() < 0.5 else (0.045, -0.045)
    reach_x = float(rng.uniform(0.07, 0.085))
    if crowded:
        assert facts.obstacles is not None
        head = MOP_SHAPE.head_half[:2]
        reach_x = facts.obstacles.stroke_reach(
            np.array([cx, cy]), rot[:, 0], rows, head, reach_x, LEAST_STROKE, (name,)
        )
    path = []
    x_sign = 1.0 if rng.random() < 0.5 else -1.0
    for k in range(strokes):
        row = rows[k % 2]
        path.append(spot(-x_sign * reach_x, row))
        path.append(spot(x_sign * reach_x, row))
        x_sign = -x_sign
    wipe = var.duration("wipe", rng)
    hold_quat = grasp.quat
    if crowded:
        hold_quat = yaw_quat(yaw + _head_turn(facts.yaws[name], patch_yaw))
    first = path[0]
    lifted = first + np.array([0.0, 0.0, 0.03])
    vias = b.carry(lifted, [b.wander(b.pose.pos, lifted, (0.02, 0.04))], held=name)
    b.go("wipe", HandPose(lifted, hold_quat, 1.0), 0.2 * wipe, vias, radius=radius, pause=False)
    b.go("wipe", HandPose(first, hold_quat, 1.0), 0.1 * wipe, radius=radius, pause=False)
    stroke_time = 0.7 * wipe / (len(path) - 1)
    for k, point in enumerate(path[1:], start=1):
        last = k == len(path) - 1 and not crowded
        events = (Event("release", name),) if last else ()
        end = point.copy()
        if last:
            end[2] = kind.grasp_height + 0.002
        b.go("wipe", HandPose(end, hold_quat, 1.0), stroke_time, events=events, radius=radius, pause=False)
    if crowded:
        _put_back(b, facts, grasp, radius)
    else:
        b.go("retract", HandPose(b.pose.pos, hold_quat, 0.0), 0.5, radius=radius, pause=False)
    retract_to(b, rest)


def _put_back(b: ScriptBuilder, facts: SceneFacts, grasp: HandPose, radius: float) -> None:
    """Carry the mop back over its start spot, turned as it stood, set it down and let go."""
    name = facts.mop
    lifted = b.pose.pos + np.array([0.0, 0.0, 0.03])
    b.go("retract", b.pose.moved(pos=lifted), 0.4, radius=radius, pause=False)
    above = grasp.pos + np.array([0.0, 0.0, b.rng.uniform(0.03, 0.06)])
    vias = b.carry(above, [b.wander(b.pose.pos, above, (0.02, 0.05))], held=name)
    b.go("retract", HandPose(above, grasp.quat, 1.0), b.var.duration("move", b.rng), vias, radius=radius)
    down = grasp.pos + np.array([0.0, 0.0, 0.002])
    b.go(
        "retract",
        HandPose(down, grasp.quat, 1.0),
        0.6,
        events=(Event("release", name),),
        radius=radius,
        pause=False,
    )
    b.go("retract", HandPose(down, grasp.quat, 0.0), 0.4, radius=radius, pause=False)
