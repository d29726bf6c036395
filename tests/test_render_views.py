"""The robot's videos: the fixed ``overview`` camera frames the whole arm and table during a plan, cleared
dirt vanishes from the rendered frames (as in the demonstrations) without changing what perception sees,
and the ``demo`` camera (the demonstrations' view, the segmenter's training view) is left where it was."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from robosubtask_env.env import RoboSubtaskEnv
from robosubtask_env.scene import DEMO_CAMERA_POS
from robosubtask_env.subtasks import TASK_SEQUENCES
from skills.executor import execute_plan

SIZE = (160, 120)


def _arm_geoms(model: mujoco.MjModel, base: int) -> set[int]:
    """Geoms of the base body and every body below it (the arm and its gripper)."""
    below = {base}
    for body in range(model.nbody):  # parents come before children in MuJoCo's body order
        if model.body_parentid[body] in below:
            below.add(body)
    return {g for g in range(model.ngeom) if model.geom_bodyid[g] in below}


@pytest.mark.parametrize("task", ["pick_give", "pick_pour"])
def test_the_overview_camera_keeps_arm_and_table_in_the_frame(task: str) -> None:
    env = RoboSubtaskEnv(task, action_mode="ee_abs", render_mode="rgb_array", render_size=SIZE)
    assert env.render_camera == "overview"
    arm = np.array(sorted(_arm_geoms(env.model, env.index.base_body)))
    table = env.model.geom("table_top").id
    seen: list[np.ndarray] = []

    def check(e: RoboSubtaskEnv) -> None:
        if e.data.time and round(e.data.time / e.control_dt) % 10:
            return
        ids = e._rig.segmentation(e.data, "overview", *SIZE)
        border = np.concatenate([ids[0], ids[-1], ids[:, 0], ids[:, -1]])
        assert not np.isin(border, arm).any(), f"the arm leaves the frame at t={e.data.time:.2f} s"
        assert not (border == table).any(), "the table top is cut by the frame"
        seen.append(np.isin(ids, arm).mean())

    result = execute_plan(env, TASK_SEQUENCES[task], seed=1, perception="ground_truth", on_step=check)
    env.close()
    assert len(seen) > 10, result.failure  # framing is checked over the motion, whatever its verdict
    assert min(seen) > 0.01  # the arm is really in view, not a speck


def test_cleared_dirt_vanishes_from_the_video_only() -> None:
    env = RoboSubtaskEnv("cleaning", action_mode="ee_abs", render_mode="rgb_array", render_size=SIZE)
    env.reset(seed=2)
    raw = env._rig.rgb(env.data, "overview", *SIZE)  # the scene as the wrist camera's renderer sees it
    assert np.array_equal(env.render(), raw)  # nothing cleared yet: the same picture
    rgba = env.model.geom_rgba.copy()
    result = execute_plan(env, TASK_SEQUENCES["cleaning"], seed=2, perception="ground_truth")
    assert result.success and result.predicates["fraction_cleared"] == 1.0
    shown, raw = env.render(), env._rig.rgb(env.data, "overview", *SIZE)
    changed = np.abs(shown.astype(int) - raw.astype(int)).max(axis=2) > 20
    assert changed.sum() >= env.spec_task.dirt_count  # every cleared spot is gone from the frame
    assert np.array_equal(env.model.geom_rgba, rgba)  # the model (perception, predicates) is untouched
    env.close()


def test_the_demo_camera_is_where_the_demonstrations_were_rendered() -> None:
    env = RoboSubtaskEnv("pick_place", render_mode="rgb_array", render_camera="demo", render_size=SIZE)
    env.reset(seed=0)
    assert np.allclose(env.model.camera("demo").pos, DEMO_CAMERA_POS)
    assert env.render().shape == (SIZE[1], SIZE[0], 3)
    env.close()
