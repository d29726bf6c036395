"""Pixel perception of the chain scene's instances: two bottles told apart by colour, coasters by colour, the
dirt patches by side, a same-colour pair reported as ambiguous, instance names resolved by the goal resolvers.

Frames are rendered from the survey views the skills use (:data:`skills.primitives.goals.SURVEY_POSES`, the arm
set there by IK, tool down) after a fixed-seed reset of the chain env."""

from __future__ import annotations

import json

import mujoco
import numpy as np
import pytest

from robosubtask_env.catalog import get_kind
from robosubtask_env.tasks import get_task
from skills.detector_classes import SceneClasses
from skills.library import default_library
from skills.perception import SegmentationDetector
from skills.pixel_detector import FINGER_ROWS, AmbiguousDetection, ColourDepthDetector
from skills.primitives import CameraGoals, ExecutionContext, GroundTruthGoals
from skills.primitives.goals import SURVEY_POSES, AmbiguousGoal
from skills.wrist_frames import pose_tool_down

#: Layouts in which the survey views see each bottle whole in some view, with and without the variation (the first
#: four of seeds 0-15; chosen by scanning, fixed here; the chain layout's withdrawn zone moved the earlier ones).
SEEDS = (1, 5, 7, 14)
#: (seed, scene variation): each seed as built and under the variation's lights, table finish and clutter.
CONDITIONS = [*((s, False) for s in SEEDS), *((s, True) for s in SEEDS)]
#: Seed and survey view in which both bottles stand whole in one image (the first of seeds 0-69; found by scanning).
BOTH_BOTTLES = (30, 0)
#: Layout in which the teal bottle, moved 12 cm in front of the green one, is seen whole beside it by the first
#: survey views (found by scanning seeds 0-14; in most layouts one of the two is cut off there).
PAIR_SEED = 1
#: A survey view sees an object obliquely, before servoing: its located base centre is within this (m).
SURVEY_TOL = 0.03
#: A dirt detection farther than this from every true spot is a stray stain (m; a spot is 24 mm wide).
SPOT_TOL = 0.02


def _views(chain_world, seed: int, variation: bool = False):
    """(survey index, frame) of each survey view after ``reset(seed)`` (with the scene variation: lights, table
    finish, clutter), with a fresh detector of the episode."""
    env, camera, kinematics = chain_world
    env.reset(seed=seed, options={"variation": variation})
    out = []
    for i, pose in enumerate(SURVEY_POSES):
        assert pose_tool_down(env, pose)
        q = env.data.qpos[env.index.arm_qpos]
        out.append((i, camera.capture_rgbd(env.data, kinematics.in_world(q), None)))
    return ColourDepthDetector(env.spec_task), out


def _clear(det, frame) -> bool:
    """Seen whole: clear of the image border and of the bottom rows the gripper's fingers hide."""
    bottom = frame.intrinsics.height * (1 - FINGER_ROWS)
    return det is not None and not det.touches_border and det.bbox[3] < bottom - 1


def _base(chain_world):
    kinematics = chain_world[2]
    return kinematics.base_pos, kinematics.base_rot


def _truth(env, role: str) -> np.ndarray:
    if role in env.index.bodies:
        return env.data.xpos[env.index.bodies[role]][:2].copy()
    return env.data.mocap_pos[env.index.markers[role]][:2].copy()


def test_the_chain_scene_names_instances_and_the_single_tasks_do_not():
    chain = SceneClasses.of(get_task("chain"))
    assert chain.instances
    assert {chain.class_of("green_bottle"), chain.class_of("teal_bottle")} == {"bottle", "teal_bottle"}
    assert chain.class_of("white_coaster") == "place"
    assert chain.class_of("pink_coaster") != chain.class_of("blue_coaster")
    assert chain.class_of("dirt_left") == chain.class_of("dirt_right5") == "dirt"
    assert chain.hand_elevation > get_kind("mop").height  # the standing mop's handle is no hand
    assert chain.patch_of(np.array([0.5, 0.2])) == "dirt_left"
    assert chain.patch_of(np.array([0.5, -0.2])) == "dirt_right"
    assert chain.patch_of(np.array([0.5, 0.0])) is None
    for task in ("pick_place", "pick_pour", "pick_give", "cleaning"):
        assert not SceneClasses.of(get_task(task)).instances
    with pytest.raises(ValueError, match="unknown role"):
        chain.class_of("purple_bottle")


@pytest.mark.parametrize(("seed", "variation"), CONDITIONS)
def test_bottles_are_located_by_colour_and_never_swapped(chain_world, seed, variation):
    env = chain_world[0]
    detector, views = _views(chain_world, seed, variation)
    found = set()
    for _, frame in views:
        truth = {r: _truth(env, r) for r in ("green_bottle", "teal_bottle")}
        for role, other in (("green_bottle", "teal_bottle"), ("teal_bottle", "green_bottle")):
            det = detector.detect(frame, role, _base(chain_world))
            if not _clear(det, frame):
                continue
            error = np.linalg.norm(det.position[:2] - truth[role])
            assert error < SURVEY_TOL, (seed, role, error)
            assert error < np.linalg.norm(det.position[:2] - truth[other])  # not the other bottle
            found.add(role)
    assert found == {"green_bottle", "teal_bottle"}, (seed, found)


def test_coasters_are_located_by_colour(chain_world):
    env = chain_world[0]
    coasters = ("white_coaster", "pink_coaster", "blue_coaster")
    for seed, variation in CONDITIONS:
        detector, views = _views(chain_world, seed, variation)
        found = set()
        for _, frame in views:
            for role in coasters:
                det = detector.detect(frame, role, _base(chain_world))
                if det is None:
                    continue
                # Seen whole, it is located; cut off (a coaster near the base, which the survey views see only
                # at their edge: servoing then centres it), it is still the right one.
                errors = {c: np.linalg.norm(det.position[:2] - _truth(env, c)) for c in coasters}
                assert min(errors, key=errors.get) == role, (seed, role, errors)
                assert errors[role] < (SURVEY_TOL if _clear(det, frame) else 2 * SURVEY_TOL), (
                    seed,
                    role,
                    errors,
                )
                found.add(role)
        assert found == set(coasters), (seed, found)


def test_dirt_patches_are_told_apart_by_side(chain_world):
    env = chain_world[0]
    for seed in SEEDS:
        detector, views = _views(chain_world, seed)
        spots = {
            p.role: env.data.mocap_pos[env.index.dirt_mocap[p.start : p.start + p.count]]
            for p in env.spec_task.dirt_sets()
        }
        assigned, stray = {"dirt_left": 0, "dirt_right": 0}, 0
        for _, frame in views:
            for det in detector.detect_group(frame, "dirt", _base(chain_world)):
                patch = detector.scene.patch_of(det.position[:2])
                if patch is None:
                    continue
                near = {
                    p: np.min(np.linalg.norm(s[:, :2] - det.position[:2], axis=1)) for p, s in spots.items()
                }
                if min(near.values()) > SPOT_TOL:
                    stray += 1  # no spot (a stain elsewhere): the patch survey's outlier filter drops it
                    continue
                assert min(near, key=near.get) == patch, (seed, det.position, near)
                assigned[patch] += 1
        assert all(n > 0 for n in assigned.values()) and stray <= 0.2 * sum(assigned.values()), (
            seed,
            assigned,
            stray,
        )


def test_two_bottles_of_one_colour_are_reported_as_ambiguous(chain_world):
    env = chain_world[0]
    seed, view = BOTH_BOTTLES
    green = get_kind("bottle").rgba
    teal_geoms = env.index.geoms["teal_bottle"]
    before = env.model.geom_rgba[teal_geoms].copy()
    try:
        detector, views = _views(chain_world, seed)
        frame = views[view][1]
        # As built, both are seen whole in this view and each is located.
        assert detector.detect(frame, "green_bottle", _base(chain_world)) is not None
        assert detector.detect(frame, "teal_bottle", _base(chain_world)) is not None
        env.model.geom_rgba[teal_geoms, :3] = green[:3]  # recolour the teal bottle green, in the model
        _, views = _views(chain_world, seed)
        with pytest.raises(AmbiguousDetection, match="green_bottle: 2 candidates") as err:
            detector.detect(views[view][1], "green_bottle", _base(chain_world))
        where = [d.position[:2] for d in err.value.candidates]
        for role in ("green_bottle", "teal_bottle"):
            assert min(np.linalg.norm(p - _truth(env, role)) for p in where) < SURVEY_TOL
        assert (
            detector.detect(views[view][1], "teal_bottle", _base(chain_world)) is None
        )  # no teal bottle left
    finally:
        env.model.geom_rgba[teal_geoms] = before


def _context(env, goals, seed: int = BOTH_BOTTLES[0]):
    obs, info = env.reset(seed=seed)
    ctx = ExecutionContext(env=env, goals=goals, obs=obs, info=info, max_steps=10_000)
    ctx.memory.survey_dmp = default_library().get("reach").dmps["transport"]
    return ctx


def test_camera_goals_resolve_instance_names(chain_world):
    env = chain_world[0]
    env.reset(seed=BOTH_BOTTLES[0])
    for role in ("teal_bottle", "pink_coaster"):
        goals = CameraGoals(env)
        try:
            ctx = _context(env, goals)
            est = goals.locate(ctx, role)
            truth = GroundTruthGoals().locate(ctx, role)
        finally:
            goals.close()
        assert est.role == role and est.source == "camera"
        assert np.linalg.norm(est.position[:2] - truth.position[:2]) < 0.005, role
    spots = GroundTruthGoals().locate_group(ctx, "dirt_left", 0)
    assert len(spots) == 8 and all(s.position[1] > 0 for s in spots)
    assert [s.role for s in spots][:2] == ["dirt_left0", "dirt_left1"]
    oracle = SegmentationDetector(env.model, env.index)
    assert "dirt_right7" in oracle.roles and "dirt0" not in oracle.roles


def test_camera_goals_refuse_to_guess_between_two_green_bottles(chain_world):
    """The teal bottle (with its liquid) moved 12 cm in front of the green one, where the first views see both
    whole, and recoloured green: locating ``green_bottle`` is refused, naming both places."""
    env = chain_world[0]
    teal_geoms = env.index.geoms["teal_bottle"]
    before = env.model.geom_rgba[teal_geoms].copy()
    goals = CameraGoals(env)
    try:
        ctx = _context(env, goals, PAIR_SEED)
        green = env.data.xpos[env.index.bodies["green_bottle"]][:2].copy()
        adr = env.index.free_qpos["teal_bottle"]
        shift = green + np.array([-0.12, 0.0]) - env.data.qpos[adr : adr + 2]
        particles = env.index.particle_sets["teal_bottle"]
        for a in [adr, *env.model.jnt_qposadr[env.model.body_jntadr[particles]]]:
            env.data.qpos[a : a + 2] += shift
        env.model.geom_rgba[teal_geoms, :3] = get_kind("bottle").rgba[:3]
        mujoco.mj_forward(env.model, env.data)
        with pytest.raises(AmbiguousGoal, match="green_bottle") as err:
            goals.locate(ctx, "green_bottle")
        where = [p[:2] for p in err.value.candidates]
        for place in (green, green + np.array([-0.12, 0.0])):
            assert min(np.linalg.norm(p - place) for p in where) < SURVEY_TOL
    finally:
        goals.close()
        env.model.geom_rgba[teal_geoms] = before


def test_bench_perception_measures_the_chain_scene(tmp_path, capsys):
    from robosubtask_cli.main import main

    out = tmp_path / "chain.json"
    assert (
        main(["bench-perception", "--scene", "chain", "--layouts", "0", "--frames", "3", "--json", str(out)])
        == 0
    )
    data = json.loads(out.read_text())
    assert "--scene chain" in data["command"]
    for name in ("nominal", "variation"):
        det = data["chain"]["detection"][name]
        assert det["frames"] == 3 and det["ms_mean"] > 0
    assert "teal_bottle" in capsys.readouterr().out or data["chain"]["detection"]["nominal"]["classes"]
