"""The chain scene keeps its coasters and dirt patches clear of where the human holds a taken object: after a
hand-over the object hangs there, and a later task must put something down on the coaster or wipe the patch."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from robosubtask_env.catalog import get_kind
from robosubtask_env.env import RoboSubtaskEnv
from robosubtask_env.human import WITHDRAW_DISTANCE, WITHDRAW_STEP
from robosubtask_env.placement import set_free_pose
from robosubtask_env.tasks import CHAIN_SCENE
from robosubtask_env.tasks.chain_scene import WITHDRAWN_CLEARANCE, withdrawn_zone

SEEDS = range(30)


@pytest.fixture(scope="module")
def env() -> RoboSubtaskEnv:
    env = RoboSubtaskEnv("chain")
    yield env
    env.close()


def _gap(zone, xy) -> float:
    (x0, x1), (y0, y1) = zone
    return float(np.hypot(max(x0 - xy[0], 0.0, xy[0] - x1), max(y0 - xy[1], 0.0, xy[1] - y1)))


def test_a_taken_object_hangs_in_the_withdrawn_zone(env: RoboSubtaskEnv) -> None:
    env.reset(seed=4, options={"chain": "pick_give(box)"})
    grasp = env.data.site_xpos[env.index.hand_grasp_site].copy()
    adr = env.index.free_qpos["box"]
    # Oracle (simulator state set by the test): the box presented in the palm, then the gripper opens.
    set_free_pose(env.data, adr, grasp, env.data.qpos[adr + 3 : adr + 7].copy())
    env.data.qvel[:] = 0.0
    mujoco.mj_forward(env.model, env.data)
    open_hand = np.zeros(env.action_space.shape, dtype=np.float32)
    for _ in range(int(np.ceil(WITHDRAW_DISTANCE / WITHDRAW_STEP)) + 5):
        env.step(open_hand)
    assert env.data.eq_active[env.index.hand_welds["box"]]
    zone = withdrawn_zone(env.scene_spec)
    held = env.data.xpos[env.index.bodies["box"]][:2]
    assert _gap(zone, env.data.site_xpos[env.index.hand_grasp_site][:2]) < 1e-6
    assert _gap(zone, held) < 0.01
    assert np.linalg.norm(held - grasp[:2]) > 0.1  # it really was drawn back


def test_coasters_and_patches_keep_clear_of_the_withdrawn_hand(env: RoboSubtaskEnv) -> None:
    spec = env.scene_spec
    zone = withdrawn_zone(spec)
    widest = max(get_kind(spec.objects[g]).footprint_radius for g in spec.givable)
    closest = np.inf
    for seed in SEEDS:
        env.reset(seed=seed)
        for role, (x, y, _) in env._layout.poses.items():
            if role in CHAIN_SCENE.markers:
                gap = _gap(zone, (x, y)) - spec.footprint(role) - widest
                assert gap >= WITHDRAWN_CLEARANCE - 1e-9, (seed, role, gap)
                closest = min(closest, gap)
    assert closest < WITHDRAWN_CLEARANCE + 0.05  # the rule binds: markers do come near the zone
