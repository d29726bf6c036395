"""A free layout's pour looks down on the container before it chooses its side
(skills.primitives.pour_view.look_around): on two execution layouts of the from-video benchmark an object beside
the bowl was in no view the camera had taken, and the held bottle knocked it over. On layout 494425112 (the bowl
located from the start, as here) the side chosen without the look swings the bottle's base over the box; on
1723690458 the chain's own run shows it (the green bottle knocked over before, not after: benchmarks.md)."""

from __future__ import annotations

import os

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

import skills.primitives.pour_pose as pour_pose  # noqa: E402
from robosubtask_env.env import RoboSubtaskEnv  # noqa: E402
from skills.executor import start_memory  # noqa: E402
from skills.library import default_library  # noqa: E402
from skills.primitives import ExecutionContext  # noqa: E402
from skills.primitives import goals as goals_module  # noqa: E402
from skills.primitives.memory import ObjectEstimate  # noqa: E402
from skills.primitives.pour_view import look_around  # noqa: E402


@pytest.mark.parametrize(("seed", "other"), [(494425112, "box")])
def test_the_pour_side_avoids_an_object_only_the_look_around_sees(seed: int, other: str) -> None:
    env = RoboSubtaskEnv("chain", action_mode="ee_abs")
    try:
        obs, info = env.reset(seed=seed, options={"chain_length": 3})
        ctx = ExecutionContext(
            env=env, goals=goals_module.CameraGoals(env), obs=obs, info=info, max_steps=3000
        )
        start_memory(ctx, default_library(), free_layout=True)
        bowl = ctx.goals.locate(ctx, "yellow_bowl")
        ctx.memory.estimates["yellow_bowl"] = bowl
        assert other not in {e.role for e in ctx.goals.obstacles(ctx)}
        before = pour_pose.choose_pour_yaw(ctx, "teal_bottle", bowl)

        assert other in look_around(ctx, bowl)
        after = pour_pose.choose_pour_yaw(ctx, "teal_bottle", bowl)

        # judged against where the object really stands (the simulator's pose), known alone
        truth = ObjectEstimate(other, env.data.xpos[env.index.bodies[other]].copy(), None, "truth")
        ctx.memory.estimates, ctx.memory.neighbours = {"yellow_bowl": bowl, other: truth}, {}
        assert not _clear(ctx, bowl, before)
        assert _clear(ctx, bowl, after)
    finally:
        env.close()


def _clear(ctx: ExecutionContext, bowl: ObjectEstimate, yaw: float) -> bool:
    """The pour side's test of a candidate: its start and sweep, and its bottle base's swing, clear."""
    gap = pour_pose._sweep_gap(ctx, "teal_bottle", bowl, yaw)
    return gap >= pour_pose.MIN_GAP and pour_pose._base_swing_clear(ctx, "teal_bottle", bowl, yaw)
