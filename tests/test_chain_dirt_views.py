"""A free layout's dirt search looks from beside the patch while it has found fewer than the patch's spots
(skills.primitives.goals.SIDE_VIEWS): the mop hangs under the wrist camera, and from above chain seed 24's
dirt_right its head hid 5 of the 8 spots, so the wipe covered half the patch. A patch found in part is looked at
again from above and beside its middle from the highest pinch the arm reaches there
(skills.primitives.dirt_patch.COMPLETE_VIEWS): the search's own views above the middle are at the survey height
only, which the arm does not reach over a patch 0.6 m out."""

from __future__ import annotations

import os

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")

from robosubtask_env.env import RoboSubtaskEnv  # noqa: E402
from skills.executor import start_memory  # noqa: E402
from skills.library import default_library  # noqa: E402
from skills.primitives import ExecutionContext  # noqa: E402
from skills.primitives import dirt_patch as dirt_patch_module  # noqa: E402
from skills.primitives import goals as goals_module  # noqa: E402


def _spots_found(seed: int, patch: str = "dirt_right") -> int:
    """The spots the chain's cleaning reach finds on the seed's layout (camera), run alone."""
    env = RoboSubtaskEnv("chain", action_mode="ee_abs")
    try:
        obs, info = env.reset(seed=seed, options={"chain_length": 3})
        library = default_library()
        ctx = ExecutionContext(
            env=env, goals=goals_module.CameraGoals(env), obs=obs, info=info, max_steps=3000
        )
        start_memory(ctx, library, free_layout=True)
        step = next(
            i
            for i, (s, b) in enumerate(zip(env.spec_task.subtasks, env.spec_task.bindings, strict=True))
            if s == "reach" and b.object == patch
        )
        assert library.get("reach").execute(ctx, env.spec_task.bindings[step]).ok
        return ctx.memory.patch_spots
    finally:
        env.close()


@pytest.mark.parametrize("side_views", [True, False])
def test_the_patch_hidden_under_the_mop_is_found_from_beside_it(side_views, monkeypatch) -> None:
    monkeypatch.setattr(dirt_patch_module, "COMPLETE_VIEWS", ())  # the search's own views alone
    if not side_views:
        monkeypatch.setattr(goals_module, "SIDE_VIEWS", ())
        # the search as it was (the single task's views, then the table-wide survey): the views of the patch's
        # side (dirt_patch.search_patch) see all 8 of this patch even without the side views
        monkeypatch.setattr(dirt_patch_module, "_sided", lambda ctx, role: None)
    found = _spots_found(24)
    if side_views:
        assert found == 8
    else:  # what the views from above alone find: the reason for the side views
        assert found < 8


@pytest.mark.parametrize("complete", [True, False])
def test_a_patch_beyond_the_survey_height_reach_is_completed_from_lower_views(complete, monkeypatch) -> None:
    """Chain seed 1012's dirt_left lies 0.55-0.70 m out: its two far spots are seen only at the image border
    from the survey views, and the search's views above the patch's middle are out of reach."""
    if not complete:
        monkeypatch.setattr(dirt_patch_module, "COMPLETE_VIEWS", ())
        monkeypatch.setattr(
            dirt_patch_module, "_sided", lambda ctx, role: None
        )  # the search as it was (above)
    found = _spots_found(1012, "dirt_left")
    if complete:
        assert found == 8
    else:
        assert found < 8


def test_a_patch_searched_from_its_sides_views_has_its_near_row_seen() -> None:
    """Tuning seed 44's dirt_left (x 0.39-0.53, y 0.22-0.33): a search of its side's views that stopped at the first
    view seeing a spot left the near row's two inner spots unseen (6 of 8, the wipe cleared 0.875); going on until
    a view adds none finds all 8."""
    assert _spots_found(44, "dirt_left") == 8
