"""Each predicate on hand-set MuJoCo states, true and false."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from robosubtask_env import predicates as P
from robosubtask_env.catalog import BOTTLE_SHAPE, CUP_SHAPE
from robosubtask_env.dirt import DirtTracker
from robosubtask_env.env import RoboSubtaskEnv
from robosubtask_env.placement import set_free_pose, set_particle_position, yaw_quat
from robosubtask_env.tasks.common import placed, retracted


def settle(env: RoboSubtaskEnv) -> None:
    mujoco.mj_forward(env.model, env.data)


@pytest.fixture
def place_env() -> RoboSubtaskEnv:
    env = RoboSubtaskEnv("pick_place")
    env.reset(seed=0)
    return env


def put(env: RoboSubtaskEnv, role: str, pos, quat=(1.0, 0, 0, 0)) -> None:
    set_free_pose(env.data, env.index.free_qpos[role], np.asarray(pos, float), np.asarray(quat, float))
    env.data.qvel[:] = 0
    settle(env)


def test_placed_true_on_target_false_elsewhere_tilted_or_lifted(place_env: RoboSubtaskEnv) -> None:
    env = place_env
    target = env.data.mocap_pos[env.index.markers["place"]].copy()
    put(env, "object", target + [0.02, -0.02, 0.0])
    assert placed(env.index, env.model, env.data, "object", "place")
    put(env, "object", target + [0.08, 0.0, 0.0])
    assert not placed(env.index, env.model, env.data, "object", "place")
    put(env, "object", target + [0.0, 0.0, 0.05])
    assert not placed(env.index, env.model, env.data, "object", "place")
    tilt = np.array([np.cos(np.deg2rad(15)), np.sin(np.deg2rad(15)), 0, 0])  # 30 deg about x
    put(env, "object", target, tilt)
    assert not P.is_upright(env.data, env.index.bodies["object"])


def test_released_and_grasped_follow_pad_contacts(place_env: RoboSubtaskEnv) -> None:
    env = place_env
    pinch = env.data.site_xpos[env.index.pinch_site].copy()
    geoms = env.index.geoms["object"]
    assert P.is_released(env.data, geoms, env.index.gripper_geoms)
    assert not P.is_grasped(env.data, geoms, env.index.left_pad, env.index.right_pad)
    # Close the fingers onto the syrup bottle placed between them (kinematically: no physics step).
    put(env, "object", pinch - [0, 0, 0.07])
    for adr in env.index.finger_qpos:
        env.data.qpos[adr] = 0.0425 - 0.023 + 0.0005
    settle(env)
    assert P.is_grasped(env.data, geoms, env.index.left_pad, env.index.right_pad)
    assert not P.is_released(env.data, geoms, env.index.gripper_geoms)


def test_particle_fractions_count_cup_bottle_and_table() -> None:
    env = RoboSubtaskEnv("pick_pour")
    env.reset(seed=0)
    idx = env.index
    args = (
        idx.particles,
        idx.bodies["source"],
        BOTTLE_SHAPE.radius,
        BOTTLE_SHAPE.total_height,
        idx.bodies["target"],
        CUP_SHAPE.radius,
        CUP_SHAPE.total_height,
    )
    f_in, f_src, f_spill = P.particle_fractions(env.data, *args)
    assert (f_in, f_src, f_spill) == (0.0, 1.0, 0.0)
    cup = env.data.xpos[idx.bodies["target"]].copy()
    for i, adr in enumerate(idx.particle_qpos):
        if i < 15:
            pos = cup + [0.0, 0.0, 0.02 + 0.003 * i]  # inside the cup
        else:
            pos = cup + [0.3, 0.0, 0.01]  # on the table
        set_particle_position(env.data, int(adr), pos)
    settle(env)
    f_in, f_src, f_spill = P.particle_fractions(env.data, *args)
    assert f_in == pytest.approx(0.75) and f_src == 0.0 and f_spill == pytest.approx(0.25)
    for i, adr in enumerate(idx.particle_qpos[:3]):  # 3 of 20 out: exactly 0.15, no rounding above it
        set_particle_position(env.data, int(adr), cup + [0.3, 0.1 * i, 0.01])
    for adr in idx.particle_qpos[3:]:
        set_particle_position(env.data, int(adr), cup + [0.0, 0.0, 0.03])
    settle(env)
    assert P.particle_fractions(env.data, *args)[2] <= 0.15
    # Containers are judged at their current pose: lift the cup away and the particles are no longer in it.
    put(env, "target", cup + [0, 0, 0.2], yaw_quat(0.0))
    assert P.particle_fractions(env.data, *args)[0] == 0.0


def test_held_by_human_needs_the_weld_and_no_robot_contact() -> None:
    env = RoboSubtaskEnv("pick_give")
    env.reset(seed=0)
    idx = env.index
    geoms = idx.geoms["object"]
    assert not P.held_by_human(env.data, idx.weld_eq, geoms, idx.robot_geoms)
    env.data.eq_active[idx.weld_eq] = 1
    settle(env)
    assert P.held_by_human(env.data, idx.weld_eq, geoms, idx.robot_geoms)
    pinch = env.data.site_xpos[idx.pinch_site].copy()
    put(env, "object", pinch - [0, 0, 0.07], yaw_quat(np.pi / 2))  # still between the robot's fingers
    for adr in idx.finger_qpos:
        env.data.qpos[adr] = 0.0425 - 0.025 + 0.0005
    settle(env)
    assert not P.held_by_human(env.data, idx.weld_eq, geoms, idx.robot_geoms)


def test_dirt_is_cleared_only_under_a_head_touching_the_table() -> None:
    env = RoboSubtaskEnv("cleaning")
    env.reset(seed=0)
    idx = env.index
    head = env.model.geom("mop_head").id
    tracker = DirtTracker(head_geom=head, table_geom=idx.table_geom, dirt_mocap=idx.dirt_mocap)
    spot = env.data.mocap_pos[idx.dirt_mocap[0]].copy()
    put(env, "mop", spot + [0, 0, 0.03])  # hovering over the spot
    tracker.update(env.model, env.data)
    assert P.cleared_fraction(env.data, slice(0, 8)) == 0.0
    put(env, "mop", spot + [0, 0, -0.0005])  # resting on it
    tracker.update(env.model, env.data)
    cleared = env.data.userdata[:8] > 0.5
    assert cleared[0]
    assert P.cleared_fraction(env.data, slice(0, 8)) == pytest.approx(cleared.mean())
    assert cleared.sum() < 8  # only the spots under the 12 x 7 cm head


def test_retracted_is_the_home_tool_pose_and_at_rest(place_env: RoboSubtaskEnv) -> None:
    env = place_env
    assert retracted(env.index, env.data)
    env.data.qpos[env.index.arm_qpos[0]] += 2 * np.pi  # same pose, wrapped continuous joint
    settle(env)
    assert retracted(env.index, env.data)
    env.data.qpos[env.index.arm_qpos[1]] += 0.1  # shoulder moved: tool several cm away
    settle(env)
    assert not retracted(env.index, env.data)
    env.data.qpos[env.index.arm_qpos[1]] -= 0.1
    env.data.qpos[env.index.arm_qpos[6]] += 0.3  # wrist rolled 17 deg
    settle(env)
    assert not retracted(env.index, env.data)
    env.data.qpos[env.index.arm_qpos[6]] -= 0.3
    env.data.qvel[env.index.arm_dof[2]] = 1.0  # still moving
    settle(env)
    assert not retracted(env.index, env.data)


def test_at_joint_pose_wraps_angles() -> None:
    home = np.array([0.0, 0.47, 3.14, -1.33, 0.0, -1.34, 1.57])
    assert P.at_joint_pose(home + [2 * np.pi, 0, 0, 0, 0, 0, 0], np.zeros(7), home)
    assert not P.at_joint_pose(home + [0, 0.3, 0, 0, 0, 0, 0], np.zeros(7), home)


def test_in_contact_matches_pairs_in_either_order_and_skips_excluded_contacts() -> None:
    from types import SimpleNamespace

    rng = np.random.default_rng(0)
    for trial in range(2000):
        n = int(rng.integers(1, 60))
        g1, g2 = rng.integers(0, 80, n).astype(np.int32), rng.integers(0, 80, n).astype(np.int32)
        exclude = rng.integers(0, 2, n).astype(np.int32)
        extra = int(rng.integers(0, 5))  # the contact buffer holds more than ncon entries
        contact = SimpleNamespace(
            geom1=np.concatenate([g1, np.zeros(extra, np.int32)]),
            geom2=np.concatenate([g2, np.zeros(extra, np.int32)]),
            exclude=np.concatenate([exclude, np.zeros(extra, np.int32)]),
        )
        data = SimpleNamespace(ncon=n, contact=contact)
        a = rng.choice(80, int(rng.integers(1, 15)), replace=False)
        b = (
            np.array([rng.integers(0, 80)])
            if trial % 2
            else rng.choice(80, int(rng.integers(1, 15)), replace=False)
        )
        pairs = {(int(x), int(y)) for x, y, e in zip(g1, g2, exclude) if e == 0}
        expected = any((x in a and y in b) or (y in a and x in b) for x, y in pairs)
        assert P.in_contact(data, a, b) == expected
    assert not P.in_contact(SimpleNamespace(ncon=0, contact=None), np.array([1]), np.array([2]))
