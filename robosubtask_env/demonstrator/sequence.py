"""A demonstration's whole trajectory: its acts' scripts played in a row from one rest pose.

Each act starts with the hand still at rest for a moment, then plays its task's script
(:data:`SCRIPTS`), which ends back at rest; an act longer than :data:`~robosubtask_env.demonstrator.plans.MAX_DURATION`
is played faster to fit it. The labels of every act are checked against its task's sub-task sequence, so a chain
demonstration's labels are the tasks' sequences concatenated. A single-task demonstration is the one act of
:func:`~robosubtask_env.demonstrator.plans.single_task_act` (the same draws, in the same order, as before chains
existed).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np

from robosubtask_env.catalog import get_kind
from robosubtask_env.demonstrator.plans import (
    MAX_DURATION,
    Act,
    HandPose,
    SceneFacts,
    ScriptBuilder,
    rest_pose,
    script_pick_give,
    script_pick_place,
    script_pick_pour,
    single_task_act,
)
from robosubtask_env.demonstrator.trajectory import Segment, Trajectory
from robosubtask_env.demonstrator.variation import Variation
from robosubtask_env.demonstrator.wiping import script_cleaning
from robosubtask_env.subtasks import TASK_SEQUENCES

Script = Callable[[ScriptBuilder, SceneFacts, HandPose, dict[str, str]], None]
SCRIPTS: dict[str, Script] = {
    "pick_place": script_pick_place,
    "pick_pour": script_pick_pour,
    "pick_give": script_pick_give,
    "cleaning": script_cleaning,
}


def _update_facts(facts: SceneFacts, act: Act) -> None:
    """Where the act leaves what it moved (the next acts plan with it there)."""
    obstacles = facts.obstacles
    if act.task in ("pick_place", "pick_pour"):
        obj = act.args["object" if act.task == "pick_place" else "source"]
        spot = facts.markers[act.args["target" if act.task == "pick_place" else "place"]]
        facts.objects[obj] = np.array([spot[0], spot[1], facts.objects[obj][2]])
        if obstacles is not None:
            obstacles.move(obj, spot)
    elif act.task == "pick_give" and obstacles is not None and facts.receiver_site is not None:
        obj = act.args["object"]
        site = facts.receiver_site
        obstacles.move(obj, site, bottom=float(site[2]) - get_kind(facts.kinds[obj]).grasp_height)


def _fit(segments: list[Segment]) -> None:
    """Scale the durations of one act's segments so that it lasts at most MAX_DURATION."""
    duration = Trajectory(segments).duration
    if duration > MAX_DURATION:
        scale = (MAX_DURATION - 0.05) / duration
        for seg in segments:
            seg.duration *= scale


def build_chain_trajectory(
    acts: Sequence[Act], facts: SceneFacts, variation: Variation, rng: np.random.Generator
) -> tuple[Trajectory, HandPose, list[int]]:
    """The labelled trajectory of ``acts`` in a row, the rest pose it starts from, and the index of each act's
    first segment (plus the end).

    Raises:
        ValueError: for an unknown task or no act.
    """
    if not acts:
        raise ValueError("a demonstration needs at least one act")
    for act in acts:
        if act.task not in SCRIPTS:
            raise ValueError(f"no demonstration script for task {act.task!r}; known: {', '.join(SCRIPTS)}")
    rest = rest_pose(rng)
    builder = ScriptBuilder(rest, variation, rng, facts)
    firsts = []
    for act in acts:
        first = len(builder.segments)
        firsts.append(first)
        builder.go("reach", rest, float(rng.uniform(0.2, 0.5)), pause=False)  # the hand is still, then starts
        SCRIPTS[act.task](builder, facts, rest, act.args)
        mine = builder.segments[first:]
        labels = [span[0] for span in Trajectory(mine).label_spans()]
        if tuple(labels) != TASK_SEQUENCES[act.task]:
            raise AssertionError(
                f"script of {act.task} produced {labels}, expected {TASK_SEQUENCES[act.task]}"
            )
        _fit(mine)
        _update_facts(facts, act)
    firsts.append(len(builder.segments))
    return Trajectory(builder.segments), rest, firsts


def build_trajectory(
    task: str, facts: SceneFacts, variation: Variation, rng: np.random.Generator
) -> tuple[Trajectory, HandPose]:
    """The labelled trajectory of one demonstration of ``task`` and the rest pose it starts from.

    Raises:
        ValueError: for an unknown task.
    """
    traj, rest, _ = build_chain_trajectory([single_task_act(task)], facts, variation, rng)
    return traj, rest
