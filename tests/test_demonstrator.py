"""The simulated human demonstrator: trajectories, hand posing, and whole labelled demonstrations."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from robosubtask_env.demonstrator import HandPose, Segment, Trajectory, record_demonstration
from robosubtask_env.demonstrator.hand import (
    FINGERS,
    SEGMENT_CACHE_SIZE,
    HandPoser,
    HandStyle,
    add_demo_hand,
    closed_curl,
)
from robosubtask_env.demonstrator.trajectory import Event, NaturalSpline
from robosubtask_env.demonstrator.variation import sample_variation
from robosubtask_env.interpolation import minimum_jerk
from robosubtask_env.subtasks import SUBTASKS, TASK_SEQUENCES

W, H = 32, 24
UP = np.array([1.0, 0.0, 0.0, 0.0])


def _pose(x: float, y: float, z: float, grip: float = 0.0) -> HandPose:
    return HandPose(np.array([x, y, z]), UP, grip)


def test_min_jerk_profile_starts_and_ends_at_rest():
    s = np.linspace(0, 1, 1001)
    u = minimum_jerk(s)
    assert u[0] == 0.0 and u[-1] == pytest.approx(1.0)
    assert np.all(np.diff(u) >= 0)
    assert minimum_jerk(0.5) == pytest.approx(0.5)
    vel = np.gradient(u, s)
    assert abs(vel[0]) < 1e-2 and abs(vel[-1]) < 1e-2 and vel.max() == pytest.approx(1.875, rel=1e-3)


def test_segment_passes_through_its_via_point_and_ends_on_target():
    via = np.array([0.3, 0.2, 0.25])
    seg = Segment("reach", _pose(0.0, 0.0, 0.1), _pose(0.5, 0.0, 0.1, 1.0), 2.0, vias=via[None])
    ts = np.linspace(0, 2.0, 2001)
    path = np.array([seg.pose(t).pos for t in ts])
    assert np.min(np.linalg.norm(path - via, axis=1)) < 2e-3
    assert np.allclose(seg.pose(2.0).pos, [0.5, 0.0, 0.1]) and seg.pose(2.0).grip == pytest.approx(1.0)
    assert np.allclose(seg.pose(0.0).pos, [0.0, 0.0, 0.1])
    assert seg.path_length > 0.5  # the detour is longer than the straight line


def test_segment_rejects_bad_label_and_duration():
    with pytest.raises(ValueError, match="not a sub-task"):
        Segment("dance", _pose(0, 0, 0), _pose(1, 0, 0), 1.0)
    with pytest.raises(ValueError, match="duration"):
        Segment("reach", _pose(0, 0, 0), _pose(1, 0, 0), 0.0)


def test_spline_on_floats_is_the_array_formula_to_the_last_bit():
    """NaturalSpline evaluates on Python floats (every physics step of a demonstration); the numbers are the
    array formula's, and the spline passes through its points."""
    rng = np.random.default_rng(7)
    knots = np.concatenate([[0.0], np.cumsum(rng.uniform(0.02, 0.3, 5))])
    spline = NaturalSpline(knots, rng.uniform(-0.5, 0.5, (6, 3)))
    for x in [*rng.uniform(-0.1, knots[-1] + 0.1, 500), *knots]:
        i = min(max(int(np.searchsorted(spline.knots, x, side="right")) - 1, 0), len(spline.h) - 1)
        h, a = spline.h[i], (spline.knots[i + 1] - x) / spline.h[i]
        b = (x - spline.knots[i]) / h
        ref = a * spline.points[i] + b * spline.points[i + 1]
        ref = ref + ((a**3 - a) * spline.m[i] + (b**3 - b) * spline.m[i + 1]) * h**2 / 6.0
        assert np.array_equal(spline(float(x)), ref)
    np.testing.assert_allclose([spline(k) for k in knots], spline.points, atol=1e-12)


def test_trajectory_labels_one_per_frame_and_merges_spans():
    a, b, c = _pose(0, 0, 0), _pose(0.2, 0, 0), _pose(0.2, 0.2, 0)
    traj = Trajectory(
        [
            Segment("reach", a, b, 1.0),
            Segment("reach", b, b, 0.5),
            Segment("pick", b, c, 1.0, events=(Event("attach", "x"),)),
        ]
    )
    labels = traj.frame_labels(30.0)
    assert len(labels) == traj.frame_count(30.0) == 76
    assert labels.count("reach") == 45 and labels[-1] == "pick"
    assert [s[0] for s in traj.label_spans()] == ["reach", "pick"]
    with pytest.raises(ValueError):
        Trajectory([])


def test_fingers_curl_further_around_thinner_objects():
    for name, (sign, _, l1, l2) in FINGERS.items():
        thin = closed_curl(0.012, 1.0, sign, l1, l2)
        thick = closed_curl(0.03, 1.0, sign, l1, l2)
        assert thin > thick, name


def _finger_poses(poser: HandPoser, data: mujoco.MjData, grip: float, radius: float) -> np.ndarray:
    quat = np.array([0.9, 0.1, -0.3, 0.2]) / np.linalg.norm([0.9, 0.1, -0.3, 0.2])
    poser.set_fingers(data, np.array([0.5, -0.1, 0.2]), quat, grip, radius)
    return np.hstack([data.mocap_pos, data.mocap_quat]).copy()


def test_remembered_finger_poses_are_the_computed_ones():
    """set_fingers remembers the finger segments per (closure, radius): a remembered pose is bit for bit a fresh
    poser's, also after the memory was cleared (more closures than it holds), and the fingers do close."""
    spec = mujoco.MjSpec()
    style = HandStyle(scale=1.07)
    add_demo_hand(spec.worldbody, style, np.zeros(3))
    model = spec.compile()
    data = mujoco.MjData(model)
    poser = HandPoser(model, style)
    grips = [0.0, 1.0, *np.linspace(0.0, 1.0, SEGMENT_CACHE_SIZE + 7)]
    first = [_finger_poses(poser, data, g, 0.0301) for g in grips]
    again = [_finger_poses(poser, data, g, 0.0301) for g in grips]
    fresh = [_finger_poses(HandPoser(model, style), mujoco.MjData(model), g, 0.0301) for g in grips]
    assert all(np.array_equal(a, b) and np.array_equal(a, c) for a, b, c in zip(first, again, fresh))
    assert not np.array_equal(first[0], first[1])
    assert len(poser._segment_cache) <= SEGMENT_CACHE_SIZE


def test_variation_is_seeded():
    a = sample_variation(np.random.default_rng(3))
    b = sample_variation(np.random.default_rng(3))
    c = sample_variation(np.random.default_rng(4))
    assert a == b and a != c
    assert 0.88 <= a.style.scale <= 1.12


@pytest.fixture(scope="module")
def demos():
    """Every task simulated without images (rendering dominates the cost; labels and physics are the same)."""
    return {
        task: record_demonstration(task, seed=5, width=W, height=H, render=False) for task in TASK_SEQUENCES
    }


@pytest.fixture(scope="module")
def rendered():
    return record_demonstration("cleaning", seed=5, width=W, height=H)


@pytest.mark.parametrize("task", list(TASK_SEQUENCES))
def test_demonstration_is_labelled_frame_by_frame_in_task_order(demos, task):
    demo = demos[task]
    assert demo.frames is None
    assert 90 <= len(demo.labels) <= 751
    assert demo.info["frames"] == len(demo.labels)
    assert set(demo.labels) <= set(SUBTASKS)
    runs = [demo.labels[0]] + [b for a, b in zip(demo.labels, demo.labels[1:]) if a != b]
    assert tuple(runs) == TASK_SEQUENCES[task]


def test_rendered_video_has_one_frame_per_label_and_shows_motion(demos, rendered):
    assert rendered.frames.shape == (len(rendered.labels), H, W, 3) and rendered.frames.dtype == np.uint8
    assert rendered.labels == demos["cleaning"].labels  # rendering does not change the simulation
    assert rendered.outcome == demos["cleaning"].outcome
    motion = np.abs(np.diff(rendered.frames.astype(np.int16), axis=0)).sum(axis=(1, 2, 3))
    assert (motion > 0).mean() > 0.5


@pytest.mark.parametrize("task", list(TASK_SEQUENCES))
def test_demonstration_achieves_its_task(demos, task):
    out = demos[task].outcome
    if task == "pick_place":
        assert out["placed"]
    elif task == "pick_pour":
        assert out["fraction_in_target"] >= 0.7 and out["fraction_in_source"] == 0.0 and out["placed"]
    elif task == "pick_give":
        assert out["held_by_human"]
    else:
        assert out["fraction_cleared"] >= 0.9


def test_same_seed_same_video_other_seed_other_demonstration(rendered):
    again = record_demonstration("cleaning", seed=5, width=W, height=H)
    assert again.labels == rendered.labels
    assert np.array_equal(again.frames, rendered.frames)
    other = record_demonstration("cleaning", seed=6, width=W, height=H, render=False)
    assert other.info["spans"] != rendered.info["spans"]


def test_bad_arguments_are_rejected():
    with pytest.raises(ValueError, match="unknown task"):
        record_demonstration("juggling", seed=0, width=W, height=H)
    with pytest.raises(ValueError, match="image size"):
        record_demonstration("cleaning", seed=0, width=33, height=24)
