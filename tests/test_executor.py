"""The dispatcher's execution: plans run through env.step, judged by the env's own predicates."""

from __future__ import annotations

import pytest

from robosubtask_env.env import RoboSubtaskEnv
from robosubtask_env.subtasks import TASK_SEQUENCES
from skills.executor import execute_plan
from skills.library import SkillLibrary, default_library
from skills.plan import PlanError, make_plan
from skills.primitives import Skill, SkillFailure


@pytest.fixture(scope="module")
def library():
    return default_library()


class CountingEnv(RoboSubtaskEnv):
    """The env, counting its steps and resets (to show that nothing runs for an invalid plan)."""

    n_steps = 0
    n_resets = 0

    def step(self, action):
        self.n_steps += 1
        return super().step(action)

    def reset(self, **kwargs):
        self.n_resets += 1
        return super().reset(**kwargs)


@pytest.mark.parametrize("task", sorted(TASK_SEQUENCES))
def test_ground_truth_plan_succeeds_through_env_step(task, library):
    env = CountingEnv(task, action_mode="ee_abs")
    labels = [s for s in TASK_SEQUENCES[task] for _ in range(3)]  # frame-level labels, repeated
    plan = make_plan(labels)
    result = execute_plan(env, plan, seed=11, library=library, perception="ground_truth")
    assert result.success, result.failure
    assert result.failure is None and result.failed_step is None
    assert [o.skill for o in result.outcomes] == list(TASK_SEQUENCES[task])
    assert all(o.ok and o.steps > 0 for o in result.outcomes)
    assert result.control_steps == env.n_steps == sum(o.steps for o in result.outcomes)
    # the executing step of every control step (the frame labels of a recording), in order
    assert result.step_trace == [o.skill for o in result.outcomes for _ in range(o.steps)]
    assert result.control_steps <= env.spec_task.max_episode_steps
    assert result.predicates["retracted"] is True and "success" not in result.predicates
    as_dict = result.to_dict()
    assert as_dict["success"] is True and len(as_dict["steps"]) == len(plan.steps)
    env.close()


def test_same_seed_same_result(library):
    env = RoboSubtaskEnv("pick_give", action_mode="ee_abs")
    runs = [
        execute_plan(env, TASK_SEQUENCES["pick_give"], seed=3, library=library, perception="ground_truth")
    ]
    runs.append(
        execute_plan(env, TASK_SEQUENCES["pick_give"], seed=3, library=library, perception="ground_truth")
    )
    a, b = (r.to_dict() for r in runs)
    for d in (a, b):
        d.pop("wall_s")
        for step in d["steps"]:
            step.pop("wall_s")
    assert a == b
    env.close()


def test_invalid_plans_execute_nothing(library):
    env = CountingEnv("pick_place", action_mode="ee_abs")
    with pytest.raises(PlanError, match="step 1: unknown sub-task label 'juggle'"):
        execute_plan(env, ["reach", "juggle", "move", "place", "retract"], library=library)
    with pytest.raises(PlanError, match="impossible transition reach -> place"):
        execute_plan(env, ["reach", "place", "retract"], library=library)
    with pytest.raises(ValueError, match="plan is for task 'cleaning'"):
        execute_plan(env, make_plan(["reach", "wipe", "retract"]), library=library)
    with pytest.raises(ValueError, match="unknown perception"):
        execute_plan(env, TASK_SEQUENCES["pick_place"], library=library, perception="lidar")
    assert env.n_steps == 0 and env.n_resets == 0
    env.close()


def test_failure_cause_names_the_step(library):
    env = RoboSubtaskEnv("pick_pour", action_mode="ee_abs")
    result = execute_plan(
        env, TASK_SEQUENCES["pick_pour"], seed=0, library=library, perception="ground_truth", max_steps=60
    )
    assert not result.success
    assert result.failed_step is not None and result.failure.startswith(f"step {result.failed_step[0]}")
    assert "step budget" in result.failure
    assert result.control_steps == 60
    env.close()


def test_nothing_steps_the_env_past_its_success_and_every_step_is_labelled(library):
    ends: list[bool] = []

    class EndsEnv(RoboSubtaskEnv):
        def step(self, action):
            out = super().step(action)
            ends.append(out[2] or out[3])
            return out

    env = EndsEnv("pick_place", action_mode="ee_abs")
    plan = TASK_SEQUENCES["pick_place"]
    result = execute_plan(env, plan, seed=11, library=library, perception="ground_truth")
    assert result.success and ends[-1] and not any(ends[:-1])
    assert result.outcomes[-1].ok and result.outcomes[-1].reason == "the env judged the task done"
    labels = result.step_labels
    assert len(labels) == result.control_steps == len(ends)
    assert [s for i, s in enumerate(labels) if i == 0 or s != labels[i - 1]] == list(plan)
    assert [labels.count(s) for s in dict.fromkeys(plan)] == [o.steps for o in result.outcomes]
    env.close()


class _FailsOnce(Skill):
    """A skill that holds still for a few steps and fails its first run, then runs ``inner``."""

    def __init__(self, inner: Skill) -> None:
        super().__init__(name=inner.name)
        self.inner, self.runs = inner, 0

    def run(self, ctx, binding):
        self.runs += 1
        ctx.wait(3)
        if self.runs == 1:
            raise SkillFailure("first attempt fails")
        self.inner.run(ctx, binding)


def test_the_step_trace_marks_a_retry(library):
    mine = SkillLibrary({name: library.get(name) for name in library.names})
    mine.add(_FailsOnce(library.get("retract")), replace=True)
    env = RoboSubtaskEnv("cleaning", action_mode="ee_abs")
    frames = []
    result = execute_plan(
        env,
        TASK_SEQUENCES["cleaning"],
        seed=11,
        library=mine,
        perception="ground_truth",
        on_step=frames.append,
    )
    env.close()
    assert result.success and result.retries == [0, 0, 1], result.failure
    first = [o.steps for o in result.outcomes[:2]]
    assert len(result.step_trace) == len(frames) == result.control_steps
    assert result.step_trace[: sum(first)] == ["reach"] * first[0] + ["wipe"] * first[1]
    rest = result.step_trace[sum(first) :]
    assert rest[:3] == ["retract"] * 3 and set(rest[3:]) == {"retract (retry)"} and len(rest) > 6


def test_a_wrapped_env_is_stepped_through_its_wrappers_and_never_past_truncation(library):
    import gymnasium as gym

    import robosubtask_env  # noqa: F401  (registers the ids)

    steps: list[bool] = []

    class Ends(gym.Wrapper):
        def step(self, action):
            out = self.env.step(action)
            steps.append(out[3])
            return out

    env = Ends(gym.make("RoboSubtask/PickPlace-v0", action_mode="ee_abs", max_episode_steps=40))
    result = execute_plan(
        env, TASK_SEQUENCES["pick_place"], seed=11, library=library, perception="ground_truth"
    )
    assert len(steps) == 40 == result.control_steps and steps[-1] and not any(steps[:-1])
    assert not result.success and "truncated the episode" in result.failure
    assert result.retries == [0] * len(result.outcomes)  # no retry after the episode ended
    env.close()
