"""Rewards for learning: a task's sub-task stages, declared as data, turned into ``sparse``, ``staged`` or
``dense`` rewards by one generic tracker.

A task declares its stages (:class:`Stage`) next to its spec: one per sub-task of its sequence, each naming the
boolean measure that says the sub-task is done and, optionally, a :class:`Shaping` term (a distance or a
fraction measure) that grows while the robot works on it. The measures are computed by the task's own
``measure`` function from the same simulator quantities its success predicates read; this module reads
nothing but those measures (plain mappings of names to numbers), so it has no MuJoCo in it and a chain of
tasks can reuse it by concatenating its tasks' stages (:func:`concat_stages`).

The three reward types (``reward_type`` of every env):

- ``sparse``: 1.0 on the step the task succeeds, 0 otherwise (the envs' original reward; the default).
- ``staged``: each stage pays its weight once, on the first step its measure holds **and every earlier stage
  has been paid** (stage order matters: grasping the object before the reach was seen, or a lucky push onto
  the target before the grasp, pays nothing until the earlier stages are done; several stages can be paid on
  one step in order). A stage marked ``final`` is the task's own success predicate: when it holds, every
  stage of that task not yet paid is paid with it, so the predicates stay the judges of success and a
  successful episode's staged return is exactly its maximum (1 for a task), never more. The weights are
  equal and add up to 1 per task.
- ``dense``: the staged reward plus potential-based shaping (Ng, Harada & Russell 1999): with the potential
  ``Psi = SHAPING_SHARE * w_k * phi_k(state)`` of the next unpaid stage ``k`` (``phi`` in [0, 1], from its
  shaping term), each step adds ``Psi_t - Psi_{t-1}``. The shaping sums to ``Psi_T - Psi_0`` over an
  episode (bounded by one stage's weight, so the return stays near [0, 1]) and keeps the staged reward's best
  policies; a step that moves away from the goal is paid a small negative reward.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any, Final

#: The reward types every env accepts.
REWARD_TYPES: Final[tuple[str, ...]] = ("sparse", "staged", "dense")
#: Share of the next stage's weight the dense shaping can earn before that stage is paid (the rest is the
#: stage's own payment, so reaching a stage always pays more than approaching it).
SHAPING_SHARE: Final[float] = 0.5


@dataclass(frozen=True)
class Shaping:
    """A smooth progress term: the measure ``key``, a distance in metres (``scale`` set: progress
    ``1 - tanh(d / scale)``) or a fraction already in [0, 1] (``scale`` ``None``)."""

    key: str
    scale: float | None = None

    def progress(self, measures: Mapping[str, float | bool]) -> float:
        value = float(measures[self.key])
        if self.scale is None:
            return min(1.0, max(0.0, value))
        return 1.0 - math.tanh(max(0.0, value) / self.scale)


@dataclass(frozen=True)
class Stage:
    """One sub-task of a task's sequence, as a reward stage.

    Attributes:
        label: the sub-task label (``reach``, ``pick``, ...), for reports and docs.
        done: the boolean measure that says the sub-task is done.
        shaping: the dense reward's progress term while this stage is the next one (``None``: none).
        final: ``done`` is the task's success predicate (see the module doc).
    """

    label: str
    done: str
    shaping: Shaping | None = None
    final: bool = False


#: A task's measures, called as ``measure(index, model, data)`` on the live state (like its ``evaluate``): the
#: stage predicates and shaping distances its stages name, beyond the success predicates.
Measure = Callable[[Any, Any, Any], dict[str, float | bool]]
#: Measures read off the task's own predicates (its ``evaluate`` output) rather than recomputed from the state.
PredicateMeasure = Callable[[Mapping[str, Any]], dict[str, float | bool]]


@dataclass(frozen=True)
class RewardSpec:
    """A task's reward stages (one per sub-task, in order; the last one ``final``) and its ``measure``.

    Attributes:
        weights: each stage's payment (default: equal, 1 in all); a chain's from :func:`concat_stages`.
        from_predicates: more measures taken from the predicates (a chain's: its judge's per-task verdicts).
    """

    stages: tuple[Stage, ...]
    measure: Measure
    weights: tuple[float, ...] = ()
    from_predicates: PredicateMeasure | None = None

    def __post_init__(self) -> None:
        if not self.stages or not self.stages[-1].final:
            raise ValueError("a task's reward stages must end with its final (success) stage")

    def measures(self, predicates: Mapping[str, Any], index: Any, model: Any, data: Any) -> dict[str, Any]:
        """What the stages read on the live state: the task's ``predicates`` and its measures."""
        out = {**predicates, **self.measure(index, model, data)}
        if self.from_predicates is not None:
            out.update(self.from_predicates(predicates))
        return out


def concat_stages(
    parts: Sequence[tuple[str, Sequence[Stage]]],
) -> tuple[tuple[Stage, ...], tuple[float, ...]]:
    """Stages and weights of several tasks in a row (a chain), from ``(prefix, stages)`` per task: each task's
    measure keys become ``"<prefix>/<key>"`` (so two tasks' ``success`` stay apart; the chain's measures must
    use the same keys) and its stages share ``1 / len(parts)`` equally, so a chain pays per task."""
    stages: list[Stage] = []
    weights: list[float] = []
    for prefix, part in parts:
        for stage in part:
            shaping = stage.shaping
            if shaping is not None:
                shaping = replace(shaping, key=f"{prefix}/{shaping.key}")
            stages.append(replace(stage, done=f"{prefix}/{stage.done}", shaping=shaping))
        weights.extend([1.0 / (len(parts) * len(part))] * len(part))
    return tuple(stages), tuple(weights)


def prefix_measures(measures: Mapping[str, float | bool], prefix: str) -> dict[str, float | bool]:
    """``measures`` under the keys :func:`concat_stages` gives a task of a chain: ``"<prefix>/<key>"``."""
    return {f"{prefix}/{key}": value for key, value in measures.items()}


@dataclass
class StagedReward:
    """Tracks which stages an episode has paid and turns measures into the step's reward.

    Holds only names, numbers and its progress, so it pickles with the env. Call :meth:`reset` with the
    measures of the reset state, then :meth:`step` with each step's measures.
    """

    stages: tuple[Stage, ...]
    reward_type: str = "staged"
    weights: tuple[float, ...] = ()
    paid: int = 0
    _potential: float = field(default=0.0, repr=False)

    def __post_init__(self) -> None:
        check_reward_type(self.reward_type)
        if not self.weights:
            self.weights = tuple([1.0 / len(self.stages)] * len(self.stages))
        if len(self.weights) != len(self.stages):
            raise ValueError(f"{len(self.weights)} weights for {len(self.stages)} stages")
        total = 0.0
        self._cumulative = [0.0]
        for w in self.weights:
            total += w
            self._cumulative.append(total)
        # A whole number of tasks pays exactly that whole number: no rounding left at the end of a sum.
        self._cumulative[-1] = float(round(total)) if abs(total - round(total)) < 1e-9 else total

    @property
    def earned(self) -> float:
        """The staged reward paid so far this episode."""
        return self._cumulative[self.paid]

    @property
    def next_stage(self) -> Stage | None:
        return self.stages[self.paid] if self.paid < len(self.stages) else None

    def reset(self, measures: Mapping[str, float | bool]) -> None:
        self.paid = 0
        self._potential = self._shaping_potential(measures) if self.reward_type == "dense" else 0.0

    def step(self, measures: Mapping[str, float | bool], success: bool) -> float:
        """This step's reward; ``success`` is the task's own verdict (the ``sparse`` reward)."""
        if self.reward_type == "sparse":
            return float(success)
        before = self.earned
        self._advance(measures)
        reward = self.earned - before
        if self.reward_type == "dense":
            potential = self._shaping_potential(measures)
            reward += potential - self._potential
            self._potential = potential
        return reward

    def _advance(self, measures: Mapping[str, float | bool]) -> None:
        while self.paid < len(self.stages):
            stage = self.stages[self.paid]
            if bool(measures[stage.done]):
                self.paid += 1
                continue
            final = next((j for j in range(self.paid, len(self.stages)) if self.stages[j].final), None)
            if final is not None and bool(measures[self.stages[final].done]):
                self.paid = final + 1  # the task succeeded: its remaining stages are paid with it
                continue
            return

    def _shaping_potential(self, measures: Mapping[str, float | bool]) -> float:
        stage = self.next_stage
        if stage is None or stage.shaping is None:
            return 0.0
        return SHAPING_SHARE * self.weights[self.paid] * stage.shaping.progress(measures)


def check_reward_type(reward_type: str) -> str:
    """``reward_type`` itself if it is one of :data:`REWARD_TYPES`.

    Raises:
        ValueError: any other, named.
    """
    if reward_type not in REWARD_TYPES:
        raise ValueError(f"unknown reward_type {reward_type!r}; expected one of {REWARD_TYPES}")
    return reward_type


def make_tracker(rewards: RewardSpec | None, reward_type: str, task: str) -> StagedReward | None:
    """The tracker of a task's ``reward_type`` (``None`` for ``sparse``, whose reward is the success flag).

    Raises:
        ValueError: an unknown reward type, or ``staged``/``dense`` for a task without reward stages.
    """
    if check_reward_type(reward_type) == "sparse":
        return None
    if rewards is None:
        raise ValueError(f"task {task!r} declares no reward stages for reward_type {reward_type!r}")
    return StagedReward(rewards.stages, reward_type, rewards.weights)


__all__ = [
    "REWARD_TYPES",
    "SHAPING_SHARE",
    "Measure",
    "PredicateMeasure",
    "RewardSpec",
    "Shaping",
    "Stage",
    "StagedReward",
    "check_reward_type",
    "concat_stages",
    "make_tracker",
    "prefix_measures",
]
