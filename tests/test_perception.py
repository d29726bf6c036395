"""Wrist-camera perception: deprojection, detection against the simulator's poses, the servo law."""

from __future__ import annotations

import numpy as np
import pytest

from robosubtask_env.cameras import Intrinsics
from robosubtask_env.env import RoboSubtaskEnv
from skills.library import default_library
from skills.perception import Detection, Frame, SegmentationDetector, WristCamera, deproject, top_height
from skills.primitives import CameraGoals, ExecutionContext, GroundTruthGoals, SkillFailure
from skills.servo import ServoGains, servo_velocity

INTR = Intrinsics(fx=160.0, fy=160.0, cx=63.5, cy=63.5, width=128, height=128)


def test_deproject_inverts_the_pinhole_projection():
    rng = np.random.default_rng(0)
    pts = np.column_stack(
        [rng.uniform(-0.2, 0.2, 50), rng.uniform(-0.2, 0.2, 50), -rng.uniform(0.2, 1.0, 50)]
    )
    u = INTR.cx + INTR.fx * pts[:, 0] / -pts[:, 2]
    v = INTR.cy - INTR.fy * pts[:, 1] / -pts[:, 2]
    np.testing.assert_allclose(deproject(u, v, -pts[:, 2], INTR), pts, atol=1e-12)


@pytest.fixture(scope="module")
def place_env():
    env = RoboSubtaskEnv("pick_place", action_mode="ee_abs")
    yield env
    env.close()


def _base_pose(env):
    return env.data.xpos[env.index.base_body], env.data.xmat[env.index.base_body].reshape(3, 3)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_single_frame_detections_are_within_a_centimetre(place_env, seed):
    """Each role seen from a viewpoint a few centimetres off its vertical: position error < 1 cm."""
    camera = WristCamera(place_env.model)
    detector = SegmentationDetector(place_env.model, place_env.index)
    for role, off in (("object", (0.03, -0.04)), ("distractor", (-0.04, 0.02)), ("place", (0.0, 0.05))):
        obs, _ = place_env.reset(seed=seed)
        truth = obs["objects"][role][:3].copy()
        view = np.array([truth[0] - 0.056 + off[0], truth[1] + off[1], 0.38])  # camera is 56 mm ahead in x
        for _ in range(25):
            obs, *_ = place_env.step(np.concatenate([view, obs["robot"]["ee_quat"], [0.0]]))
        det = detector.detect(
            camera.capture(place_env.data, detector.geom_roles), role, _base_pose(place_env)
        )
        assert det is not None and not det.touches_border
        err = np.linalg.norm(det.position - truth)
        assert err < 0.01, f"{role}: {err * 1000:.1f} mm"
        assert det.bbox[0] <= det.centre[0] <= det.bbox[2] and det.bbox[1] <= det.centre[1] <= det.bbox[3]
        assert np.hypot(*det.pixel_error) > 3  # genuinely off-centre
    camera.close()


def test_top_height_includes_the_visual_cap(place_env):
    # The syrup's collision cylinder is 0.11 m tall; its visual cap adds 12 mm that the camera sees.
    assert top_height(place_env.model, place_env.index.geoms["object"]) == pytest.approx(0.122, abs=1e-6)


def test_hidden_object_is_a_failure_with_a_reason(place_env):
    obs, info = place_env.reset(seed=3)
    adr = place_env.index.free_qpos["object"]
    place_env.data.qpos[adr : adr + 3] = [0.45, 0.9, 0.0]  # test setup: off the table, out of every view
    obs, _, _, _, info = place_env.step(
        np.concatenate([obs["robot"]["ee_pos"], obs["robot"]["ee_quat"], [0]])
    )
    goals = CameraGoals(place_env)
    ctx = ExecutionContext(env=place_env, goals=goals, obs=obs, info=info, max_steps=400)
    assert goals.detector.detect(goals.capture(ctx), "object", _base_pose(place_env)) is None
    ctx.memory.survey_dmp = default_library().get("reach").dmps["transport"]
    with pytest.raises(SkillFailure, match="object not detected"):
        goals.locate(ctx, "object")
    goals.close()


def test_servoed_estimate_matches_ground_truth(place_env):
    obs, info = place_env.reset(seed=4)
    goals = CameraGoals(place_env)
    ctx = ExecutionContext(env=place_env, goals=goals, obs=obs, info=info, max_steps=400)
    ctx.memory.survey_dmp = default_library().get("reach").dmps["transport"]
    est = goals.locate(ctx, "object")
    truth = GroundTruthGoals().locate(ctx, "object")
    assert np.linalg.norm(est.position - truth.position) < 0.005
    assert est.source == "camera" and ctx.steps > 0  # servoing moved the arm through env.step
    det = goals.last_detection
    assert abs(det.depth - goals.gains.d_ref) <= goals.gains.depth_tolerance
    goals.close()


def _detection(u: float, v: float, depth: float) -> Detection:
    z = np.zeros(3)
    return Detection("x", (0, 0, 1, 1), (u, v), depth, 50, False, z, z, None, (0.0, 0.0), z)


def _frame() -> Frame:
    # A camera looking straight down with its x axis along world -y (as the wrist camera at home).
    rot = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    return Frame(np.zeros((128, 128), np.float32), np.zeros((128, 128), np.int32), np.zeros(3), rot, INTR)


def test_servo_law_signs_band_and_saturation():
    gains = ServoGains(k_x=2.0, k_pz=2.0, d_ref=0.3, max_speed=0.1, lateral_tolerance=0.003)
    centred = servo_velocity(_detection(INTR.cx, INTR.cy, 0.3), _frame(), gains)
    assert centred.converged and np.allclose(centred.velocity, 0.0)
    # Object 16 px right of centre at 0.3 m: 3 cm along camera +x, i.e. world -y; too far: move down.
    cmd = servo_velocity(_detection(INTR.cx + 16, INTR.cy, 0.32), _frame(), gains)
    assert not cmd.converged
    assert cmd.velocity[1] < 0 and cmd.velocity[2] < 0 and abs(cmd.velocity[0]) < 1e-12
    np.testing.assert_allclose(cmd.lateral_error, [0.032, 0.0], atol=1e-9)
    fast = servo_velocity(_detection(INTR.cx + 60, INTR.cy - 60, 0.6), _frame(), gains)
    assert np.linalg.norm(fast.velocity) == pytest.approx(0.1)
    inside = servo_velocity(_detection(INTR.cx + 1, INTR.cy, 0.305), _frame(), gains)  # 1.9 mm, 5 mm
    assert inside.converged and np.allclose(inside.velocity, 0.0)
    with pytest.raises(ValueError, match="k_x"):
        ServoGains(k_x=0.0)
