"""The chain scene and RoboSubtask/Chain-v0: layout, standing mop, per-bottle particles, the chain judge and its
side effects, determinism, check_env, pickling and the dm_env interface."""

from __future__ import annotations

import pickle

import gymnasium as gym
import mujoco
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import robosubtask_env  # noqa: F401  (registers the ids)
from robosubtask_env import predicates as P
from robosubtask_env.catalog import get_kind
from robosubtask_env.env import RoboSubtaskEnv
from robosubtask_env.placement import set_free_pose
from robosubtask_env.task import REACH_BAND
from robosubtask_env.tasks import CHAIN_SCENE
from robosubtask_env.tasks.chain_judge import SIDE_EFFECT_DISTANCE
from robosubtask_env.tasks.chain_scene import reach_goals

SEEDS = range(20)


@pytest.fixture(scope="module")
def env() -> RoboSubtaskEnv:
    env = RoboSubtaskEnv("chain")
    yield env
    env.close()


def _judge(env: RoboSubtaskEnv) -> dict:
    mujoco.mj_forward(env.model, env.data)
    return env.spec_task.evaluate(env.index, env.model, env.data)


def _settle(env: RoboSubtaskEnv, seconds: float = 0.3) -> None:
    mujoco.mj_step(env.model, env.data, int(seconds / env.model.opt.timestep))


def test_every_instance_is_named_in_observations_and_info(env: RoboSubtaskEnv) -> None:
    obs, info = env.reset(seed=0)
    expected = {
        *CHAIN_SCENE.objects,
        "white_coaster",
        "pink_coaster",
        "blue_coaster",
        "dirt_left",
        "dirt_right",
    }
    assert set(obs["objects"]) == expected
    assert info["chain"] and len(info["tasks"]) == 3 and info["side_effects"] == [] and not info["success"]
    assert set(info["instances"]) == expected and info["instances"]["teal_bottle"] == "teal_bottle"
    assert info["instances"]["pink_coaster"] == "coaster" and info["instances"]["dirt_left"] == "dirt_patch"
    assert env.observation_space.contains(obs)


def test_the_scene_builds_without_the_robot() -> None:
    from robosubtask_env.scene import compile_scene

    model = compile_scene(CHAIN_SCENE, with_robot=False)
    for name in (
        *CHAIN_SCENE.objects,
        "white_coaster",
        "dirt_right",
        "dirt_left_spot7",
        "teal_bottle_particle19",
    ):
        assert model.body(name).id > 0
    assert model.neq == len(CHAIN_SCENE.givable) and model.nu == 0


def test_layouts_are_apart_on_their_sides_and_reachable(env: RoboSubtaskEnv) -> None:
    from robosubtask_env.reachability import ReachabilityChecker

    checker = ReachabilityChecker(seed=1)  # other IK seeds than the sampler's
    spec = env.scene_spec
    for seed in SEEDS:
        env.reset(seed=seed)
        poses = env._layout.poses
        assert set(poses) == set(spec.regions)
        for role, (x, y, yaw) in poses.items():
            assert REACH_BAND[0] <= np.hypot(x, y) <= REACH_BAND[1], (seed, role)
            for position, _ in reach_goals(spec, role, (x, y, yaw)):
                assert checker.reachable(position).reachable, (seed, role, position)
            for other, (ox, oy, _) in poses.items():
                if other != role:
                    gap = np.hypot(x - ox, y - oy) - spec.footprint(role) - spec.footprint(other)
                    assert gap >= spec.clearance - 1e-9, (seed, role, other)
        assert poses["dirt_left"][1] > 0 > poses["dirt_right"][1]
        for role, body in env.index.bodies.items():  # settled where the layout put it, standing
            assert np.hypot(*(env.data.xpos[body][:2] - poses[role][:2])) < 0.01, (seed, role)
            assert P.is_upright(env.data, body, np.deg2rad(2.0)), (seed, role)


def test_the_mop_stands_by_itself(env: RoboSubtaskEnv) -> None:
    mop = env.index.bodies["mop"]
    for seed in range(5):
        env.reset(seed=seed)
        start = env.data.xpos[mop].copy()
        _settle(env, 2.0)
        assert P.is_upright(env.data, mop, np.deg2rad(1.0))
        assert np.linalg.norm(env.data.xpos[mop] - start) < 1e-3
        assert not P.is_grasped(env.data, env.index.geoms["mop"], env.index.left_pad, env.index.right_pad)


def test_each_bottle_starts_with_its_own_particles(env: RoboSubtaskEnv) -> None:
    sets = env.index.particle_sets
    assert set(sets) == {"green_bottle", "teal_bottle"} and not set(sets["green_bottle"]) & set(
        sets["teal_bottle"]
    )
    shape = get_kind("bottle").container
    for seed in range(5):
        env.reset(seed=seed)
        for bottle, bodies in sets.items():
            other = "teal_bottle" if bottle == "green_bottle" else "green_bottle"
            pts = env.data.xpos[bodies]
            inside = P.points_in_container(
                env.data, pts, env.index.bodies[bottle], shape.radius, shape.total_height
            )
            elsewhere = P.points_in_container(
                env.data, pts, env.index.bodies[other], shape.radius, shape.total_height
            )
            assert inside.all() and not elsewhere.any(), (seed, bottle)


CHAIN = [
    {"task": "pick_place", "object": "syrup", "target": "pink_coaster"},
    {"task": "pick_give", "object": "box"},
]


def _move(env: RoboSubtaskEnv, role: str, xy: np.ndarray) -> None:
    adr = env.index.free_qpos[role]
    set_free_pose(env.data, adr, np.array([xy[0], xy[1], 0.0]), env.data.qpos[adr + 3 : adr + 7].copy())
    env.data.qvel[:] = 0.0


def test_success_needs_every_effect_and_no_side_effect(env: RoboSubtaskEnv) -> None:
    _, info = env.reset(seed=3, options={"chain": CHAIN})
    assert [t["task"] for t in info["tasks"]] == ["pick_place", "pick_give"]
    assert env.spec_task.subtasks == (
        "reach",
        "pick",
        "move",
        "place",
        "retract",
        "reach",
        "pick",
        "give",
        "retract",
    )
    assert not info["success"] and info["retracted"]
    # Oracle (simulator state set by the test): the syrup onto its coaster, the box into the human's hand.
    _move(env, "syrup", env.data.mocap_pos[env.index.markers["pink_coaster"]])
    _settle(env)
    result = _judge(env)
    assert result["tasks"][0]["done"] and not result["tasks"][1]["done"] and not result["success"]
    env.data.eq_active[env.index.hand_welds["box"]] = 1
    result = _judge(env)
    assert result["tasks"][1]["held_by_human"] and result["tasks_done"] and result["no_side_effects"]
    assert result["success"]
    # A bystander pushed 5 cm: a side effect naming it and the distance; the chain no longer succeeds.
    cup = env.index.bodies["red_cup"]
    _move(env, "red_cup", env.data.xpos[cup][:2] + [0.05, 0.0])
    result = _judge(env)
    assert not result["success"] and result["tasks_done"]
    assert [(s["instance"], s["effect"]) for s in result["side_effects"]] == [("red_cup", "moved")]
    assert result["side_effects"][0]["value"] == pytest.approx(0.05, abs=0.005)


def test_side_effects_name_the_instance_and_what_changed(env: RoboSubtaskEnv) -> None:
    env.reset(seed=4, options={"chain": CHAIN})
    assert _judge(env)["side_effects"] == []
    # Within the tolerance: no side effect.
    _move(env, "red_cup", env.data.xpos[env.index.bodies["red_cup"]][:2] + [SIDE_EFFECT_DISTANCE / 2, 0])
    assert _judge(env)["side_effects"] == []
    # The named, carried object may move (it is the task's effect), the mop may not (no cleaning here).
    _move(env, "syrup", env.data.xpos[env.index.bodies["syrup"]][:2] + [0.1, 0])
    _move(env, "mop", env.data.xpos[env.index.bodies["mop"]][:2] + [0.0, 0.04])
    assert [(s["instance"], s["effect"]) for s in _judge(env)["side_effects"]] == [("mop", "moved")]
    env.reset(seed=4, options={"chain": CHAIN})
    adr = env.index.free_qpos["green_bottle"]
    env.data.qpos[adr + 3 : adr + 7] = [np.cos(np.pi / 4), np.sin(np.pi / 4), 0, 0]  # lying on its side
    patch = next(p for p in env.scene_spec.dirt_sets() if p.role == "dirt_right")
    env.data.userdata[patch.start : patch.start + 2] = 1.0  # two spots of a patch no task cleans
    teal = env.index.particle_sets["teal_bottle"]
    for adr_p in env.model.jnt_qposadr[env.model.body_jntadr[teal[:5]]]:  # 5 of 20 particles out on the table
        env.data.qpos[adr_p : adr_p + 3] = [0.2, -0.6, 0.01]
    effects = {(s["instance"], s["effect"]): s["value"] for s in _judge(env)["side_effects"]}
    assert effects.keys() == {
        ("green_bottle", "knocked_over"),
        ("green_bottle", "spilled"),  # the bottle lies on its side: its particles are no longer inside it
        ("dirt_right", "cleaned"),
        ("teal_bottle", "spilled"),
    }
    assert effects[("green_bottle", "knocked_over")] == pytest.approx(90.0, abs=1.0)
    assert effects[("dirt_right", "cleaned")] == pytest.approx(0.25)
    assert effects[("teal_bottle", "spilled")] == pytest.approx(0.25)


def test_a_pour_and_a_cleaning_are_judged_on_their_own_instances(env: RoboSubtaskEnv) -> None:
    chain = "pick_pour(teal_bottle, yellow_bowl, white_coaster); cleaning(dirt_left)"
    env.reset(seed=5, options={"chain": chain})
    result = _judge(env)
    pour, clean = result["tasks"]
    assert pour["fraction_in_source"] == 1.0 and not pour["poured"] and not clean["cleaned"]
    assert clean["mop_returned"]  # it has not left its place
    # Oracle: the teal bottle's particles into the bowl, the bottle onto its coaster, dirt_left cleared.
    bowl = env.data.xpos[env.index.bodies["yellow_bowl"]]
    for k, adr in enumerate(
        env.model.jnt_qposadr[env.model.body_jntadr[env.index.particle_sets["teal_bottle"]]]
    ):
        env.data.qpos[adr : adr + 3] = bowl + [0.03 * np.cos(k), 0.03 * np.sin(k), 0.02 + 0.002 * k]
    _move(env, "teal_bottle", env.data.mocap_pos[env.index.markers["white_coaster"]])
    patch = next(p for p in env.scene_spec.dirt_sets() if p.role == "dirt_left")
    env.data.userdata[patch.start : patch.start + patch.count] = 1.0
    _settle(env, 0.5)
    result = _judge(env)
    assert result["tasks"][0]["fraction_in_target"] == 1.0 and result["tasks"][0]["done"]
    assert result["tasks"][1]["done"] and result["side_effects"] == [] and result["success"]


def test_same_seed_same_episode_and_replay(env: RoboSubtaskEnv) -> None:
    other = RoboSubtaskEnv("chain", task_options={"chain_length": 2})
    obs_a, info_a = env.reset(seed=11, options={"chain_length": 2})
    obs_b, info_b = other.reset(seed=11)
    assert info_a["chain"] == info_b["chain"] and env._layout == other._layout
    assert all(np.array_equal(obs_a["objects"][k], obs_b["objects"][k]) for k in obs_a["objects"])
    rng = np.random.default_rng(0)
    actions = [env.action_space.sample() * 0 + rng.uniform(-1, 1, env.action_space.shape) for _ in range(15)]
    for action in actions:
        env.step(action.astype(np.float32))
        other.step(action.astype(np.float32))
    assert np.array_equal(env.data.qpos, other.data.qpos) and np.array_equal(env.data.qvel, other.data.qvel)
    _, info_c = other.reset(seed=12)
    assert info_c["chain"] != info_a["chain"] or other._layout != env._layout
    other.close()


def test_pickled_env_keeps_its_chain(env: RoboSubtaskEnv) -> None:
    env.reset(seed=2, options={"chain": CHAIN})
    env.step(np.zeros(env.action_space.shape, dtype=np.float32))
    copy = pickle.loads(pickle.dumps(env))
    assert copy.spec_task.subtasks == env.spec_task.subtasks
    action = np.full(env.action_space.shape, 0.3, dtype=np.float32)
    _, _, _, _, info_a = env.step(action)
    _, _, _, _, info_b = copy.step(action)
    # Close, not bit-identical: MuJoCo's sleep bookkeeping of resting particles is not part of the saved state
    # (pick & pour's env differs by the same ~1e-5 after a round trip).
    assert np.allclose(env.data.qpos, copy.data.qpos, atol=1e-3) and info_a["chain"] == info_b["chain"]
    assert info_a["tasks"][0].keys() == info_b["tasks"][0].keys()
    copy.close()


def test_bad_reset_options_are_refused(env: RoboSubtaskEnv) -> None:
    with pytest.raises(ValueError, match="unknown instance 'purple_cup'"):
        env.reset(seed=0, options={"chain": [{"task": "pick_give", "object": "purple_cup"}]})
    with pytest.raises(ValueError, match="unknown reset option"):
        env.reset(seed=0, options={"chian": []})
    with pytest.raises(ValueError, match="1 to 4 tasks"):
        env.reset(seed=0, options={"chain_length": 5})
    single = RoboSubtaskEnv("pick_give")
    with pytest.raises(ValueError, match="needs the chain env"):
        single.reset(seed=0, options={"chain": CHAIN})
    single.close()


def test_check_env_and_gym_make() -> None:
    env = gym.make("RoboSubtask/Chain-v0", task_options={"chain_length": 1})
    assert env.spec.max_episode_steps == CHAIN_SCENE.max_episode_steps
    check_env(env.unwrapped, skip_render_check=True)
    _, info = env.reset(seed=0)
    assert len(info["tasks"]) == 1
    env.close()


def test_dm_env_load_of_the_chain_env() -> None:
    from robosubtask_env.dm import load

    dm = load("chain", seed=3)
    step = dm.reset()
    assert (
        step.first()
        and "objects/green_bottle" in step.observation
        and "objects/dirt_left" in step.observation
    )
    assert set(step.observation) == set(dm.observation_spec())
    step = dm.step(np.zeros(dm.action_spec().shape, dtype=np.float32))
    assert step.mid() and dm.info["chain"] and "side_effects" in dm.info
    dm.close()


def test_the_standing_mop_is_picked_up_by_friction() -> None:
    env = RoboSubtaskEnv("chain", action_mode="ee_abs")
    env.reset(seed=0)
    mop = env.index.bodies["mop"]
    start = env.data.xpos[mop].copy()
    top = start + [0.0, 0.0, get_kind("mop").grasp_height]
    here, quat = env.target_pose

    def go(position: np.ndarray, grip: float) -> None:
        env.step(np.concatenate([position, quat, [grip]]).astype(np.float32))

    for k in range(1, 41):  # above the handle, tool down, open
        go(here + (top + [0, 0, 0.1] - here) * k / 40, 0.0)
    for k in range(1, 21):
        go(top + [0, 0, 0.1 * (1 - k / 20)], 0.0)
    for _ in range(10):
        go(top, 0.0)
    for _ in range(15):
        go(top, 1.0)
    for k in range(1, 31):
        go(top + [0, 0, 0.1 * min(k / 20, 1.0)], 1.0)
    assert P.is_grasped(env.data, env.index.geoms["mop"], env.index.left_pad, env.index.right_pad)
    assert env.data.xpos[mop][2] - start[2] == pytest.approx(0.1, abs=0.01) and P.is_upright(env.data, mop)
    env.close()


def test_the_human_takes_whichever_givable_object_is_presented(env: RoboSubtaskEnv) -> None:
    env.reset(seed=6, options={"chain": "pick_give(syrup)"})
    open_hand = np.zeros(env.action_space.shape, dtype=np.float32)
    assert not env.data.eq_active[list(env.index.hand_welds.values())].any()
    _move(env, "syrup", env.data.site_xpos[env.index.hand_grasp_site][:2])  # oracle: presented in the palm
    adr = env.index.free_qpos["syrup"]
    env.data.qpos[adr + 2] = env.data.site_xpos[env.index.hand_grasp_site][2]
    mujoco.mj_forward(env.model, env.data)
    _, _, terminated, _, info = env.step(open_hand)
    active = {role for role, eq in env.index.hand_welds.items() if env.data.eq_active[eq]}
    assert active == {"syrup"} and info["tasks"][0]["held_by_human"] and info["success"] and terminated


def test_the_chain_does_not_depend_on_the_visual_variation(env: RoboSubtaskEnv) -> None:
    varied = RoboSubtaskEnv("chain", variation=True)
    for seed in range(3):
        _, plain = env.reset(seed=seed)
        _, other = varied.reset(seed=seed)
        assert plain["chain"] == other["chain"] and env._layout == varied._layout
    varied.close()
