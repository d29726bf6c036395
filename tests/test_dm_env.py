"""The dm_env interface (robosubtask_env.dm): dm_env's own contract tests per task, specs, discounts, physics."""

from __future__ import annotations

import dataclasses
import subprocess
import sys

import dm_env
import numpy as np
import pytest
from absl.testing import absltest
from dm_env import specs, test_utils

from robosubtask_env import dm
from robosubtask_env.tasks import PICK_PLACE, TASKS

#: A short time limit so that dm_env's longer action sequence crosses two episode ends per episode pass.
SHORT_LIMIT = 4
SEQUENCE_LENGTH = 10


class _TaskContract(test_utils.EnvironmentTestMixin):
    """dm_env's contract tests on one task, with seeded random actions and a short time limit."""

    task = "pick_place"
    env_kwargs: dict = {}

    def make_object_under_test(self):
        return dm.load(self.task, seed=0, max_episode_steps=SHORT_LIMIT, **self.env_kwargs)

    def make_action_sequence(self):
        spec = self.environment.action_spec()
        rng = np.random.default_rng(0)
        for _ in range(SEQUENCE_LENGTH):
            yield rng.uniform(spec.minimum, spec.maximum).astype(spec.dtype)


class TestPickPlaceContract(_TaskContract, absltest.TestCase):
    task = "pick_place"


class TestPickPourContract(_TaskContract, absltest.TestCase):
    task = "pick_pour"


class TestPickGiveContract(_TaskContract, absltest.TestCase):
    task = "pick_give"


class TestCleaningContract(_TaskContract, absltest.TestCase):
    task = "cleaning"


class TestCameraObservationContract(_TaskContract, absltest.TestCase):
    """Images are part of the flattened observation and conform to their specs."""

    env_kwargs = {"obs_mode": "rgbd", "camera_size": (32, 24), "action_mode": "ee_abs"}


def test_every_task_is_covered_by_a_contract_class():
    covered = {cls.task for cls in _TaskContract.__subclasses__()}
    assert covered == set(TASKS)


def test_specs_mirror_the_gymnasium_spaces():
    env = dm.load("pick_pour", obs_mode="rgbd", camera_size=(32, 24))
    obs_spec = env.observation_spec()
    assert {"robot/qpos", "robot/ee_quat", "objects/source", "images/wrist_rgb", "images/wrist_depth"} <= set(
        obs_spec
    )
    assert type(obs_spec["robot/qpos"]) is specs.Array and obs_spec["robot/qpos"].shape == (7,)
    rgb = obs_spec["images/wrist_rgb"]
    assert isinstance(rgb, specs.BoundedArray) and rgb.shape == (24, 32, 3) and rgb.dtype == np.uint8
    assert rgb.maximum.max() == 255
    box = env.gym_env.action_space
    action = env.action_spec()
    assert isinstance(action, specs.BoundedArray) and action.shape == box.shape and action.dtype == box.dtype
    np.testing.assert_array_equal(action.minimum, box.low)
    np.testing.assert_array_equal(action.maximum, box.high)
    first = env.reset()
    assert set(first.observation) == set(obs_spec)
    env.close()


def test_time_limit_ends_with_discount_one_and_next_step_restarts():
    env = dm.load("pick_place", seed=1, max_episode_steps=3)
    hold = np.zeros(7, dtype=np.float32)
    assert env.reset().first()
    steps = [env.step(hold) for _ in range(3)]
    assert [s.step_type for s in steps] == [dm_env.StepType.MID] * 2 + [dm_env.StepType.LAST]
    assert all(s.discount == 1.0 for s in steps)
    assert env.step(hold).first()
    env.close()


def _pinch_lowered(index, model, data) -> dict[str, float | bool]:
    """Success rule of a reach-down task: the pinch site 4 cm below its ready height."""
    drop = float(index.ready_pinch_pos[2] - data.site_xpos[index.pinch_site][2])
    return {"drop": drop, "success": drop > 0.04}


def test_termination_ends_with_discount_zero():
    reach_down = dataclasses.replace(PICK_PLACE, evaluate=_pinch_lowered)
    env = dm.load(reach_down, seed=2, max_episode_steps=50)
    down = np.array([0, 0, -1, 0, 0, 0, 0], dtype=np.float32)
    step = env.reset()
    count = 0
    while not step.last():
        step = env.step(down)
        count += 1
    assert 1 < count < 50, "the pinch should need a few steps to drop 4 cm, well inside the time limit"
    assert step.discount == 0.0 and step.reward == 1.0 and env.info["success"]
    assert env.step(down).first()
    env.close()


def test_physics_shares_model_and_data_with_the_env():
    env = dm.load("cleaning", seed=0)
    base = env.gym_env.unwrapped
    assert env.physics.model.ptr is base.model and env.physics.data.ptr is base.data
    first = env.reset()
    qpos = env.physics.data.qpos.copy()
    step = env.step(np.array([1, 0, 0, 0, 0, 0, 1], dtype=np.float32))
    assert np.abs(env.physics.data.qpos - qpos).max() > 1e-3, "a step through the env moves physics.data"
    joints = [f"joint_{i}" for i in range(1, 8)]
    np.testing.assert_array_equal(env.physics.named.data.qpos[joints], step.observation["robot/qpos"])
    assert env.physics.data.time == pytest.approx(base.data.time) and base.data.time > 0
    image = env.physics.render(height=48, width=64, camera_id="demo")
    assert image.shape == (48, 64, 3) and image.std() > 1.0
    assert not np.array_equal(first.observation["robot/qpos"], step.observation["robot/qpos"])
    env.close()


def test_same_seed_same_episodes():
    def starts(seed: int) -> list[np.ndarray]:
        env = dm.load("pick_give", seed=seed)
        out = [env.reset().observation["objects/object"] for _ in range(2)]
        env.close()
        return out

    a, b = starts(5), starts(5)
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])
    assert not np.allclose(a[0], a[1]), "the second episode continues the random stream"


def test_bad_arguments_are_named():
    with pytest.raises(ValueError, match="unknown task 'pouring'"):
        dm.load("pouring")
    with pytest.raises(ValueError, match="max_episode_steps"):
        dm.load("pick_place", max_episode_steps=0)
    with pytest.raises(ValueError, match="obs_mode"):
        dm.load("pick_place", obs_mode="lidar")


def test_importing_the_world_does_not_import_dm_control():
    code = "import sys, robosubtask_env, robosubtask_env.env; print('dm_control' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"
