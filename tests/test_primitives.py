"""Sub-task skills: transport DMP paths, grasp post-conditions, the skill library's files and user skills."""

from __future__ import annotations

import json

import numpy as np
import pytest

from robosubtask_env.env import RoboSubtaskEnv
from skills.library import BEHAVIOURS, LIBRARY_FILE, SkillLibrary, default_library, register_behaviour
from skills.primitives import (
    Binding,
    ExecutionContext,
    GroundTruthGoals,
    Retract,
    Skill,
    SkillFailure,
    fit_transport_dmp,
    transport_path,
)


@pytest.fixture(scope="module")
def library():
    return default_library()


@pytest.mark.parametrize("heading", [0.0, 1.3, -2.5])
def test_transport_path_keeps_the_demonstrated_arc_in_any_direction(heading):
    dmp = fit_transport_dmp(lift=0.06)
    start = np.array([0.4, 0.1, 0.2])
    goal = start + 0.22 * np.array([np.cos(heading), np.sin(heading), 0.0]) + [0.0, 0.0, -0.05]
    path = transport_path(dmp, start, goal, tau=1.5, dt=0.05)
    assert len(path) == 31
    assert np.linalg.norm(path[-1] - goal) < 0.003
    chord = goal - start
    u = np.clip((path - start) @ chord / (chord @ chord), 0.0, 1.0)
    off_line = path - (start + np.outer(u, chord))
    # The only excursion is the vertical arc: 6 cm on a 0.3 m demonstration, scaled to the 0.22 m travel.
    assert off_line[:, 2].max() == pytest.approx(0.06 * 0.22 / 0.3, abs=0.008)
    horizontal = off_line[:, :2] - np.outer(off_line[:, :2] @ chord[:2], chord[:2]) / (chord[:2] @ chord[:2])
    assert np.abs(horizontal).max() < 0.003


@pytest.mark.parametrize("lift", [0.0, 0.06])
def test_vertical_transport_stays_on_the_vertical(lift):
    dmp = fit_transport_dmp(lift=lift)
    start = np.array([0.5, 0.0, 0.3])
    path = transport_path(dmp, start, start - [0.0, 0.0, 0.15], tau=1.0, dt=0.05)
    assert np.abs(path[:, :2] - start[:2]).max() < 0.003
    assert np.all(np.diff(path[:, 2]) <= 1e-9)  # monotonic descent, no overshoot
    np.testing.assert_allclose(transport_path(dmp, start, start, 1.0, 0.05), np.tile(start, (21, 1)))


def test_pick_reports_an_empty_grasp(library):
    env = RoboSubtaskEnv("pick_place", action_mode="ee_abs")
    obs, info = env.reset(seed=5)
    ctx = ExecutionContext(env=env, goals=GroundTruthGoals(), obs=obs, info=info, max_steps=400)
    assert library.get("reach").execute(ctx, Binding("object")).ok
    adr = env.index.free_qpos["object"]
    env.data.qpos[adr : adr + 2] += [0.0, 0.15]  # test setup: the object is taken away after the reach
    outcome = library.get("pick").execute(ctx, Binding("object"))
    assert not outcome.ok and "grasp missed object" in outcome.reason
    assert outcome.steps > 0 and outcome.duration_s == pytest.approx(outcome.steps * env.control_dt)
    place = library.get("place").execute(ctx, Binding("object", "place"))
    assert not place.ok and "not been located" in place.reason
    env.close()


def test_skill_timeout_is_a_failure_not_an_exception(library):
    env = RoboSubtaskEnv("pick_place", action_mode="ee_abs")
    obs, info = env.reset(seed=0)
    ctx = ExecutionContext(env=env, goals=GroundTruthGoals(), obs=obs, info=info, max_steps=400)
    slow = Retract(dmps=library.get("retract").dmps, params={"timeout_s": 0.2})
    ctx.act(ctx.ready_pos + [0.0, 0.2, -0.1])
    outcome = slow.execute(ctx, Binding())
    assert not outcome.ok and "timed out" in outcome.reason and outcome.steps == 4
    env.close()


def test_library_round_trip(tmp_path, library):
    index = library.save(tmp_path / "lib")
    assert index.name == LIBRARY_FILE
    assert not list((tmp_path / "lib").glob("*.tmp"))
    loaded = SkillLibrary.load(tmp_path / "lib")
    assert (
        loaded.names == library.names == ["reach", "pick", "move", "pour", "place", "give", "wipe", "retract"]
    )
    for name in library.names:
        a, b = library.get(name), loaded.get(name)
        assert type(a) is type(b) and a.params == b.params and set(a.dmps) == set(b.dmps)
        for key, dmp in a.dmps.items():
            np.testing.assert_allclose(b.dmps[key].weights, dmp.weights)
    t, x, _, _ = loaded.get("move").dmps["transport"].rollout(tau=1.0, dt=0.01)
    assert x[:, 2].max() == pytest.approx(0.06, abs=0.005)


def test_library_errors(tmp_path, library):
    with pytest.raises(FileNotFoundError, match="no skill library"):
        SkillLibrary.load(tmp_path / "missing")
    folder = tmp_path / "lib"
    library.save(folder)
    data = json.loads((folder / LIBRARY_FILE).read_text())
    data["skills"]["pick"]["behaviour"] = "juggle"
    (folder / LIBRARY_FILE).write_text(json.dumps(data))
    with pytest.raises(ValueError, match="unknown behaviour 'juggle'"):
        SkillLibrary.load(folder)
    (folder / LIBRARY_FILE).write_text("{not json")
    with pytest.raises(ValueError, match="not valid JSON"):
        SkillLibrary.load(folder)
    with pytest.raises(ValueError, match="already has a skill 'reach'"):
        library.add(library.get("reach"))
    with pytest.raises(KeyError, match="no skill 'juggle'"):
        library.get("juggle")
    with pytest.raises(ValueError, match="unknown parameters"):
        Retract(params={"sped": 1.0})


def test_user_skill_is_added_saved_and_loaded(tmp_path, library):
    class Hover(Skill):
        name = "hover"
        behaviour = "test_hover"
        default_params = {"height": 0.05, "timeout_s": 5.0}

        def run(self, ctx, binding):
            if binding.object is None:
                raise SkillFailure("hover needs an object")
            ctx.wait(2)

    lib = SkillLibrary({name: library.get(name) for name in library.names})
    with pytest.raises(ValueError, match="register its class"):
        lib.add(Hover(params={"height": 0.08}))
        lib.save(tmp_path / "unregistered")
    register_behaviour(Hover)
    try:
        lib.save(tmp_path / "user")
        loaded = SkillLibrary.load(tmp_path / "user")
        assert isinstance(loaded.get("hover"), Hover) and loaded.get("hover").params["height"] == 0.08
        with pytest.raises(ValueError, match="already registered"):
            register_behaviour(type("Other", (Hover,), {}))
    finally:
        BEHAVIOURS.pop("test_hover", None)
