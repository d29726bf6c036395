"""A free layout's pour keeps the arm's links clear (skills.primitives.pour_arm): at the pour start its path is
played on a copy of the env's joint reference; the played links are where the arm goes, and a known object in
their way makes the pour take another way (on execution layout 1085672728 the forearm pushed the mop's handle,
on 1530823330 the elbow came down through the syrup)."""

from __future__ import annotations

import os

import numpy as np
import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

from robosubtask_env.catalog import get_kind  # noqa: E402
from robosubtask_env.env import RoboSubtaskEnv  # noqa: E402
from skills.library import default_library  # noqa: E402
from skills.primitives import ExecutionContext, GroundTruthGoals, pour_arm  # noqa: E402
from skills.primitives.grasping import grasp_height  # noqa: E402
from skills.primitives.memory import ObjectEstimate, PourStart  # noqa: E402
from skills.primitives.motion import converge, transport_to  # noqa: E402
from skills.primitives.pour_pose import choose_pour_yaw, pour_poses  # noqa: E402

BOTTLE, CONTAINER = "teal_bottle", "yellow_bowl"


@pytest.fixture()
def at_start():
    """Chain layout 0 with the pinch at the pour start beside the bowl (no bottle held: the check is the arm's)."""
    env = RoboSubtaskEnv("chain", action_mode="ee_abs")
    obs, info = env.reset(seed=0, options={"chain_length": 3})
    ctx = ExecutionContext(env=env, goals=GroundTruthGoals(), obs=obs, info=info, max_steps=3000)
    ctx.memory.free_layout = True
    library = default_library()
    bowl = ctx.goals.locate(ctx, CONTAINER)
    yaw = choose_pour_yaw(ctx, BOTTLE, bowl)
    (start, quat), _ = pour_poses(ctx, BOTTLE, bowl, yaw)
    transport_to(ctx, library.get("reach").dmps["transport"], start, quat, speed=0.25)
    converge(ctx, start, quat, tolerance=0.003, max_steps=40)
    kind = get_kind(env.spec_task.objects[BOTTLE])
    ctx.memory.pour = PourStart(cup=bowl, mouth_offset=kind.height - grasp_height(kind), yaw=yaw)
    pour = library.get("pour")

    def path_of(y: float, q0: np.ndarray):
        return pour.path(ctx, BOTTLE, bowl, ctx.memory.pour.mouth_offset, y, q0)

    yield ctx, path_of
    env.close()


def _arm(env) -> np.ndarray:
    return np.array([env.data.xpos[env.model.body(n).id] for n in pour_arm.LINK_BODIES])


def test_the_played_links_are_where_the_arm_goes(at_start) -> None:
    ctx, path_of = at_start
    positions, quats = path_of(ctx.memory.pour.yaw, ctx.target_quat.copy())
    points, lag = pour_arm.played_links(ctx, positions, quats)
    assert lag < pour_arm.MAX_LAG
    per_sample = len(pour_arm.LINK_BODIES) - 1
    worst = 0.0
    for k, (pos, quat) in enumerate(zip(positions, quats)):
        ctx.act(pos, quat)
        if k % pour_arm.SAMPLE_EVERY == 0:
            block = points[k // pour_arm.SAMPLE_EVERY * per_sample * pour_arm.SEGMENT_POINTS :][
                : per_sample * pour_arm.SEGMENT_POINTS
            ]
            origins = np.vstack([block[:: pour_arm.SEGMENT_POINTS], block[-1:]])
            worst = max(worst, float(np.linalg.norm(origins - _arm(ctx.env), axis=1).max()))
    assert worst < 0.03  # the real arm lags its reference by a few centimetres at most


def test_a_clear_pour_is_left_as_it_is(at_start) -> None:
    ctx, path_of = at_start
    steps, yaw = ctx.steps, ctx.memory.pour.yaw
    first = path_of(yaw, ctx.target_quat.copy())
    positions, _ = pour_arm.clear_arm_pour(ctx, BOTTLE, path_of)
    assert ctx.steps == steps and ctx.memory.pour.yaw == yaw
    assert np.array_equal(positions, first[0])


def test_a_known_object_in_the_links_way_moves_the_pour(at_start, monkeypatch) -> None:
    ctx, path_of = at_start
    pour0 = ctx.memory.pour
    first = path_of(pour0.yaw, ctx.target_quat.copy())
    points, _ = pour_arm.played_links(ctx, *first)
    exclude = (BOTTLE, CONTAINER)
    assert pour_arm.arm_margin(ctx, points, exclude) >= 0.0
    # the green bottle (as the resolver knows it) under the lowest link point more than 12 cm from the bowl
    far = np.linalg.norm(points[:, :2] - pour0.cup.position[:2], axis=1) > 0.12
    low = points[far][np.argmin(points[far][:, 2])]
    assert low[2] - pour_arm.LINK_RADIUS < get_kind(ctx.env.spec_task.objects["green_bottle"]).height
    known = ctx.goals.obstacles
    there = ObjectEstimate("green_bottle", np.array([low[0], low[1], 0.0]), None, "test")
    monkeypatch.setattr(
        ctx.goals, "obstacles", lambda c: [there if e.role == "green_bottle" else e for e in known(c)]
    )
    assert pour_arm.arm_margin(ctx, points, exclude) < -pour_arm.ARM_GAP  # they would touch it

    steps = ctx.steps
    positions, quats = pour_arm.clear_arm_pour(ctx, BOTTLE, path_of)
    assert ctx.steps > steps  # it went to another start
    assert np.linalg.norm(ctx.ee_pos - positions[0]) < 0.01
    again, lag = pour_arm.played_links(ctx, positions, quats)
    assert lag < pour_arm.MAX_LAG
    assert pour_arm.arm_margin(ctx, again, exclude) >= 0.0
