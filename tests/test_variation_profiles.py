"""Variation profiles: the held-out profile draws outside the training ranges, seeded; profile files load."""

from __future__ import annotations

import dataclasses
import json

import mujoco
import numpy as np
import pytest

from robosubtask_env.demonstrator import (
    DEFAULT_PROFILE,
    HELDOUT_PROFILE,
    DatasetConfig,
    assign_splits,
    generate_dataset,
    load_variation_profile,
    record_demonstration,
)
from robosubtask_env.demonstrator.dataset import video_seed
from robosubtask_env.demonstrator.variation import SKIN_TONES, sample_variation
from robosubtask_env.demonstrator.world import build_demo_model
from robosubtask_env.tasks import get_task
from segmenter.data import read_bundle

N_DRAWS = 300


def draws(profile, n=N_DRAWS, seed=0):
    rng = np.random.default_rng(seed)
    return [sample_variation(rng, profile) for _ in range(n)]


def tilt_deg(v):
    return np.rad2deg(np.abs(np.asarray(v.camera_tilt)))


def distance_to_polyline(point, vertices):
    best = np.inf
    for a, b in zip(vertices[:-1], vertices[1:]):
        u = np.clip(np.dot(point - a, b - a) / np.dot(b - a, b - a), 0.0, 1.0)
        best = min(best, float(np.linalg.norm(point - (a + u * (b - a)))))
    return best


def test_default_profile_is_the_training_distribution():
    default, heldout = draws(DEFAULT_PROFILE), draws(HELDOUT_PROFILE)
    assert load_variation_profile("default") is DEFAULT_PROFILE
    assert all(np.abs(v.camera_shift).max() <= 0.015 and tilt_deg(v).max() <= 1.2 for v in default)
    assert all(0.7 <= v.light_scale[0] <= 1.2 and 0.6 <= v.light_scale[1] <= 1.3 for v in default)
    assert {v.distractor_count for v in default} == {0, 1, 2, 3}
    assert all(v.table_rgba is None for v in default)
    # The held-out draws differ, so the comparison below is not vacuous.
    assert any(np.abs(v.camera_shift).max() > 0.015 for v in heldout)


def test_heldout_camera_light_and_clutter_lie_outside_the_training_ranges():
    for v in draws(HELDOUT_PROFILE):
        assert 0.02 - 1e-9 <= np.linalg.norm(v.camera_shift) <= 0.05 + 1e-9
        assert 2.0 - 1e-6 <= np.rad2deg(np.linalg.norm(v.camera_tilt)) <= 4.0 + 1e-6
        key, fill = v.light_scale
        assert not 0.7 <= key <= 1.2 and not 0.6 <= fill <= 1.3
        assert not 0.05 <= v.ambient <= 0.25
        assert 3 <= v.distractor_count <= 6
        assert not 0.85 <= v.speed < 1.19  # x0.7 or x1.4 of a training speed
        sleeve = np.asarray(v.style.sleeve_rgba[:3])
        assert ((sleeve < 0.1) | (sleeve > 0.8)).all()
        assert distance_to_polyline(np.asarray(v.style.skin_rgba[:3]), SKIN_TONES) > 0.05
        assert not 0.88 <= v.style.scale <= 1.12
        assert v.table_rgba is not None and not np.allclose(v.table_rgba[:3], (0.62, 0.52, 0.42), atol=0.1)
    counts = {v.distractor_count for v in draws(HELDOUT_PROFILE)}
    assert counts == {3, 4, 5, 6}


def test_heldout_draws_are_seeded():
    assert draws(HELDOUT_PROFILE, 5, seed=3) == draws(HELDOUT_PROFILE, 5, seed=3)
    assert draws(HELDOUT_PROFILE, 5, seed=3) != draws(HELDOUT_PROFILE, 5, seed=4)


def test_heldout_variation_moves_the_compiled_camera_and_recolours_the_table():
    spec = get_task("pick_place")
    moved = sample_variation(np.random.default_rng(1), HELDOUT_PROFILE)
    still = dataclasses.replace(
        moved, camera_shift=(0.0, 0.0, 0.0), camera_tilt=(0.0, 0.0, 0.0), table_rgba=None
    )
    rest = np.array([0.86, 0.1, 0.1])
    a, b = (build_demo_model(spec, v, [], rest, 30.0) for v in (moved, still))
    cam = a.camera("demo").id
    assert np.allclose(a.cam_pos[cam] - b.cam_pos[cam], moved.camera_shift)
    rel = np.empty(4)
    inv = np.empty(4)
    mujoco.mju_negQuat(inv, b.cam_quat[cam])
    mujoco.mju_mulQuat(rel, a.cam_quat[cam], inv)
    angle = np.rad2deg(2 * np.arccos(min(1.0, abs(rel[0]))))
    assert 2.0 - 0.05 <= angle <= 4.0 + 0.05
    table = a.geom("table_top").id
    assert np.allclose(a.geom_rgba[table], moved.table_rgba)
    assert not np.allclose(b.geom_rgba[table], moved.table_rgba)


def test_heldout_demonstration_places_its_distractors_and_records_the_profile():
    demo = record_demonstration(
        "cleaning", seed=2, width=32, height=24, render=False, profile=HELDOUT_PROFILE
    )
    assert 3 <= demo.info["distractors"] <= 6
    assert demo.info["profile"] == "heldout" and 0.02 <= demo.info["camera_shift_m"] <= 0.05
    plain = record_demonstration("cleaning", seed=2, width=32, height=24, render=False)
    assert "profile" not in plain.info


def test_profile_file_loads_over_its_base(tmp_path):
    path = tmp_path / "far_camera.json"
    path.write_text(json.dumps({"base": "heldout", "distractors": [5, 5], "camera_shift_norm": [0.03, 0.03]}))
    profile = load_variation_profile(path)
    assert profile.name == "far_camera" and profile.distractors == (5, 5)
    assert profile.table_colours == HELDOUT_PROFILE.table_colours
    for v in draws(profile, 20):
        assert v.distractor_count == 5 and np.isclose(np.linalg.norm(v.camera_shift), 0.03)
    one_band = tmp_path / "slow.json"
    one_band.write_text(json.dumps({"speed": [0.5, 0.6], "sleeve": [[0.0, 0.05], [0.9, 1.0]]}))
    slow = load_variation_profile(str(one_band))
    assert slow.speed == ((0.5, 0.6),) and slow.camera_shift == DEFAULT_PROFILE.camera_shift
    assert all(0.5 <= v.speed <= 0.6 for v in draws(slow, 20))


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("{not json", "not valid JSON"),
        ('{"camera_shfit": [0, 1]}', "unknown profile key 'camera_shfit'"),
        ('{"speed": [1.2, 0.8]}', "speed: \\[lo, hi\\]"),
        ('{"distractors": [1, 2.5]}', "whole numbers"),
        ('{"ambient": "bright"}', "ambient: expected"),
        ('{"table_colours": [[0.5, 0.5]]}', "table_colours: a colour"),
        ('{"base": "night"}', "unknown base profile 'night'"),
        ("[1, 2]", "a JSON object"),
    ],
)
def test_bad_profile_file_names_what_is_wrong(tmp_path, text, message):
    path = tmp_path / "bad.json"
    path.write_text(text)
    with pytest.raises(ValueError, match=message):
        load_variation_profile(path)


def test_unknown_profile_name_is_a_clear_error():
    with pytest.raises(ValueError, match="unknown variation profile 'night'.*default, heldout"):
        load_variation_profile("night")
    with pytest.raises(ValueError, match="unknown variation profile"):
        DatasetConfig(out="x", per_task=1, variation="night")


def test_heldout_dataset_has_only_its_own_splits_and_seeds(tmp_path):
    config = DatasetConfig(
        out=tmp_path,
        per_task=3,
        tasks=("cleaning",),
        width=32,
        height=24,
        val_fraction=0.34,
        variation="heldout",
    )
    splits = assign_splits(config)
    assert sorted(splits.values()) == ["heldout", "heldout", "heldout_val"]
    assert all(vid.endswith("_heldout") for vid in splits)
    assert video_seed(0, "cleaning", 0, "heldout") != video_seed(0, "cleaning", 0)
    generate_dataset(config, progress=False)
    names = sorted(p.name for p in (tmp_path / "splits").iterdir())
    assert names == ["heldout.split1.bundle", "heldout_val.split1.bundle"]
    assert not (tmp_path / "dataset.json").exists() and (tmp_path / "dataset_heldout.json").is_file()
    listed = read_bundle(tmp_path / "splits" / "heldout.split1.bundle")
    listed += read_bundle(tmp_path / "splits" / "heldout_val.split1.bundle")
    assert sorted(listed) == sorted(f"{vid}.txt" for vid in splits)
    assert sorted(p.stem for p in (tmp_path / "videos").iterdir()) == sorted(splits)
    meta = json.loads((tmp_path / "meta" / f"{sorted(splits)[0]}.json").read_text())
    assert meta["profile"] == "heldout" and meta["distractors"] >= 3
