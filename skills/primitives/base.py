"""What every sub-task skill shares: the execution context, outcomes, failures and the skill base class.

A skill acts on the world only through ``env.step`` with ``ee_abs`` actions (a pinch-site target and a
gripper command); IK, joint limits and physics are the env's. Each skill has a timeout (control steps) and a
post-condition that it checks from what the robot can sense (proprioception, the camera), never from the
env's success predicates, which only the executor reads at the end.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from robosubtask_env.task import Binding  # the roles of a step: the task's data, used by every skill
from skills.primitives.memory import ObjectEstimate, SkillMemory

__all__ = [
    "Binding",
    "ExecutionContext",
    "GoalResolver",
    "Skill",
    "SkillFailure",
    "SkillOutcome",
    "StepBudgetExceeded",
    "TaskDone",
]


class SkillFailure(RuntimeError):
    """A skill could not do its job (object not detected, grasp missed, timeout ...); ``reason`` says why."""

    def __init__(self, reason: str) -> None:
        super().__init__(reason)
        self.reason = reason


class StepBudgetExceeded(SkillFailure):
    """The skill (or the episode) ran out of control steps."""


class TaskDone(Exception):
    """The env ended the episode with the task's success (``terminated``): the running skill stops there and
    nothing steps the env again (the Gymnasium contract)."""


@dataclass
class SkillOutcome:
    """Result of one skill execution."""

    skill: str
    ok: bool
    steps: int
    duration_s: float
    wall_s: float
    reason: str = ""

    def to_dict(self) -> dict[str, Any]:
        return {
            "skill": self.skill,
            "ok": self.ok,
            "steps": self.steps,
            "duration_s": round(self.duration_s, 3),
            "wall_s": round(self.wall_s, 4),
            "reason": self.reason,
        }


@dataclass
class ExecutionContext:
    """Live state of one episode's execution, shared by the skills of a plan.

    Attributes:
        env: a ``RoboSubtaskEnv`` in ``ee_abs`` action mode, already reset.
        goals: resolves roles to positions (camera perception or ground truth).
        obs, info: the latest observation and info from the env.
        max_steps: the episode's control-step budget.
        memory: the facts skills pass on (located roles, the grasp orientation, the pour start ...).
        on_step: optional callback after every env step (video recording).
        before_step: optional callback with :attr:`skill` just before every env step (labelling a recording).
        skill: name of the skill running now; ``labels`` holds it for every control step so far.
        episode_over: the env returned ``terminated`` or ``truncated``; :meth:`act` refuses to step again.
        plan_step: the label of the plan step being executed (set by the executor; shown in videos).
        step_trace: ``plan_step`` at every control step, one entry per ``on_step`` call (frame labels).
        chain_task: in a chain, the index of the task the running step belongs to (its predicates are
            ``info["tasks"][chain_task]``); ``None`` for one task.
    """

    env: Any
    goals: GoalResolver
    obs: dict[str, Any]
    info: dict[str, Any]
    max_steps: int
    memory: SkillMemory = field(default_factory=SkillMemory)
    on_step: Callable[[Any], None] | None = None
    before_step: Callable[[str], None] | None = None
    steps: int = 0
    plan_step: str = ""
    step_trace: list[str] = field(default_factory=list)
    skill_deadline: int | None = None
    gripper: float = 0.0
    skill: str = ""
    labels: list[str] = field(default_factory=list)
    episode_over: bool = False
    chain_task: int | None = None

    def __post_init__(self) -> None:
        if self.env.action_mode != "ee_abs":
            raise ValueError(f"skills need an env with action_mode='ee_abs', got {self.env.action_mode!r}")
        self.ready_pos = self.obs["robot"]["ee_pos"].copy()
        self.ready_quat = self.obs["robot"]["ee_quat"].copy()
        self.gripper = float(self.env.gripper_command)
        self.target_pos, self.target_quat = self.env.target_pose

    @property
    def ee_pos(self) -> NDArray[np.float64]:
        return self.obs["robot"]["ee_pos"]

    @property
    def ee_quat(self) -> NDArray[np.float64]:
        return self.obs["robot"]["ee_quat"]

    @property
    def opening(self) -> float:
        """Measured gripper opening between the pads (m)."""
        return float(self.obs["robot"]["gripper"][0])

    def act(self, pos: NDArray, quat: NDArray | None = None, gripper: float | None = None) -> None:
        """One control step towards the pinch target ``pos``/``quat`` with the gripper command."""
        if self.episode_over:
            raise SkillFailure("the episode is over: the env was terminated or truncated")
        if self.steps >= self.max_steps:
            raise StepBudgetExceeded(f"episode step budget of {self.max_steps} exhausted")
        if self.skill_deadline is not None and self.steps >= self.skill_deadline:
            raise StepBudgetExceeded("skill timed out")
        if gripper is not None:
            self.gripper = float(gripper)
        quat = self.target_quat if quat is None else np.asarray(quat, dtype=float)
        self.target_pos, self.target_quat = np.asarray(pos, dtype=float).copy(), quat / np.linalg.norm(quat)
        action = np.concatenate([self.target_pos, self.target_quat, [self.gripper]])
        if self.before_step is not None:
            self.before_step(self.skill)
        self.obs, _, terminated, truncated, self.info = self.env.step(action)
        self.steps += 1
        self.labels.append(self.skill)
        self.episode_over = bool(terminated or truncated)
        self.step_trace.append(self.plan_step)
        if self.on_step is not None:
            self.on_step(self.env)
        if not self.info["physics"]["ok"]:
            raise SkillFailure(f"physics became unstable: {self.info.get('physics_error', 'unknown')}")
        if truncated:
            raise SkillFailure("the env truncated the episode (its time limit)")
        if terminated:
            raise TaskDone()

    def wait(self, n_steps: int, gripper: float | None = None) -> None:
        """Hold the current target for ``n_steps`` control steps."""
        for _ in range(int(n_steps)):
            self.act(self.target_pos, self.target_quat, gripper)


class GoalResolver:
    """Where is a role? :meth:`locate` one role, :meth:`locate_group` all roles with a prefix (the dirt spots);
    the resolvers are in :mod:`skills.primitives.goals`."""

    source = ""

    def locate(self, ctx: ExecutionContext, role: str) -> ObjectEstimate:  # pragma: no cover - interface
        raise NotImplementedError

    def locate_group(self, ctx: ExecutionContext, prefix: str, count: int) -> list[ObjectEstimate]:
        raise NotImplementedError  # pragma: no cover - interface

    def obstacles(self, ctx: ExecutionContext) -> list[ObjectEstimate]:
        """The objects known to stand on the table (to keep clear of): those located so far."""
        return list(ctx.memory.estimates.values())


class Skill:
    """Base class of the sub-task skills.

    Subclasses set :attr:`name` (a canonical sub-task label; an instance may take another name, e.g. a user
    skill) and :attr:`behaviour` (the key the library stores to rebuild it), and implement :meth:`run`, which
    drives the robot through :class:`ExecutionContext` and raises :class:`SkillFailure` on failure.
    ``params`` holds the tunable numbers (stored with the library); ``dmps`` the learnt motion primitives
    (key -> :class:`~skills.dmp.CartesianDMP` or :class:`~skills.dmp_orientation.OrientationDMP`).
    """

    name: str = ""
    behaviour: ClassVar[str] = ""
    default_params: ClassVar[dict[str, float]] = {}

    def __init__(
        self,
        dmps: dict[str, Any] | None = None,
        params: dict[str, float] | None = None,
        name: str | None = None,
    ) -> None:
        self.name = name or type(self).name
        if not self.name:
            raise ValueError(f"{type(self).__name__} needs a skill name")
        self.dmps: dict[str, Any] = dict(dmps or {})
        unknown = set(params or {}) - set(self.default_params)
        if unknown:
            raise ValueError(f"skill {self.name}: unknown parameters {sorted(unknown)}")
        self.params: dict[str, float] = {**self.default_params, **(params or {})}

    @property
    def timeout_s(self) -> float:
        return float(self.params.get("timeout_s", 20.0))

    def run(self, ctx: ExecutionContext, binding: Binding) -> None:  # pragma: no cover - interface
        raise NotImplementedError

    def execute(self, ctx: ExecutionContext, binding: Binding) -> SkillOutcome:
        """Run the skill under its timeout; failures become an outcome with a reason, never an exception."""
        start_steps, t0 = ctx.steps, time.perf_counter()
        ctx.skill_deadline = ctx.steps + int(round(self.timeout_s / ctx.env.control_dt))
        ctx.skill = self.name
        ok, reason = True, ""
        try:
            self.run(ctx, binding)
        except SkillFailure as exc:
            ok, reason = False, exc.reason
        except TaskDone:
            reason = "the env judged the task done"
        finally:
            ctx.skill_deadline = None
        steps = ctx.steps - start_steps
        return SkillOutcome(
            skill=self.name,
            ok=ok,
            steps=steps,
            duration_s=steps * ctx.env.control_dt,
            wall_s=time.perf_counter() - t0,
            reason=reason,
        )
