"""The chain scene's liquid is as blue as the mop's head: liquid poured into a cup is not taken for the mop."""

from __future__ import annotations

import mujoco
import numpy as np

from robosubtask_env.catalog import get_kind
from robosubtask_env.env import RoboSubtaskEnv
from robosubtask_env.placement import particle_positions, set_particle_position
from skills.executor import start_memory
from skills.library import default_library
from skills.primitives import CameraGoals, ExecutionContext
from skills.primitives.motion import transport_to

#: Seed 2 (length 3): the survey view from which, once the teal bottle had poured into the red cup, the camera
#: took the liquid in the cup (60 pixels at 0.45 m) for the mop (lost sight of it while servoing on it).
SEED, VIEW = 2, (0.397, -0.358, 0.477)


def _pour_into(env: RoboSubtaskEnv, bottle: str, container: str) -> None:
    """Put ``bottle``'s particles into ``container`` (stacked as the scene fills a bottle) and let them settle."""
    model, data, index = env.model, env.data, env.index
    shape = get_kind(env.spec_task.objects[container]).container
    local = particle_positions(
        len(index.particle_sets[bottle]), shape.radius - shape.wall, shape.floor, np.random.default_rng(0)
    )
    base = data.xpos[index.bodies[container]]
    for body, p in zip(index.particle_sets[bottle], local, strict=True):
        set_particle_position(data, model.jnt_qposadr[model.body_jntadr[body]], base + p)
    mujoco.mj_forward(model, data)


def test_liquid_poured_into_a_cup_is_not_the_mop_and_the_mop_is_still_found() -> None:
    env = RoboSubtaskEnv("chain", action_mode="ee_abs")
    obs, info = env.reset(seed=SEED, options={"chain_length": 3})
    goals = CameraGoals(env)
    try:
        ctx = ExecutionContext(env=env, goals=goals, obs=obs, info=info, max_steps=2000)
        start_memory(ctx, default_library(), free_layout=True)
        _pour_into(env, "teal_bottle", "red_cup")
        transport_to(ctx, ctx.memory.survey_dmp, np.array(VIEW), ctx.ready_quat, speed=0.4, tolerance=0.01)
        cup = obs["objects"]["red_cup"][:3]
        detector = goals.detector
        frame = goals.capture(ctx)
        liquid_area, detector.scene.liquid_area = detector.scene.liquid_area, 0.0
        detector._last = None
        blind = detector.detect(frame, "mop", goals._base_pose(ctx))  # without the liquid's size check
        detector.scene.liquid_area = liquid_area
        detector._last = None
        seen = detector.detect(frame, "mop", goals._base_pose(ctx))
        assert blind is not None and np.linalg.norm(goals._to_world(ctx, blind.position)[:2] - cup[:2]) < 0.03
        assert seen is None or np.linalg.norm(goals._to_world(ctx, seen.position)[:2] - cup[:2]) > 0.1
        mop = goals.locate(ctx, "mop")  # from there, the real mop (its head covers far more than the liquid)
        assert np.linalg.norm(mop.position[:2] - obs["objects"]["mop"][:2]) < 0.02
    finally:
        goals.close()
        env.close()
