"""The table's lateral edge in a free layout (:data:`skills.primitives.goals.EDGE_POSES`): chain execution layout
2631409861 put the syrup at (0.40, 0.50), where no survey view sees it ("syrup not detected by the wrist camera from
any survey pose"); the edge view does, and it is looked from only when the survey saw nothing, so an ordinary
survey (and every single-task one) moves as before."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

import skills.primitives.goals as goals
from robosubtask_env.env import RoboSubtaskEnv
from skills.camera_pose import WristCameraPose
from skills.perception import WristCamera
from skills.pixel_detector import ColourDepthDetector
from skills.primitives.goals import EDGE_POSES, SURVEY_POSES, CameraGoals
from skills.primitives.memory import SkillMemory
from skills.wrist_frames import pose_tool_down

EDGE_LAYOUT = 2631409861


def test_the_edge_view_sees_the_syrup_no_survey_view_sees() -> None:
    env = RoboSubtaskEnv("chain", action_mode="ee_abs")
    camera, kinematics = WristCamera(env.model), WristCameraPose(env.model)
    try:
        obs, _ = env.reset(seed=EDGE_LAYOUT)
        syrup = obs["objects"]["syrup"][:2]
        assert syrup[1] > 0.48
        detector, base = ColourDepthDetector(env.spec_task), (kinematics.base_pos, kinematics.base_rot)

        def seen(pose):
            assert pose_tool_down(env, pose)
            q = env.data.qpos[env.index.arm_qpos]
            return detector.detect(camera.capture_rgbd(env.data, kinematics.in_world(q), None), "syrup", base)

        assert all(seen(pose) is None for pose in SURVEY_POSES)
        det = seen(EDGE_POSES[0])
        assert det is not None and np.linalg.norm((base[1] @ det.position + base[0])[:2] - syrup) < 0.03
    finally:
        camera.close()
        env.close()


class _Looks(SimpleNamespace):
    """A resolver whose camera sees ``role`` only from the poses in ``sights`` (pose -> touches_border)."""

    def _look(self, ctx, role):
        border = self.sights.get(tuple(np.round(ctx.target_pos, 3)))
        det = None if border is None else SimpleNamespace(touches_border=border, n_pixels=100)
        return det, None


def _record_moves(monkeypatch) -> list:
    """Make the survey moves instant; returns the list their poses are appended to (rounded to the mm)."""
    visited: list = []

    def transport(ctx, dmp, pose, quat, speed, tolerance):
        visited.append(tuple(np.round(pose, 3)))
        ctx.target_pos = np.asarray(pose, dtype=float)

    monkeypatch.setattr(goals, "transport_to", transport)
    return visited


def _find(monkeypatch, sights: dict, free_layout: bool) -> tuple[list, object]:
    visited = _record_moves(monkeypatch)
    memory = SkillMemory(free_layout=free_layout)
    memory.survey_dmp = object()
    ctx = SimpleNamespace(
        memory=memory, target_pos=np.array([0.3, 0.0, 0.3]), ready_quat=np.array([1, 0, 0, 0])
    )
    try:
        return visited, CameraGoals._find(_Looks(sights=sights), ctx, "syrup")
    except goals.SkillFailure as err:
        return visited, err


@pytest.mark.parametrize("free_layout", [False, True])
def test_the_edge_is_looked_from_only_when_the_survey_saw_nothing(monkeypatch, free_layout) -> None:
    edge = tuple(EDGE_POSES[0])
    visited, found = _find(monkeypatch, {edge: False}, free_layout)
    assert len(visited) == len(SURVEY_POSES) + (1 if free_layout else 0)
    if free_layout:
        assert visited[-1] == edge and not found.touches_border
    else:
        assert isinstance(found, goals.SkillFailure)
    # A cut-off view from a survey pose is servoed on instead: no edge view.
    visited, found = _find(monkeypatch, {tuple(SURVEY_POSES[2]): True, edge: False}, free_layout)
    assert edge not in visited and visited[-1] == tuple(SURVEY_POSES[2])
    assert found.touches_border


class _Spots(SimpleNamespace):
    """A resolver whose camera sees one spot of the patch from the poses in ``sights``."""

    source = "camera"
    _group_complete = staticmethod(CameraGoals._group_complete)

    def _view_group(self, ctx, prefix, count, found):
        if tuple(np.round(ctx.target_pos, 3)) in self.sights:
            found[f"{prefix}{len(found)}"] = np.array([0.33, 0.45, 0.0])
            return [SimpleNamespace(touches_border=False)], 1
        return [], 0

    def _centre_on_group(self, ctx, prefix, count, found):
        pass


@pytest.mark.parametrize("survey", [SURVEY_POSES, ((0.36, 0.0, 0.42),)])
def test_a_patch_no_table_wide_view_sees_is_looked_for_from_the_edge(monkeypatch, survey) -> None:
    visited = _record_moves(monkeypatch)
    memory = SkillMemory(free_layout=True)
    memory.survey_dmp, memory.group_survey = object(), survey
    spec = SimpleNamespace(dirt_sets=lambda: [], dirt_patches={}, markers={})
    ctx = SimpleNamespace(
        memory=memory, target_pos=np.array([0.3, 0.0, 0.3]), env=SimpleNamespace(spec_task=spec)
    )
    resolver = _Spots(sights={tuple(EDGE_POSES[0])})
    if survey == SURVEY_POSES:  # the table-wide search: the edge view is its last
        spots = CameraGoals.locate_group(resolver, ctx, "dirt_left", 8)
        assert visited == [*map(tuple, SURVEY_POSES), tuple(EDGE_POSES[0])] and len(spots) == 1
    else:  # the single task's patch views first: no edge view (the table-wide search follows them)
        with pytest.raises(goals.SkillFailure, match="no dirt_left detected"):
            CameraGoals.locate_group(resolver, ctx, "dirt_left", 8)
        assert visited == list(survey)
