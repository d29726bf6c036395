"""A free layout's look around the container before the pour's side is chosen.

The pour's yaw (:func:`skills.primitives.pour_pose.choose_pour_yaw`) keeps the bottle's start, the gripper's sweep
and the bottle's base swinging out clear of the objects the camera knows of: those located so far and those seen
beside them in the servo's last, close view of each. An object standing near the container that no such view
took in is not avoided: on the execution layouts of the from-video benchmark a green bottle 8 cm from the pour
start (layout 1723690458), a box 7 cm from it (494425112) and a mop under the wrist's path (rollout seed 1038)
were unknown, and the pour knocked them over or pushed them. So before the yaw is chosen, while some object of
the scene is neither located nor seen, the wrist camera looks down on the container from the highest of
:data:`~skills.primitives.goals.LOOK_DOWN_HEIGHTS` the arm reaches there (from 0.42 m the image covers some 20
cm around it) and every object of the scene it sees there that it did not know of becomes a neighbour. The held bottle goes straight up first (the
highest of those heights the arm reaches where it is): on a slant from where it was picked its base swept a
bottle placed 9 cm away over (tuning seed 49).
"""

from __future__ import annotations

import numpy as np

from skills.primitives.base import ExecutionContext
from skills.primitives.goals import LOOK_DOWN_HEIGHTS, CameraGoals
from skills.primitives.memory import ObjectEstimate
from skills.primitives.motion import reachable_lift, transport_to

__all__ = ["look_around"]


def look_around(ctx: ExecutionContext, container: ObjectEstimate) -> list[str]:
    """Look down on ``container`` and add the objects seen there that were unknown to ``ctx.memory.neighbours``
    (a free layout's camera resolver only; nothing to do when every object is known). Returns the names added.
    One seen within the footprint of a located container is its contents (as in the resolver's own
    neighbours)."""
    goals = ctx.goals
    if not (ctx.memory.free_layout and isinstance(goals, CameraGoals) and goals.source == "camera"):
        return []
    objects = ctx.env.spec_task.objects
    known = {e.role for e in goals.obstacles(ctx)} | {container.role, ctx.memory.held}
    unknown = [role for role in objects if role not in known]
    if not unknown:
        return []
    xy = np.array([container.position[0], container.position[1], 0.0])
    height = reachable_lift([(xy, ctx.target_quat)], list(LOOK_DOWN_HEIGHTS))
    if height is None:
        return []
    # straight up first: from where it was picked the held bottle's base is low among the others
    here = ctx.target_pos.copy()
    up = reachable_lift([(here * [1, 1, 0], ctx.target_quat)], [h for h in LOOK_DOWN_HEIGHTS if h > here[2]])
    if up is not None:
        transport_to(
            ctx,
            ctx.memory.survey_dmp,
            np.array([here[0], here[1], up]),
            None,
            speed=0.3,
            gripper=1.0,
            tolerance=0.02,
        )
    pose = xy + [0.0, 0.0, height]
    transport_to(ctx, ctx.memory.survey_dmp, pose, None, speed=0.3, gripper=1.0, tolerance=0.02)
    frame = goals.capture(ctx)
    located = {e.role: e.position for e in [*ctx.memory.estimates.values(), container]}
    added = []
    for name, (role, position) in goals.sightings(ctx, frame, unknown, located).items():
        ctx.memory.neighbours[name] = ObjectEstimate(role, position, None, goals.source)
        ctx.memory.neighbour_range[name] = float(np.linalg.norm(position[:2] - ctx.ee_pos[:2]))
        added.append(name)
    return added
