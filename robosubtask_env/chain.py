"""Task chains as data: 1-4 tasks in a row, each with the scene instances it acts on.

A chain names instances of a multi-instance scene (the chain scene, :mod:`robosubtask_env.tasks.chain_scene`):
``pick_place(object, target)``, ``pick_pour(source, target, place)``, ``pick_give(object)``, ``cleaning(patch)``.
It is read from JSON-able data (``[{"task": "pick_pour", "source": "green_bottle", "target": "red_cup",
"place": "blue_coaster"}, ...]``) or a short string (``"pick_pour(green_bottle, red_cup, blue_coaster);
pick_give(box)"``), checked against the scene (:func:`parse_chain`, every error names what is wrong), drawn at
random from a seed (:func:`random_chain`), and turned into the episode's sub-task labels (the tasks'
:data:`~robosubtask_env.subtasks.TASK_SEQUENCES` concatenated) and plan-step bindings (the single-task specs'
bindings with their roles renamed to the chain's instances).

What a valid chain may ask, beyond the kinds of its arguments: each object is moved by at most one task (its
effect must still hold at the end), each coaster receives at most one object (coasters start free), a bottle is
poured once, a patch cleaned once, and the human (one hand) takes at most one object.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from robosubtask_env.catalog import get_kind
from robosubtask_env.subtasks import TASK_SEQUENCES
from robosubtask_env.task import Binding, TaskSpec

#: Task name -> its arguments, in positional order.
TASK_ARGS: dict[str, tuple[str, ...]] = {
    "pick_place": ("object", "target"),
    "pick_pour": ("source", "target", "place"),
    "pick_give": ("object",),
    "cleaning": ("patch",),
}
#: Task name -> {role of the single-task spec: the chain argument it becomes}; cleaning's ``mop`` is the
#: scene's one mop, ``hand`` the human hand.
ROLE_OF_ARG: dict[str, dict[str, str]] = {
    "pick_place": {"object": "object", "place": "target"},
    "pick_pour": {"source": "source", "target": "target", "place": "place"},
    "pick_give": {"object": "object"},
    "cleaning": {"dirt": "patch"},
}
#: The argument naming the coaster a task puts its object on.
COASTER_ARG: dict[str, str] = {"pick_place": "target", "pick_pour": "place"}
MIN_TASKS, MAX_TASKS = 1, 4
_CALL = re.compile(r"\s*(\w+)\s*\(([^()]*)\)\s*")


class ChainError(ValueError):
    """A chain that cannot be run in the scene; the message names the task and argument at fault."""


@dataclass(frozen=True)
class ChainTask:
    """One task of a chain: its name and ``args`` (argument -> instance), in :data:`TASK_ARGS` order."""

    task: str
    args: tuple[tuple[str, str], ...]

    def arg(self, name: str) -> str:
        return dict(self.args)[name]

    @property
    def moved(self) -> str | None:
        """The object this task carries (``None`` for cleaning: the mop is the scene's tool)."""
        return None if self.task == "cleaning" else self.args[0][1]

    def as_data(self) -> dict[str, str]:
        return {"task": self.task, **dict(self.args)}

    def __str__(self) -> str:
        return f"{self.task}({', '.join(v for _, v in self.args)})"


@dataclass(frozen=True)
class Chain:
    """A validated chain of :class:`ChainTask`; ``labels`` is its sub-task sequence."""

    tasks: tuple[ChainTask, ...]

    @property
    def labels(self) -> tuple[str, ...]:
        return tuple(label for t in self.tasks for label in TASK_SEQUENCES[t.task])

    def as_data(self) -> list[dict[str, str]]:
        """The JSON-able form :func:`parse_chain` reads back."""
        return [t.as_data() for t in self.tasks]

    def __str__(self) -> str:
        return "; ".join(str(t) for t in self.tasks)

    def __len__(self) -> int:
        return len(self.tasks)


@dataclass(frozen=True)
class SceneInstances:
    """What each instance of a scene spec can be in a chain (derived from the spec, see :meth:`of`)."""

    placeable: tuple[str, ...]
    liquids: tuple[str, ...]
    pour_targets: tuple[str, ...]
    coasters: tuple[str, ...]
    patches: tuple[str, ...]
    givable: tuple[str, ...]
    mop: str | None

    @staticmethod
    def of(spec: TaskSpec) -> SceneInstances:
        kinds = {role: get_kind(kind) for role, kind in spec.objects.items()}
        patches = tuple(p.role for p in spec.dirt_sets())
        mops = [role for role, k in kinds.items() if k.base_kind == "mop"]
        return SceneInstances(
            placeable=tuple(r for r, k in kinds.items() if k.grasp and k.base_kind != "mop"),
            liquids=tuple(p.role for p in spec.particle_sets()),
            pour_targets=tuple(r for r, k in kinds.items() if k.container is not None and not k.grasp),
            coasters=tuple(m for m in spec.markers if m not in patches),
            patches=patches,
            givable=tuple(spec.hand_welds()),
            mop=mops[0] if len(mops) == 1 else None,
        )

    def allowed(self, task: str, arg: str) -> tuple[str, tuple[str, ...]]:
        """(what the argument must be, in words; the instances that are that)."""
        table = {
            ("pick_place", "object"): ("an object the gripper can carry", self.placeable),
            ("pick_place", "target"): ("a coaster", self.coasters),
            ("pick_pour", "source"): ("a bottle holding liquid", self.liquids),
            ("pick_pour", "target"): ("a cup or bowl", self.pour_targets),
            ("pick_pour", "place"): ("a coaster", self.coasters),
            ("pick_give", "object"): ("an object the human can take", self.givable),
            ("cleaning", "patch"): ("a dirt patch", self.patches),
        }
        return table[(task, arg)]


def _task_from_data(i: int, item: Any) -> tuple[str, dict[str, str]]:
    if isinstance(item, str):
        match = _CALL.fullmatch(item)
        if not match:
            raise ChainError(f"task {i}: {item!r} is not of the form name(arg, ...)")
        name, inside = match.group(1), match.group(2)
        values = [v.strip() for v in inside.split(",")] if inside.strip() else []
        if name not in TASK_ARGS:
            raise ChainError(f"task {i}: unknown task {name!r}; known: {', '.join(TASK_ARGS)}")
        names = TASK_ARGS[name]
        pairs: dict[str, str] = {}
        for j, value in enumerate(values):
            key, _, val = value.partition("=")
            if val:
                pairs[key.strip()] = val.strip()
            elif j < len(names):
                pairs[names[j]] = key
            else:
                raise ChainError(f"task {i} ({name}): too many arguments, it takes {', '.join(names)}")
        return name, pairs
    if not isinstance(item, Mapping):
        raise ChainError(f"task {i}: expected a dict with 'task' or a string name(arg, ...), got {item!r}")
    if "task" not in item:
        raise ChainError(f"task {i}: no 'task' key in {dict(item)!r}")
    name = item["task"]
    if name not in TASK_ARGS:
        raise ChainError(f"task {i}: unknown task {name!r}; known: {', '.join(TASK_ARGS)}")
    return name, {k: v for k, v in item.items() if k != "task"}


def parse_chain(data: Chain | str | Sequence[Any], spec: TaskSpec) -> Chain:
    """Read and validate a chain for the scene ``spec``.

    Args:
        data: a :class:`Chain`, a list of dicts (``{"task": ..., <argument>: <instance>}``) or strings
            (``"pick_give(box)"``), or one string of ``;``-separated tasks.
        spec: the scene (its instances decide what each argument may name).

    Raises:
        ChainError: 0 or more than 4 tasks, an unknown task, a missing, extra or unknown argument, an unknown
            instance, an instance of the wrong kind for its argument, or a chain asking the impossible (see the
            module docstring).
    """
    if isinstance(data, Chain):
        data = data.as_data()
    if isinstance(data, str):
        data = [part for part in data.split(";") if part.strip()]
    if not isinstance(data, Sequence):
        raise ChainError(f"a chain is a list of tasks or a string, got {type(data).__name__}")
    if not MIN_TASKS <= len(data) <= MAX_TASKS:
        raise ChainError(f"a chain has {MIN_TASKS} to {MAX_TASKS} tasks, got {len(data)}")
    scene = SceneInstances.of(spec)
    known = {*spec.objects, *spec.markers}
    tasks = []
    for i, item in enumerate(data):
        name, given = _task_from_data(i, item)
        wanted = TASK_ARGS[name]
        missing = [a for a in wanted if a not in given]
        extra = [a for a in given if a not in wanted]
        if missing or extra:
            parts = [
                f"missing {', '.join(missing)}" if missing else "",
                f"extra {', '.join(extra)}" if extra else "",
            ]
            raise ChainError(
                f"task {i} ({name}): {'; '.join(p for p in parts if p)}; it takes {', '.join(wanted)}"
            )
        for arg in wanted:
            instance = given[arg]
            if not isinstance(instance, str) or instance not in known:
                raise ChainError(
                    f"task {i} ({name}): unknown instance {instance!r} for {arg}; the scene has "
                    f"{', '.join(sorted(known))}"
                )
            what, allowed = scene.allowed(name, arg)
            if instance not in allowed:
                raise ChainError(
                    f"task {i} ({name}): {arg} must be {what} ({', '.join(allowed)}), not {instance!r}"
                )
        tasks.append(ChainTask(name, tuple((a, given[a]) for a in wanted)))
    if any(t.task == "cleaning" for t in tasks) and scene.mop is None:
        raise ChainError("cleaning needs exactly one mop in the scene")
    _check_feasible(tasks)
    return Chain(tuple(tasks))


def _check_feasible(tasks: list[ChainTask]) -> None:
    moved: dict[str, int] = {}
    filled: dict[str, int] = {}
    cleaned: dict[str, int] = {}
    given: int | None = None
    for i, t in enumerate(tasks):
        obj = t.moved
        if obj is not None:
            if obj in moved:
                raise ChainError(f"task {i} ({t}): {obj} was already moved by task {moved[obj]}")
            moved[obj] = i
        coaster = COASTER_ARG.get(t.task)
        if coaster is not None:
            where = t.arg(coaster)
            if where in filled:
                raise ChainError(f"task {i} ({t}): {where} already holds the object of task {filled[where]}")
            filled[where] = i
        if t.task == "pick_give":
            if given is not None:
                raise ChainError(f"task {i} ({t}): the human's hand already holds the object of task {given}")
            given = i
        if t.task == "cleaning":
            patch = t.arg("patch")
            if patch in cleaned:
                raise ChainError(f"task {i} ({t}): {patch} was already cleaned by task {cleaned[patch]}")
            cleaned[patch] = i


def random_chain(spec: TaskSpec, length: int, rng: np.random.Generator) -> Chain:
    """A valid chain of ``length`` tasks for the scene ``spec``: each task drawn uniformly among those still
    possible, then each argument uniformly among the free instances of its kind."""
    if not MIN_TASKS <= length <= MAX_TASKS:
        raise ChainError(f"a chain has {MIN_TASKS} to {MAX_TASKS} tasks, got {length}")
    scene = SceneInstances.of(spec)
    moved: set[str] = set()
    free = list(scene.coasters)
    dirty = list(scene.patches)
    gave = False
    tasks: list[ChainTask] = []

    def pick(options: Sequence[str]) -> str:
        return options[int(rng.integers(len(options)))]

    for _ in range(length):
        carry = [o for o in scene.placeable if o not in moved]
        pours = [b for b in scene.liquids if b not in moved]
        gifts = [o for o in scene.givable if o not in moved]
        possible = [
            name
            for name, ok in (
                ("pick_place", carry and free),
                ("pick_pour", pours and free and scene.pour_targets),
                ("pick_give", gifts and not gave),
                ("cleaning", dirty and scene.mop is not None),
            )
            if ok
        ]
        if not possible:
            raise ChainError(f"the scene cannot hold a chain of {length} tasks")
        name = pick(possible)
        if name == "pick_place":
            args = (("object", pick(carry)), ("target", pick(free)))
        elif name == "pick_pour":
            args = (("source", pick(pours)), ("target", pick(scene.pour_targets)), ("place", pick(free)))
        elif name == "pick_give":
            args = (("object", pick(gifts)),)
            gave = True
        else:
            args = (("patch", pick(dirty)),)
            dirty.remove(args[0][1])
        task = ChainTask(name, args)
        if task.moved is not None:
            moved.add(task.moved)
        coaster = COASTER_ARG.get(name)
        if coaster is not None:
            free.remove(task.arg(coaster))
        tasks.append(task)
    return parse_chain(Chain(tuple(tasks)), spec)


def task_roles(task: ChainTask, mop: str | None) -> dict[str, str]:
    """The roles of ``task``'s single-task spec -> the instances they are in this chain task (its arguments,
    :data:`ROLE_OF_ARG`; ``hand`` the human hand; ``mop`` the scene's mop, if it has one)."""
    out = {role: task.arg(arg) for role, arg in ROLE_OF_ARG[task.task].items()}
    out["hand"] = "hand"
    if mop is not None:
        out["mop"] = mop
    return out


def chain_bindings(chain: Chain, spec: TaskSpec, task_specs: Mapping[str, TaskSpec]) -> tuple[Binding, ...]:
    """Per label of ``chain``, the instances the step acts on: each single-task spec's binding with its roles
    renamed to the task's arguments (roles the chain scene has no counterpart of, e.g. a scanned distractor,
    are dropped)."""
    mop = SceneInstances.of(spec).mop
    out: list[Binding] = []
    for t in chain.tasks:
        rename = task_roles(t, mop)

        def role(r: str | None, names: dict[str, str] = rename) -> str | None:
            return None if r is None else names[r]

        for b in task_specs[t.task].bindings:
            scan = tuple(rename[r] for r in b.scan if r in rename)
            out.append(Binding(role(b.object), role(b.target), scan))
    return tuple(out)
