"""Fixtures shared by test modules: what several of them would otherwise each build."""

from __future__ import annotations

import pytest

from robosubtask_env.env import RoboSubtaskEnv
from skills.camera_pose import WristCameraPose
from skills.perception import WristCamera


@pytest.fixture(scope="module")
def chain_world():
    """The chain env (``ee_abs`` actions), its wrist camera and the camera's kinematics, one per test module."""
    env = RoboSubtaskEnv("chain", action_mode="ee_abs")
    camera, kinematics = WristCamera(env.model), WristCameraPose(env.model)
    yield env, camera, kinematics
    camera.close()
    env.close()
