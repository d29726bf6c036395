"""Perception from pixels: no segmentation buffer, the detector's recall, the depth-sensor model, the camera pose
from kinematics, the scene variation."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from robosubtask_env.cameras import CameraRig
from robosubtask_env.depth_sensor import INVALID_DEPTH, DepthSensorModel
from robosubtask_env.env import RoboSubtaskEnv
from robosubtask_env.subtasks import TASK_SEQUENCES
from skills.camera_pose import WristCameraPose
from skills.detection_metrics import DetectionCounts, ground_truth_boxes, match_frame
from skills.executor import execute_plan
from skills.library import default_library
from skills.pixel_detector import ColourDepthDetector
from skills.primitives import CameraGoals
from skills.wrist_frames import wrist_frames

TASKS = tuple(TASK_SEQUENCES)


@pytest.fixture(scope="module")
def library():
    return default_library()


@pytest.mark.parametrize("task", TASKS)
def test_default_perception_succeeds_without_the_segmentation_buffer(task, library, monkeypatch):
    def no_segmentation(*args, **kwargs):
        raise AssertionError("the camera perception read the segmentation buffer")

    monkeypatch.setattr(CameraRig, "segmentation", no_segmentation)
    env = RoboSubtaskEnv(task, action_mode="ee_abs")
    try:
        result = execute_plan(env, TASK_SEQUENCES[task], seed=0, library=library)
    finally:
        env.close()
    assert result.perception == "camera"
    assert result.success, result.failure
    with pytest.raises(AssertionError, match="segmentation buffer"):  # the oracle does read it
        execute_plan(env, TASK_SEQUENCES[task], seed=0, library=library, perception="oracle")


def test_detector_recall_and_precision_on_fixed_frames():
    counts = DetectionCounts()
    for task in TASKS:
        env = RoboSubtaskEnv(task, action_mode="ee_abs")
        detector = ColourDepthDetector(env.spec_task)
        for item in wrist_frames(env, 10, seed=500, variation=task in ("pick_place", "cleaning")):
            dets = [
                (b.cls, b.bbox) for b in sorted(detector.detect_all(item.frame), key=lambda b: -b.n_pixels)
            ]
            counts.add(match_frame(dets, ground_truth_boxes(item.labels, item.roles, detector.class_of)))
        env.close()
    table = counts.table()["all"]
    assert table["ground_truth"] >= 60
    assert table["recall"] >= 0.8 and table["precision"] >= 0.85, table


@pytest.mark.parametrize("distance", [0.5, 1.0])
def test_depth_noise_grows_with_the_square_of_the_distance(distance):
    sensor = DepthSensorModel()
    flat = np.full((300, 300), distance)
    measured = sensor.apply(flat, np.random.default_rng(0)).astype(float)
    assert np.all(measured != INVALID_DEPTH)
    error = measured - flat
    # Quantisation to the 1 mm unit adds unit^2 / 12 to the variance (Sheppard).
    expected = np.sqrt(sensor.sigma(distance) ** 2 + sensor.depth_unit**2 / 12)
    assert error.std() == pytest.approx(expected, rel=0.1)
    assert abs(error.mean()) < 0.1 * expected
    assert np.allclose(np.round(measured / sensor.depth_unit), measured / sensor.depth_unit)
    if distance == 1.0:
        assert sensor.sigma(1.0) == pytest.approx(4 * sensor.sigma(0.5))


def test_depth_sensor_invalid_pixels_and_determinism():
    sensor = DepthSensorModel()
    depth = np.full((40, 40), 0.6)
    depth[10:30, 10:30] = 0.4  # a box 20 cm in front of the background
    depth[0, 0] = 0.1  # closer than the minimum range
    a = sensor.apply(depth, np.random.default_rng(3))
    assert a[0, 0] == INVALID_DEPTH
    ring = np.zeros_like(depth, bool)
    ring[9, 10:30] = ring[30, 10:30] = ring[10:30, 9] = ring[10:30, 30] = True  # background next to the box
    assert 0.3 < np.mean(a[ring] == INVALID_DEPTH) < 0.9
    assert np.all(a[11:29, 11:29] != INVALID_DEPTH)  # the near side keeps its measurement
    np.testing.assert_array_equal(a, sensor.apply(depth, np.random.default_rng(3)))
    with pytest.raises(ValueError, match="min_range"):
        DepthSensorModel(min_range=5.0)


def test_camera_pose_from_kinematics_matches_the_rendered_camera():
    env = RoboSubtaskEnv("pick_give", action_mode="ee_abs")
    env.reset(seed=0)
    pose = WristCameraPose(env.model)
    cam = env.model.camera("wrist").id
    rng = np.random.default_rng(0)
    for _ in range(20):
        q = rng.uniform(-2.2, 2.2, 7)
        env.data.qpos[env.index.arm_qpos] = q
        mujoco.mj_forward(env.model, env.data)
        pos, rot = pose.in_world(env.data.qpos[env.index.arm_qpos])
        assert np.linalg.norm(pos - env.data.cam_xpos[cam]) < 1e-3
        assert np.abs(rot - env.data.cam_xmat[cam].reshape(3, 3)).max() < 1e-6
    with pytest.raises(ValueError, match="7 finite"):
        pose.in_world(np.zeros(6))
    env.close()


def test_variation_changes_the_look_not_the_layout():
    env = RoboSubtaskEnv("pick_place", action_mode="ee_abs")
    obs0, _ = env.reset(seed=4)
    nominal = (env.model.light_diffuse.copy(), env.model.geom_rgba[env.index.table_geom].copy())
    assert env.scene_variation is None
    obs1, _ = env.reset(seed=4, options={"variation": True})
    for role in obs0["objects"]:
        np.testing.assert_allclose(obs1["objects"][role][:2], obs0["objects"][role][:2], atol=1e-3)
    first = env.scene_variation
    assert first is not None
    assert not np.allclose(env.model.geom_rgba[env.index.table_geom], nominal[1]) or not np.allclose(
        env.model.light_diffuse, nominal[0]
    )
    env.reset(seed=4, options={"variation": True})
    assert env.scene_variation == first  # same seed, same variation
    env.reset(seed=4)
    np.testing.assert_array_equal(env.model.light_diffuse, nominal[0])
    np.testing.assert_array_equal(env.model.geom_rgba[env.index.table_geom], nominal[1])
    with pytest.raises(ValueError, match="variation"):
        env.reset(seed=4, options={"variation": "yes"})
    varied = RoboSubtaskEnv("pick_place", action_mode="ee_abs", variation=True)
    varied.reset(seed=4)
    assert varied.scene_variation == first
    env.close()
    varied.close()


def test_camera_goals_modes(library):
    env = RoboSubtaskEnv("pick_place", action_mode="ee_abs")
    env.reset(seed=0)
    assert CameraGoals(env, perception="oracle").source == "oracle"
    with pytest.raises(ValueError, match="unknown camera perception"):
        CameraGoals(env, perception="lidar")
    env.close()


def test_bench_perception_command_writes_its_tables(tmp_path, capsys):
    import json

    from robosubtask_cli.main import main

    out = tmp_path / "perception.json"
    assert main(["bench-perception", "--layouts", "0", "--frames", "4", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    for name in ("nominal", "variation"):
        det = data["detection"][name]
        assert det["frames"] == 4 and det["ms_mean"] > 0
        assert det["classes"]["all"]["ground_truth"] > 0
    assert "recall" in capsys.readouterr().out
    assert main(["bench-perception", "--frames", "-1"]) == 2


def test_detector_asked_again_on_one_frame_gives_its_components_without_detecting_again(monkeypatch):
    env = RoboSubtaskEnv("pick_pour", action_mode="ee_abs")
    try:
        frames = [item.frame for item in wrist_frames(env, 3, seed=500)]
        detector = ColourDepthDetector(env.spec_task)
    finally:
        env.close()

    def summary(blobs):
        return [(b.cls, b.bbox, b.n_pixels, b.mask.tobytes()) for b in blobs]

    fresh = [summary(ColourDepthDetector(env.spec_task).detect_all(f)) for f in frames]
    runs = []
    real = ColourDepthDetector._detect_all
    monkeypatch.setattr(ColourDepthDetector, "_detect_all", lambda self, f: runs.append(f) or real(self, f))
    for k in [0, 0, 1, 0, 2, 2]:
        blobs = detector.detect_all(frames[k])
        assert summary(blobs) == fresh[k]
        blobs.clear()  # a caller's list is its own
    order = [next(k for k, g in enumerate(frames) if g is f) for f in runs]
    assert order == [0, 1, 0, 2]  # detected again only for another frame
