"""The dispatcher's execution half: run a validated :class:`~skills.plan.Plan` in an env, skill by skill.

Each step's skill comes from the library by its canonical label and acts on the roles bound to it by the
episode's spec after reset (``env.spec_task.bindings``: a single task's roles, or, in the chain env, the
instances the chain's tasks name). Execution stops at the first failed step, and as soon as the env
ends the episode (``terminated`` on success, or ``truncated``): nothing steps it past that. Success is the env's
own predicate (``info["success"]``) after the last step; the result also carries every final predicate, each
step's outcome and duration, the skill behind every control step, and a failure cause.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym

from robosubtask_env.catalog import get_kind
from robosubtask_env.subtasks import TASK_SEQUENCES
from skills.library import SkillLibrary, default_library
from skills.monitor import check_postcondition
from skills.plan import Plan, make_plan
from skills.primitives import (
    Binding,
    CameraGoals,
    ExecutionContext,
    GroundTruthGoals,
    SkillFailure,
    SkillOutcome,
    TaskDone,
)

__all__ = ["PERCEPTION_MODES", "ExecutionResult", "ThroughWrappers", "execute_plan", "start_memory"]

#: In a free layout a carried object's base travels this far (m) above the tallest standing object.
TRAVEL_MARGIN = 0.03
#: The chain env's task (:func:`~skills.plan.chain_plan`'s plans): its scene is a free layout.
CHAIN_TASK = "chain"

#: Steps whose retry starts by replaying the plan's reach (their start pose and their goal come from it).
RETRY_AFTER_REACH = ("pick", "wipe")

PERCEPTION_MODES = ("camera", "oracle", "ground_truth")


def start_memory(ctx: ExecutionContext, library: SkillLibrary, *, free_layout: bool) -> None:
    """What the skills of an episode start from: the survey's DMP and, in a free layout (the chain scene), the
    height carried objects travel at (the single tasks' safe height swept the syrup over a 15.6 cm bottle,
    test_chain_rewards' chain on seeds 3 and 4)."""
    ctx.memory.survey_dmp = library.get("reach").dmps["transport"]
    if free_layout:
        ctx.memory.free_layout = True
        ctx.memory.travel_height = TRAVEL_MARGIN + max(
            get_kind(k).height for k in ctx.env.spec_task.objects.values()
        )


@dataclass
class ExecutionResult:
    """What happened when a plan ran: per-step outcomes, final predicates, success and the failure cause."""

    task: str
    plan: tuple[str, ...]
    perception: str
    outcomes: list[SkillOutcome] = field(default_factory=list)
    #: Per executed step, how many times it was retried (0 or 1).
    retries: list[int] = field(default_factory=list)
    predicates: dict[str, Any] = field(default_factory=dict)
    success: bool = False
    failure: str | None = None
    failed_step: str | None = None
    control_steps: int = 0
    #: The plan step executing at each control step (one per ``on_step`` call, so per recorded frame);
    #: ``"<step> (retry)"`` while a failed step is re-perceived and run again. Not in :meth:`to_dict`.
    step_trace: list[str] = field(default_factory=list)
    wall_s: float = 0.0
    #: The skill that issued each control step (a retry's replayed reach is labelled ``reach``).
    step_labels: list[str] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        return {
            "task": self.task,
            "plan": list(self.plan),
            "perception": self.perception,
            "steps": [
                {**o.to_dict(), "retries": r} for o, r in zip(self.outcomes, self.retries, strict=True)
            ],
            "predicates": {k: _plain(v) for k, v in self.predicates.items()},
            "success": self.success,
            "failure": self.failure,
            "failed_step": self.failed_step,
            "control_steps": self.control_steps,
            "wall_s": round(self.wall_s, 3),
        }


class ThroughWrappers:
    """A wrapped env as the skills see it: the attributes of the env inside (its model, data, task, ...), while
    :meth:`reset` and :meth:`step` go through the wrappers, so that they see (and may record) every step."""

    def __init__(self, wrapper: gym.Wrapper) -> None:
        self.wrapper = wrapper

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        return self.wrapper.reset(**kwargs)

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        return self.wrapper.step(action)

    def __getattr__(self, name: str) -> Any:
        return getattr(self.wrapper.unwrapped, name)


def _plain(value: Any) -> Any:
    """A predicate value as plain JSON data (numbers as floats; a chain's per-task lists and dicts kept)."""
    if isinstance(value, bool | str) or value is None:
        return value
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    return float(value)


def execute_plan(
    env: Any,
    plan: Plan | Sequence[str],
    *,
    seed: int | None = None,
    library: SkillLibrary | None = None,
    perception: str = "camera",
    on_step: Callable[[Any], None] | None = None,
    max_steps: int | None = None,
    retry: bool = True,
    before_step: Callable[[str], None] | None = None,
    options: dict[str, Any] | None = None,
) -> ExecutionResult:
    """Reset ``env`` with ``seed`` and execute ``plan`` in it.

    Args:
        env: a ``RoboSubtaskEnv`` with ``action_mode="ee_abs"`` whose task matches the plan, or a Gymnasium
            wrapper around one (a ``TimeLimit``, a recorder such as ``minari.DataCollector``): the skills then
            read the env inside and every reset and step goes through the wrappers.
        plan: a validated plan (a chain's from :func:`~skills.plan.chain_plan`), or labels (frame- or
            step-level) to validate first with :func:`make_plan`.
        library: the skills (default: :func:`~skills.library.default_library`).
        perception: ``"camera"`` (wrist RGB-D detection from pixels and servoing), ``"oracle"`` (the same chain
            on exact simulator perception) or ``"ground_truth"`` (simulator poses).
        on_step: called with the env after every control step (e.g. to record video).
        max_steps: episode budget in control steps (default: the task's ``max_episode_steps``).
        retry: when a step's skill fails or its post-condition (:mod:`skills.monitor`) does not hold,
            re-perceive its roles and run it once more from the current state before giving up.
        before_step: called with the running skill's name just before every control step (e.g. to label
            the step in a recording).
        options: reset options; a chain's plan adds its chain (``{"chain": ...}``) for the chain env.

    Raises:
        PlanError: if ``plan`` is labels that do not validate; nothing is executed then.
        ValueError: a plan for another task than the env's, a bad perception mode or a missing skill.
    """
    if isinstance(env, gym.Wrapper):
        env = ThroughWrappers(env)
    if not isinstance(plan, Plan):
        if env.spec_task.start_episode is not None:
            raise ValueError("the chain env needs a chain's plan (skills.plan.chain_plan), not bare labels")
        plan = make_plan(list(plan), task=env.spec_task.name, from_frames=False)
    if plan.task != env.spec_task.name:
        raise ValueError(f"plan is for task {plan.task!r} but the env runs {env.spec_task.name!r}")
    reset_options = dict(options or {})
    if plan.chain is not None:
        reset_options["chain"] = plan.chain.as_data()
    if perception not in PERCEPTION_MODES:
        raise ValueError(f"unknown perception {perception!r}; expected one of {PERCEPTION_MODES}")
    library = library or default_library()
    missing = [s for s in plan.steps if s not in library]
    if missing:
        raise ValueError(f"the skill library has no skill for {', '.join(sorted(set(missing)))}")
    t0 = time.perf_counter()
    obs, info = env.reset(seed=seed, options=reset_options or None)
    bindings = env.spec_task.bindings  # the episode's: a chain env's name the chain's instances
    if len(bindings) != len(plan.steps) or (plan.chain is not None and env.spec_task.subtasks != plan.steps):
        raise ValueError(
            f"the episode runs {list(env.spec_task.subtasks)} but the plan has {list(plan.steps)}"
        )
    goals = GroundTruthGoals() if perception == "ground_truth" else CameraGoals(env, perception=perception)
    ctx = ExecutionContext(
        env=env,
        goals=goals,
        obs=obs,
        info=info,
        max_steps=max_steps or env.spec_task.max_episode_steps,
        on_step=on_step,
        before_step=before_step,
    )
    # Objects anywhere on the table, among the others: the chain scene, also when the plan names the chain env's
    # task without its chain (labels of an episode whose chain was given at reset).
    start_memory(ctx, library, free_layout=plan.chain is not None or plan.task == CHAIN_TASK)
    result = ExecutionResult(task=plan.task, plan=plan.steps, perception=perception)
    owner = (
        [k for k, t in enumerate(plan.chain.tasks) for _ in TASK_SEQUENCES[t.task]]
        if plan.chain is not None
        else [None] * len(plan.steps)
    )
    try:
        for i, (step, binding) in enumerate(zip(plan.steps, bindings, strict=True)):
            ctx.plan_step, ctx.chain_task = step, owner[i]
            before = dict(ctx.memory.estimates)
            outcome = _monitored(library, step, ctx, binding)
            retried = 0
            if not outcome.ok and retry and ctx.steps < ctx.max_steps and not ctx.episode_over:
                retried = 1
                ctx.plan_step = f"{step} (retry)"
                if (
                    ctx.memory.free_layout
                ):  # the first attempt's fresh estimates of the scan roles still serve
                    binding = unscanned(binding, before, ctx.memory.estimates)
                outcome = _retry(library, plan.steps[:i], bindings[:i], step, ctx, binding, outcome)
            result.outcomes.append(outcome)
            result.retries.append(retried)
            if not outcome.ok:
                result.failed_step = f"{i}:{step}"
                result.failure = f"step {i} ({step}) failed: {outcome.reason}"
                break
            if ctx.episode_over:  # the env ended the episode with success: nothing may step it again
                break
    finally:
        if isinstance(goals, CameraGoals):
            goals.close()
    result.predicates = {
        k: v for k, v in ctx.info.items() if k not in ("physics", "success", "physics_error")
    }
    result.success = bool(ctx.info["success"])
    if result.failure is None and not result.success:
        unmet = [k for k, v in result.predicates.items() if v is False]
        result.failure = f"all steps ran but the task predicates are not met: {', '.join(unmet) or 'success'}"
    result.control_steps = ctx.steps
    result.step_labels = list(ctx.labels)
    result.step_trace = ctx.step_trace
    result.wall_s = time.perf_counter() - t0
    return result


def unscanned(binding: Binding, before: dict, estimates: dict) -> Binding:
    """``binding`` less the scan roles whose estimate changed since ``before`` (a failed attempt located them
    afresh: its retry need not survey them again)."""
    return dataclasses.replace(
        binding, scan=tuple(r for r in binding.scan if estimates.get(r) is before.get(r))
    )


def _monitored(library: SkillLibrary, step: str, ctx: ExecutionContext, binding: Binding) -> SkillOutcome:
    """Run one step and check its post-condition; a failed check turns the outcome into a failure."""
    outcome = library.get(step).execute(ctx, binding)
    if outcome.ok and not ctx.episode_over:  # a success that ended the episode needs no further check
        problem = check_postcondition(step, ctx, binding)
        if problem is not None:
            outcome = dataclasses.replace(outcome, ok=False, reason=f"post-condition: {problem}")
    return outcome


def _retry(
    library: SkillLibrary,
    done: Sequence[str],
    done_bindings: Sequence[Binding],
    step: str,
    ctx: ExecutionContext,
    binding: Binding,
    first: SkillOutcome,
) -> SkillOutcome:
    """Re-perceive and run ``step`` once more; the outcome adds up both attempts' steps and times.

    A pick starts above the object and a wipe above the dirt patch, where the reach left the tool: their
    retry replays that reach (which locates the object or the dirt again) first. Other steps re-locate their
    free roles and run again.
    """
    estimates = ctx.memory.estimates
    if step in RETRY_AFTER_REACH and "reach" in done:
        reach_binding = done_bindings[max(i for i, s in enumerate(done) if s == "reach")]
        prep = library.get("reach").execute(ctx, dataclasses.replace(reach_binding, scan=()))
        second = _monitored(library, step, ctx, binding) if prep.ok and not ctx.episode_over else prep
    else:
        for role in (binding.object, binding.target):
            if role in estimates and role != ctx.memory.held and not ctx.episode_over:
                try:
                    estimates[role] = ctx.goals.locate(ctx, role)  # may move the arm (survey poses)
                except SkillFailure:
                    pass  # keep the earlier estimate; the retry shows whether it still serves
                except TaskDone:
                    pass  # the task succeeded meanwhile: the episode is over
        prep = None
        if ctx.episode_over:  # ended during the re-perception: a success (terminated) or a truncation
            done = bool(ctx.info.get("success"))
            reason = "the env judged the task done" if done else "the env truncated the episode"
            second = SkillOutcome(step, done, 0, 0.0, 0.0, reason)
        else:
            second = _monitored(library, step, ctx, binding)
    extra = [o for o in (prep, second) if o is not None]
    return SkillOutcome(
        skill=step,
        ok=second.ok,
        steps=first.steps + sum(o.steps for o in extra),
        duration_s=first.duration_s + sum(o.duration_s for o in extra),
        wall_s=first.wall_s + sum(o.wall_s for o in extra),
        reason=second.reason if not second.ok else f"retried after: {first.reason}",
    )
