"""The ground-truth goal resolver: poses read from the simulator's state (a baseline and a debugging aid, an
oracle: a real robot has no such reading), and where a dirt patch's spots lie in the scene's spot list."""

from __future__ import annotations

import numpy as np

from skills.primitives.base import ExecutionContext, GoalResolver, SkillFailure
from skills.primitives.memory import ObjectEstimate

__all__ = ["GroundTruthGoals", "patch_spots"]


def patch_spots(spec, prefix: str) -> tuple[int, int] | None:
    """(first index into the scene's dirt spots, count) of the patch ``prefix`` (``dirt`` for a single task's
    patch, a patch instance such as ``dirt_left``); ``None`` if ``spec`` has no such patch."""
    for patch in spec.dirt_sets():
        if patch.role == prefix:
            return patch.start, patch.count
    return None


class GroundTruthGoals(GoalResolver):
    """Poses straight from the simulator state."""

    source = "ground_truth"

    def locate(self, ctx: ExecutionContext, role: str) -> ObjectEstimate:
        env = ctx.env
        if role == "hand":
            if env.index.hand_grasp_site < 0:
                raise SkillFailure("this scene has no human hand")
            return ObjectEstimate(
                role, env.data.site_xpos[env.index.hand_grasp_site].copy(), None, self.source
            )
        if role not in ctx.obs["objects"]:
            raise SkillFailure(f"unknown role {role!r}")
        pose = ctx.obs["objects"][role]
        yaw = None
        # The long axis of the box is its local y axis, of the mop's head its local x axis.
        turn = {"box": np.pi / 2, "mop": 0.0}.get(env.spec_task.objects.get(role, ""))
        if turn is not None:
            q = pose[3:]
            yaw = float(np.arctan2(2 * (q[0] * q[3] + q[1] * q[2]), 1 - 2 * (q[2] ** 2 + q[3] ** 2))) + turn
        return ObjectEstimate(role, pose[:3].copy(), yaw, self.source)

    def locate_group(self, ctx: ExecutionContext, prefix: str, count: int) -> list[ObjectEstimate]:
        """The spots of the dirt patch ``prefix`` (``dirt`` in the single task, a patch instance such as
        ``dirt_left`` in the chain scene)."""
        env = ctx.env
        where = patch_spots(env.spec_task, prefix)
        if where is None:
            raise SkillFailure(f"no group {prefix!r}")
        start, n = where
        pts = env.data.mocap_pos[env.index.dirt_mocap[start : start + n]]
        return [ObjectEstimate(f"{prefix}{i}", p.copy(), None, self.source) for i, p in enumerate(pts)]

    def obstacles(self, ctx: ExecutionContext) -> list[ObjectEstimate]:
        """Every object of the scene (ground truth knows them all)."""
        return [self.locate(ctx, role) for role in ctx.env.spec_task.objects]
