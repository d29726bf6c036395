"""A task is data plus predicates: its sub-task sequence and the roles each step acts on, object roles,
layout regions and success rule.

The env is generic: it composes the scene from a :class:`TaskSpec`, samples a layout with
:func:`sample_layout`, and judges success by calling the spec's ``evaluate`` on the live MuJoCo state. A scene
that holds several tasks (the chain scene, :mod:`robosubtask_env.tasks.chain_scene`) is a spec too: its
liquids, dirt patches and hand-over welds are per instance, and its ``start_episode`` hook turns it into the
episode's spec (the chain's sequence, bindings and judge) at every reset.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import mujoco
import numpy as np

from robosubtask_env.catalog import get_kind
from robosubtask_env.rewards import RewardSpec
from robosubtask_env.subtasks import TASK_SEQUENCES

#: Horizontal distance band from the arm's base axis in which objects are placed (m): comfortably inside the
#: Gen3's 0.902 m reach with the gripper pointing down.
REACH_BAND = (0.32, 0.68)


@dataclass(frozen=True)
class Region:
    """An axis-aligned rectangle on the table (world x, y ranges, m) and a yaw range (rad)."""

    x: tuple[float, float]
    y: tuple[float, float]
    yaw: tuple[float, float] = (-np.pi, np.pi)

    def sample(self, rng: np.random.Generator) -> tuple[float, float, float]:
        return (
            float(rng.uniform(*self.x)),
            float(rng.uniform(*self.y)),
            float(rng.uniform(*self.yaw)),
        )


@dataclass(frozen=True)
class Binding:
    """The roles a plan step acts on: the manipulated ``object`` role and an optional ``target`` role.

    ``scan`` lists static roles a step locates first, while the gripper is still empty (a held object would
    hide part of them from the wrist camera); later steps reuse those estimates.
    """

    object: str | None = None
    target: str | None = None
    scan: tuple[str, ...] = ()


@dataclass(frozen=True)
class Layout:
    """One episode's placement: role -> (x, y, yaw) on the table, plus the human hand position if any."""

    poses: dict[str, tuple[float, float, float]]
    hand: tuple[float, float, float] | None = None


#: Names of the single-task scenes' parts, kept so that their models stay as they were: the one particle set
#: (``particle{i}``, poured from ``source``), the one dirt patch (role ``dirt``, spots ``dirt{i}``, no body of its
#: own) and the one hand-over weld (to ``object``).
SINGLE_PARTICLE_PREFIX = "particle"
SINGLE_DIRT_ROLE = "dirt"
HUMAN_GRASP_WELD = "human_grasp"


class ParticleSet(NamedTuple):
    """Liquid particles that start in the container ``role``: bodies ``{prefix}{i}`` for i < ``count``."""

    role: str
    prefix: str
    count: int


class DirtPatch(NamedTuple):
    """Dirt spots of the patch ``role`` (a marker role): mocap bodies ``{prefix}{i}``; their cleared flags are
    ``data.userdata[start : start + count]``."""

    role: str
    prefix: str
    count: int
    start: int


#: A task's success rule, called as ``evaluate(index, model, data)`` on the live state; ``index`` is the
#: compiled scene's :class:`~robosubtask_env.scene.SceneIndex` (typed ``Any`` here: the scene is built from
#: a spec, so this module cannot import it without a circle; each task's ``evaluate`` names it).
Evaluator = Callable[[Any, mujoco.MjModel, mujoco.MjData], dict[str, Any]]
#: Extra reachability test of a candidate pose in :func:`sample_layout`: ``(spec, role, (x, y, yaw)) -> ok``.
ReachPredicate = Callable[["TaskSpec", str, tuple[float, float, float]], bool]
#: A scene's per-episode hook, called by the env at reset once the layout has settled, as
#: ``start_episode(spec, index, model, data, rng, options)``; it returns the episode's spec (e.g. a chain's).
EpisodeStart = Callable[..., "TaskSpec"]


@dataclass(frozen=True)
class TaskSpec:
    """Declarative description of one task.

    Attributes:
        name: task name (a key of :data:`TASK_SEQUENCES`).
        objects: role -> catalogue kind for free objects (e.g. ``{"source": "bottle", "target": "cup"}``).
        regions: role -> where it may be placed; roles without a region are not on the table at reset
            (none at present). Marker roles (``place``, ``dirt``) also get regions.
        evaluate: ``(index, model, data) -> {predicate name: value}``; must include ``"success"``.
        bindings: per step of :attr:`subtasks`, the roles it acts on (objects, markers or ``hand``).
        markers: marker role -> disc radius (m): flat, non-colliding discs such as a placement target.
        particles: number of liquid particles poured from the ``source`` role (0 for none).
        dirt_count: number of dirt markers scattered in the ``dirt`` region.
        hand_region: where the human hand waits for a hand-over, (x, y, z) ranges; ``None`` for no hand.
        hand_withdraw: how far (m) the hand draws a taken object back; ``None``: the single tasks'
            :data:`~robosubtask_env.human.WITHDRAW_DISTANCE`.
        start_holding: role held in the gripper at reset (the mop for cleaning), grasped by friction.
        max_episode_steps: the TimeLimit at the 20 Hz control rate.
        clearance: minimum free gap between object footprints (m).
        sequence: the sub-task sequence when it is not :data:`TASK_SEQUENCES` of ``name`` (a chain's); empty
            with ``start_episode`` set: chosen per episode.
        liquids: container role -> particle count, one particle set per container (instead of ``particles``).
        dirt_patches: marker role -> dirt spot count, one patch per marker (instead of ``dirt_count``).
        givable: object roles the human may take, one weld each (default with a hand: ``object``).
        reach_check: an extra reachability test of every sampled pose (see :func:`sample_layout`).
        start_episode: per-episode hook (see :data:`EpisodeStart`), ``None`` for a fixed task.
        marker_rgba: marker role -> disc colour (default: the white place disc).
        rewards: the reward stages of its sub-tasks and the measures they read (``reward_type`` ``staged``
            and ``dense``; :mod:`robosubtask_env.rewards`); ``None``: only the ``sparse`` reward.
    """

    name: str
    objects: dict[str, str]
    regions: dict[str, Region]
    evaluate: Evaluator
    bindings: tuple[Binding, ...]
    markers: dict[str, float] = field(default_factory=dict)
    particles: int = 0
    dirt_count: int = 0
    hand_region: tuple[tuple[float, float], tuple[float, float], tuple[float, float]] | None = None
    hand_withdraw: float | None = None
    start_holding: str | None = None
    max_episode_steps: int = 600
    clearance: float = 0.03
    sequence: tuple[str, ...] = ()
    liquids: dict[str, int] = field(default_factory=dict)
    dirt_patches: dict[str, int] = field(default_factory=dict)
    givable: tuple[str, ...] = ()
    reach_check: ReachPredicate | None = None
    start_episode: EpisodeStart | None = None
    marker_rgba: dict[str, tuple[float, float, float, float]] = field(default_factory=dict)
    rewards: RewardSpec | None = None

    @property
    def subtasks(self) -> tuple[str, ...]:
        return self.sequence or TASK_SEQUENCES.get(self.name, ())

    def particle_sets(self) -> tuple[ParticleSet, ...]:
        """Every liquid particle set of the scene, in build order."""
        if self.particles:
            return (ParticleSet("source", SINGLE_PARTICLE_PREFIX, self.particles),)
        return tuple(ParticleSet(role, f"{role}_particle", n) for role, n in self.liquids.items())

    def dirt_sets(self) -> tuple[DirtPatch, ...]:
        """Every dirt patch of the scene, in build order, with its slice of ``data.userdata``."""
        if self.dirt_count:
            return (DirtPatch(SINGLE_DIRT_ROLE, "dirt", self.dirt_count, 0),)
        out, start = [], 0
        for role, n in self.dirt_patches.items():
            out.append(DirtPatch(role, f"{role}_spot", n, start))
            start += n
        return tuple(out)

    @property
    def dirt_total(self) -> int:
        return sum(p.count for p in self.dirt_sets())

    def hand_welds(self) -> dict[str, str]:
        """Givable object role -> name of the weld by which the human takes it (empty without a hand)."""
        if self.hand_region is None:
            return {}
        if not self.givable:
            return {"object": HUMAN_GRASP_WELD}
        return {role: f"{HUMAN_GRASP_WELD}_{role}" for role in self.givable}

    @property
    def observed_markers(self) -> list[str]:
        """Marker roles with a body of their own (all but the single-task dirt patch, which has none)."""
        return [m for m in self.markers if not (m == SINGLE_DIRT_ROLE and self.dirt_count)]

    def __post_init__(self) -> None:
        if not self.subtasks and self.start_episode is None:
            raise ValueError(f"task name {self.name!r} has no sub-task sequence in TASK_SEQUENCES")
        if self.particles and self.liquids:
            raise ValueError(f"task {self.name}: give either particles (one set) or liquids, not both")
        if self.dirt_count and self.dirt_patches:
            raise ValueError(
                f"task {self.name}: give either dirt_count (one patch) or dirt_patches, not both"
            )
        for role in (*self.liquids, *self.givable):
            if role not in self.objects:
                raise ValueError(f"task {self.name}: {role!r} (liquid or givable) is not an object role")
        for role in self.dirt_patches:
            if role not in self.markers:
                raise ValueError(f"task {self.name}: dirt patch {role!r} is not a marker role")
        for role, kind in self.objects.items():
            get_kind(kind)
            if role not in self.regions and role != self.start_holding:
                raise ValueError(f"task {self.name}: object role {role!r} has no placement region")
        for role in self.markers:
            if role not in self.regions:
                raise ValueError(f"task {self.name}: marker role {role!r} has no placement region")
        if len(self.bindings) != len(self.subtasks):
            raise ValueError(
                f"task {self.name}: {len(self.bindings)} step bindings for {len(self.subtasks)} sub-tasks"
            )
        known = {*self.objects, *self.markers, *(("hand",) if self.hand_region is not None else ())}
        for step, binding in zip(self.subtasks, self.bindings, strict=True):
            unknown = [
                r for r in (binding.object, binding.target, *binding.scan) if r is not None and r not in known
            ]
            if unknown:
                raise ValueError(f"task {self.name}: step {step!r} is bound to unknown roles {unknown}")
        if self.rewards is not None and tuple(s.label for s in self.rewards.stages) != self.subtasks:
            raise ValueError(
                f"task {self.name}: reward stages {[s.label for s in self.rewards.stages]} do not follow its "
                f"sub-tasks {list(self.subtasks)}"
            )

    def footprint(self, role: str) -> float:
        if role in self.objects:
            return get_kind(self.objects[role]).footprint_radius
        return self.markers.get(role, 0.0)


def sample_layout(
    spec: TaskSpec, rng: np.random.Generator, max_tries: int = 200, restarts: int = 50
) -> Layout:
    """Sample non-overlapping, reachable poses for every placed role of ``spec``.

    Roles are placed in declaration order; each draw is rejected if its footprint comes closer than
    ``spec.clearance`` to an earlier one or if it leaves :data:`REACH_BAND`. If a role finds no place after
    ``max_tries`` draws, the whole layout is drawn again (up to ``restarts`` times). Markers are spaced like
    objects, so a placed object never starts on its own target. A spec with a ``reach_check`` also rejects a
    draw that check refuses (tested last: it is the dearest).
    """
    for _ in range(restarts):
        poses = _try_layout(spec, rng, max_tries)
        if poses is not None:
            break
    else:
        raise RuntimeError(f"task {spec.name}: no layout found in {restarts} attempts; regions too crowded")
    hand = None
    if spec.hand_region is not None:
        hand = tuple(float(rng.uniform(*rng_range)) for rng_range in spec.hand_region)  # type: ignore[assignment]
    return Layout(poses=poses, hand=hand)


def _try_layout(
    spec: TaskSpec, rng: np.random.Generator, max_tries: int
) -> dict[str, tuple[float, float, float]] | None:
    poses: dict[str, tuple[float, float, float]] = {}
    for role, region in spec.regions.items():
        radius = spec.footprint(role)
        for _ in range(max_tries):
            x, y, yaw = region.sample(rng)
            dist = float(np.hypot(x, y))
            if not REACH_BAND[0] + radius * 0.5 <= dist <= REACH_BAND[1] - radius * 0.5:
                continue
            if all(
                np.hypot(x - px, y - py) >= radius + spec.footprint(other) + spec.clearance
                for other, (px, py, _) in poses.items()
            ) and (spec.reach_check is None or spec.reach_check(spec, role, (x, y, yaw))):
                poses[role] = (x, y, yaw)
                break
        else:
            return None
    return poses
