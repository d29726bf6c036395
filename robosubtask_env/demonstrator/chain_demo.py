"""A simulated human demonstrating a chain of tasks in the chain scene, rendered, labelled and judged.

:func:`record_chain_demonstration` lays the chain scene out without the robot, plays one act per task of the
chain (:func:`~robosubtask_env.demonstrator.sequence.build_chain_trajectory`: each task's script on the
chain's instances, back to rest between tasks) and renders it like a single-task demonstration. Three seed
streams split off the video's seed: the chain (when only its length is given), the layout (so the robot's
episode, which draws its own, sees the same instances elsewhere) and the demonstrator (variation, distractors,
movements). The outcome is measured on the final state per task (the named object on the named coaster, the
named bottle's own particles in the named container, the named object held by the partner, the named patch
cleared and the mop back) with the chain judge's side effects (anything not named moved or knocked over, the
other patch wiped, a bottle not poured spilling).

Unlike the single-task demonstrations, the chain scene sleeps: resting instances and particles cost nothing
until the hand's weld (a mocap body, always awake) or a contact wakes them.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np

from robosubtask_env import predicates as P
from robosubtask_env.catalog import get_kind
from robosubtask_env.chain import Chain, parse_chain, random_chain
from robosubtask_env.demonstrator.chain_file import task_spans
from robosubtask_env.demonstrator.clearance import Obstacle, Obstacles
from robosubtask_env.demonstrator.demonstrate import (
    FPS,
    Demonstration,
    check_image_size,
    demo_info,
    label_spans,
    play,
    scene_facts,
)
from robosubtask_env.demonstrator.plans import Act
from robosubtask_env.demonstrator.sequence import build_chain_trajectory
from robosubtask_env.demonstrator.variation import (
    DEFAULT_PROFILE,
    VariationProfile,
    sample_distractors,
    sample_variation,
)
from robosubtask_env.demonstrator.world import DemoWorld, build_demo_model
from robosubtask_env.task import sample_layout
from robosubtask_env.tasks.chain_judge import ChainJudge, bottle_fractions
from robosubtask_env.tasks.chain_scene import CHAIN_SCENE
from robosubtask_env.tasks.cleaning import MIN_CLEARED
from robosubtask_env.tasks.common import PLACE_RADIUS
from robosubtask_env.tasks.pick_pour import POUR_MAX_SPILLED, POUR_MIN_IN_TARGET

#: Salt of a chain demonstration's seed streams (the single-task ones salt with the task name's letters).
CHAIN_SALT = 0xC4A1
#: A patch's footprint for the distractor sampler (m): its spots and the mop head's strokes around them.
PATCH_FOOTPRINT = 0.12
#: Distractor colours of a chain demonstration: greys, no hue of any instance (the grounding of issue 21 tells
#: instances apart by colour; the single-task palette has a green, a blue, a pink and a white like theirs).
DISTRACTOR_GREYS = np.array([[0.2, 0.2, 0.25], [0.45, 0.45, 0.47], [0.32, 0.3, 0.3]])


@dataclass
class ChainDemonstration(Demonstration):
    """A :class:`Demonstration` of a chain: ``task`` is ``"chain"``; ``spans`` each task's frames
    ``[start, end)``; ``tracks`` (with ``track=True``) every object's and the hand's (``"hand"``) world position
    per frame, (T, 3), read from the simulation."""

    chain: Chain = field(default_factory=lambda: Chain(()))
    spans: list[tuple[int, int]] = field(default_factory=list)
    tracks: dict[str, np.ndarray] | None = None


def chain_streams(seed: int) -> tuple[np.random.Generator, np.random.Generator, np.random.Generator]:
    """The (chain, layout, demonstrator) generators of the video drawn from ``seed``."""
    children = np.random.SeedSequence([int(seed), CHAIN_SALT]).spawn(3)
    return tuple(np.random.default_rng(c) for c in children)  # type: ignore[return-value]


def _obstacles(world: DemoWorld, facts_objects: dict[str, np.ndarray]) -> Obstacles:
    spec = world.spec
    return Obstacles(
        {
            name: Obstacle(pos[:2].copy(), spec.footprint(name), get_kind(spec.objects[name]).height)
            for name, pos in facts_objects.items()
        }
    )


def _held_by_palm(world: DemoWorld, name: str) -> bool:
    return bool(world.data.eq_active[world.welds[name]])


def chain_outcome(world: DemoWorld, chain: Chain, judge: ChainJudge) -> dict[str, Any]:
    """Each task's effect on the final state of ``world`` (see the module docstring), the side effects and
    ``success`` (every effect, no side effect)."""
    data = world.data
    tasks = []
    for t in chain.tasks:
        out: dict[str, Any] = {"task": t.task, **dict(t.args)}
        if t.task in ("pick_place", "pick_pour"):
            obj = t.moved
            assert obj is not None
            coaster = t.arg("target" if t.task == "pick_place" else "place")
            body = world.bodies[obj]
            centre = data.mocap_pos[world.markers[coaster]]
            out["placed"] = (
                P.placed_in_region(data, body, centre, PLACE_RADIUS)
                and P.is_upright(data, body)
                and not _held_by_palm(world, obj)
            )
            out["done"] = out["placed"]
            if t.task == "pick_pour":
                f_in, f_src, f_spill = bottle_fractions(world, data, obj, t.arg("target"))  # type: ignore[arg-type]
                out.update(fraction_in_target=f_in, fraction_in_source=f_src, fraction_spilled=f_spill)
                out["poured"] = f_in >= POUR_MIN_IN_TARGET and f_spill <= POUR_MAX_SPILLED
                out["done"] = out["placed"] and out["poured"]
        elif t.task == "pick_give":
            out["held_by_human"] = P.weld_active(data, world.hand_welds[t.arg("object")])
            out["done"] = out["held_by_human"]
        else:
            patch = next(p for p in world.spec.dirt_sets() if p.role == t.arg("patch"))
            cleared = P.cleared_fraction(data, slice(patch.start, patch.start + patch.count))
            mop = world.mop
            assert mop is not None
            body = world.bodies[mop]
            out["fraction_cleared"] = cleared
            out["mop_returned"] = (
                P.placed_in_region(data, body, judge.start[mop], PLACE_RADIUS)
                and P.is_upright(data, body)
                and not _held_by_palm(world, mop)
            )
            out["done"] = cleared >= MIN_CLEARED and out["mop_returned"]
        tasks.append(out)
    side = judge.side_effects(world, data)  # type: ignore[arg-type]
    done = all(t["done"] for t in tasks)
    return {"tasks": tasks, "side_effects": side, "tasks_done": done, "success": done and not side}


def record_chain_demonstration(
    chain: Chain | str | Sequence[Any] | int,
    seed: int,
    width: int = 160,
    height: int = 120,
    render: bool = True,
    profile: VariationProfile = DEFAULT_PROFILE,
    track: bool = False,
) -> ChainDemonstration:
    """Simulate (and render) the chain scene's human performing ``chain`` (a chain, its data, or a length
    1-4: then drawn from ``seed``), everything else drawn from ``seed``.

    Raises:
        ValueError: a bad image size; :class:`~robosubtask_env.chain.ChainError` (a ValueError) a chain the
            scene cannot run or a length outside 1-4.
    """
    check_image_size(width, height)
    spec = CHAIN_SCENE
    chain_rng, layout_rng, rng = chain_streams(seed)
    if isinstance(chain, int | np.integer) and not isinstance(chain, bool):
        chain = random_chain(spec, int(chain), chain_rng)
    chain = parse_chain(chain, spec)
    variation = sample_variation(rng, profile)
    layout = sample_layout(spec, layout_rng)
    patches = {p.role for p in spec.dirt_sets()}
    occupied = [
        (x, y, PATCH_FOOTPRINT if r in patches else spec.footprint(r))
        for r, (x, y, _) in layout.poses.items()
    ]
    if layout.hand is not None:
        occupied.append((layout.hand[0], layout.hand[1], 0.1))
    distractors = sample_distractors(variation.distractor_count, occupied, rng, colours=DISTRACTOR_GREYS)
    model = build_demo_model(spec, variation, distractors, np.array([0.86, 0.1, 0.1]), FPS)
    model.opt.enableflags |= int(mujoco.mjtEnableBit.mjENBL_SLEEP)
    world = DemoWorld.create(spec, model, variation)
    world.apply_layout(layout, {}, layout_rng)
    facts = scene_facts(world, layout.poses)
    facts.obstacles = _obstacles(world, facts.objects)
    acts = [Act(t.task, dict(t.args)) for t in chain.tasks]
    traj, rest, _ = build_chain_trajectory(acts, facts, variation, rng)

    n = traj.frame_count(FPS)
    names = list(spec.objects)
    positions = np.zeros((n, len(names) + 1, 3)) if track else None
    starts: dict[str, ChainJudge] = {}

    def on_frame(k: int, w: DemoWorld) -> None:
        if k == 0:  # the settled start, as the chain env's judge takes it at reset
            starts["judge"] = ChainJudge.start_of(chain, w, w.data)  # type: ignore[arg-type]
        if positions is not None:
            positions[k, :-1] = w.data.xpos[[w.bodies[name] for name in names]]
            positions[k, -1] = w.data.mocap_pos[w.hand.palm_mocap]

    frames = play(world, traj, rest, width, height, render, on_frame, per_frame=True)
    labels = traj.frame_labels(FPS)
    outcome = chain_outcome(world, chain, starts["judge"])
    info = {
        **demo_info(traj, variation, len(distractors), profile),
        "layout": {r: [round(v, 4) for v in pose] for r, pose in layout.poses.items()},
        "spans": label_spans(traj),
    }
    tracks = None
    if positions is not None:
        tracks = {name: positions[:, i].copy() for i, name in enumerate(names)}
        tracks["hand"] = positions[:, -1].copy()
    return ChainDemonstration(
        task="chain",
        seed=int(seed),
        frames=frames,
        labels=labels,
        outcome=outcome,
        info=info,
        chain=chain,
        spans=task_spans(labels, chain),
        tracks=tracks,
    )
